// Hostile files around a scene: particle files with bad lines, missing, truncated or foreign
// HDF5 files, huge counts, libraries that are not plugins, damaged checkpoints. Each scene of
// tests/errors/inputs/ names its expected message (`# expect:`); the executable must exit 2 with
// it (never crash, never exit 1), and building the scene in-process must throw a UsageError.
#include "harness.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace granframe;

namespace {

std::string expectation(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line) && line.rfind("# ", 0) == 0)
    if (line.rfind("# expect: ", 0) == 0) return line.substr(10);
  return {};
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Outcome {
  int raw = 0;
  std::string output;
};

Outcome run_cli(const std::string& args) {
  // Per process: ctest runs the test cases of this file in parallel.
  const fs::path out = fs::temp_directory_path() / ("granframe_bad_input_out." + std::to_string(getpid()) + ".txt");
  const std::string cmd = std::string(GRANFRAME_EXE) + " " + args + " > " + out.string() + " 2>&1";
  Outcome o;
  o.raw = std::system(cmd.c_str());
  o.output = slurp(out);
  fs::remove(out);
  return o;
}

std::vector<fs::path> input_scenes() {
  std::vector<fs::path> v;
  for (auto& e : fs::directory_iterator(fs::path(GRANFRAME_SOURCE_DIR) / "tests/errors/inputs"))
    if (e.path().extension() == ".yaml") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

// The message must name the file (scene or data file), and match the expectation.
void require_exit_2(const Outcome& o, const std::string& expected) {
  INFO("output:\n" << o.output);
  REQUIRE(WIFEXITED(o.raw));  // not killed by a signal: no crash
  CHECK(WEXITSTATUS(o.raw) == 2);
  CHECK(o.output.find(expected) != std::string::npos);
}

}  // namespace

TEST_CASE("each bad data file is refused with exit 2 and a message naming file and line", "[errors][files]") {
  const auto scenes = input_scenes();
  REQUIRE(scenes.size() >= 15);
  for (auto& p : scenes) {
    const std::string e = expectation(p);
    INFO("scene " << p.filename().string());
    REQUIRE_FALSE(e.empty());
    require_exit_2(run_cli("check " + p.string()), e);
  }
}

TEST_CASE("bad data files fail the build of the scene with a UsageError, in-process", "[errors][files]") {
  for (auto& p : input_scenes()) {
    const std::string e = expectation(p);
    INFO("scene " << p.filename().string());
    testing::TestSim t;
    register_builtin_components(t.registry);
    std::string what;
    try {
      Scene scene = load_scene_file(p.string(), {}, t.registry, t.loader);
      RunOptions o;
      o.write_output = false;
      o.progress = false;
      Simulation sim(std::move(scene), t.registry, o, testing::quiet_logger());
      sim.build();
    } catch (const UsageError& err) {
      what = err.what();
    }
    CHECK(what.find(e) != std::string::npos);
  }
}

TEST_CASE("libraries that are not granframe plugins are refused with exit 2", "[errors][plugins]") {
  // A folder on --plugin-path whose manifests name a plain shared library, one built for another
  // ABI, and a file that is not a library at all.
  const fs::path dir = fs::temp_directory_path() / ("granframe_bad_plugins." + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path built = fs::path(GRANFRAME_BINARY_DIR) / "test_plugins";
  fs::copy_file(built / "libtest_plugin_not_a_plugin.so", dir / "libgranframe_notplugin.so");
  fs::copy_file(built / "libtest_plugin_bad_abi.so", dir / "libgranframe_oldabi.so");
  std::ofstream(dir / "libgranframe_garbage.so") << "this is not an ELF file\n";
  std::ofstream(dir / "libgranframe_notplugin.types") << "fake/notplugin\n";
  std::ofstream(dir / "libgranframe_oldabi.types") << "fake/oldabi\n";
  std::ofstream(dir / "libgranframe_garbage.types") << "fake/garbage\n";
  struct Case {
    const char* type;
    std::string expected;
  };
  for (const Case& c : {Case{"fake/notplugin", "is not a granframe plugin: it has no granframe_plugin_descriptor()"},
                        Case{"fake/oldabi", "was built for granframe plugin ABI"},
                        Case{"fake/garbage", "cannot load plugin"}}) {
    INFO("type " << c.type);
    const fs::path scene = dir / "scene.yaml";
    std::ofstream(scene) << "granframe: 1\nmaterials: {glass: {density: 2700}}\n"
                            "particles: [{add: {position: [0, 0, 0], radius: 0.001, material: glass}}]\n"
                            "integrator: {type: velocity_verlet, dt: 1.0e-6}\n"
                            "interactions: [{type: " << c.type << "}]\nrun: {steps: 1}\n";
    const Outcome o = run_cli("--plugin-path " + dir.string() + " check " + scene.string());
    require_exit_2(o, c.expected);
    CHECK(o.output.find(dir.string()) != std::string::npos);  // names the library
  }
  // Without a scene (listing the plugins) the message is the program's, not ": ..." with no name.
  const Outcome listing = run_cli("--plugin-path " + dir.string() + " plugins");
  require_exit_2(listing, "granframe: ");
  CHECK(listing.output.rfind(": ", 0) != 0);
  fs::remove_all(dir);
}

TEST_CASE("a truncated or foreign checkpoint given to --resume is refused with exit 2", "[errors][files]") {
  const fs::path data = fs::path(GRANFRAME_SOURCE_DIR) / "tests/errors/inputs/data";
  const fs::path scene = fs::path(GRANFRAME_SOURCE_DIR) / "scenes/two_spheres.yaml";
  const fs::path out = fs::temp_directory_path() / ("granframe_bad_resume." + std::to_string(getpid()));
  for (const char* file : {"truncated.h5", "not_hdf5.h5", "no_snapshots.h5"}) {
    INFO("checkpoint " << file);
    const Outcome o = run_cli("run " + scene.string() + " -o " + out.string() + " --resume " + (data / file).string());
    require_exit_2(o, (data / file).string());
    CHECK((o.output.find("not a readable checkpoint") != std::string::npos ||
           o.output.find("not a granframe checkpoint") != std::string::npos));
  }
  fs::remove_all(out);
}
