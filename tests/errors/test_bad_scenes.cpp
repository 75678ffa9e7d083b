// Every scene in tests/errors/scenes/ is malformed: loading must fail with the message its
// first line names (`# expect: ...`), at the position its second line names (`# at: L:C`),
// and the granframe executable must exit with status 2 and print it — never crash. Optional
// `# also: ...` lines name more text the report must hold, `# absent: ...` text it must not.
#include "harness.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace granframe;

namespace {

struct Expectation {
  std::string message, position;
  std::vector<std::string> also, absent;
};

Expectation read_expectation(const fs::path& p) {
  std::ifstream in(p);
  Expectation e;
  std::string line;
  while (std::getline(in, line) && line.rfind("# ", 0) == 0) {
    if (line.rfind("# expect: ", 0) == 0) e.message = line.substr(10);
    if (line.rfind("# at: ", 0) == 0) e.position = line.substr(6);
    if (line.rfind("# also: ", 0) == 0) e.also.push_back(line.substr(8));
    if (line.rfind("# absent: ", 0) == 0) e.absent.push_back(line.substr(10));
  }
  return e;
}

std::string load_report(const fs::path& p) {
  testing::TestSim t;
  register_builtin_components(t.registry);
  try {
    load_scene_file(p.string(), {}, t.registry, t.loader);
  } catch (const SceneLoadError& e) {
    return e.what();
  }
  return {};
}

std::vector<fs::path> bad_scenes() {
  std::vector<fs::path> v;
  for (auto& e : fs::directory_iterator(fs::path(GRANFRAME_SOURCE_DIR) / "tests/errors/scenes"))
    if (e.path().extension() == ".yaml") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

TEST_CASE("each bad scene is refused with its expected message and position", "[errors][scene]") {
  const auto scenes = bad_scenes();
  REQUIRE(scenes.size() >= 25);
  for (auto& p : scenes) {
    const Expectation e = read_expectation(p);
    INFO("scene " << p.filename().string());
    REQUIRE_FALSE(e.message.empty());
    const std::string report = load_report(p);
    INFO("report:\n" << report);
    CHECK_FALSE(report.empty());
    CHECK(report.find(e.message) != std::string::npos);
    for (auto& a : e.also) CHECK(report.find(a) != std::string::npos);
    for (auto& a : e.absent) CHECK(report.find(a) == std::string::npos);
    // Every message names the file; positioned ones name line and column.
    CHECK(report.find(p.string() + ":") != std::string::npos);
    if (!e.position.empty()) CHECK(report.find(p.string() + ":" + e.position) != std::string::npos);
  }
}

TEST_CASE("the executable exits 2 on every bad scene and prints the message", "[errors][cli]") {
  const fs::path out = fs::temp_directory_path() / "granframe_bad_scene_out.txt";
  for (auto& p : bad_scenes()) {
    const Expectation e = read_expectation(p);
    const std::string cmd = std::string(GRANFRAME_EXE) + " check " + p.string() + " > " + out.string() + " 2>&1";
    const int raw = std::system(cmd.c_str());
    INFO("scene " << p.filename().string());
    REQUIRE(WIFEXITED(raw));  // not killed by a signal: no crash
    CHECK(WEXITSTATUS(raw) == 2);
    std::ifstream in(out);
    std::stringstream ss;
    ss << in.rdbuf();
    CHECK(ss.str().find(e.message) != std::string::npos);
  }
  fs::remove(out);
}

TEST_CASE("a missing scene file is a usage error naming the file", "[errors][cli]") {
  const std::string cmd = std::string(GRANFRAME_EXE) + " run /nonexistent/scene.yaml > /dev/null 2>&1";
  const int raw = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(raw));
  CHECK(WEXITSTATUS(raw) == 2);
  CHECK(load_report("/nonexistent/scene.yaml").find("/nonexistent/scene.yaml: cannot open the scene file") != std::string::npos);
}

TEST_CASE("errors are all collected before anything runs", "[errors][scene]") {
  const std::string report = load_report(fs::path(GRANFRAME_SOURCE_DIR) / "tests/errors/scenes/several_errors.yaml");
  CHECK(report.find("dt: value -1 is out of range") != std::string::npos);
  CHECK(report.find("unknown key 'kk'") != std::string::npos);
  CHECK(report.find("missing key 'alpha_n'") != std::string::npos);
}
