// The command line: plugins --json lists every component with documented parameters, check
// prints the schedule, --verbose names the libraries loaded, --version.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <unistd.h>
#include <memory>

namespace {
struct Output {
  int status;
  std::string text;
};
Output run(const std::string& args, const std::string& environment = "") {
  const std::string cmd = environment + " " + std::string(GRANFRAME_EXE) + " " + args + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string text;
  std::array<char, 4096> buf;
  while (auto n = fread(buf.data(), 1, buf.size(), pipe.get())) text.append(buf.data(), n);
  const int raw = pclose(pipe.release());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text};
}
const std::string kScene = std::string(GRANFRAME_SOURCE_DIR) + "/scenes/two_spheres.yaml";
}  // namespace

TEST_CASE("plugins --json lists every component with typed, documented parameters", "[cli]") {
  const Output o = run("plugins --json");
  REQUIRE(o.status == 0);
  const auto j = nlohmann::json::parse(o.text.substr(o.text.find('{')));
  std::map<std::string, nlohmann::json> byType;
  for (auto& c : j["components"]) byType[c["type"]] = c;
  for (auto t : {"velocity_verlet", "elastic/linear", "damping/normal_viscous", "snapshot", "random", "lattice", "file"})
    CHECK(byType.count(t));
  for (auto& [type, c] : byType) {
    INFO(type);
    CHECK_FALSE(c["summary"].get<std::string>().empty());
    CHECK_FALSE(c["plugin"].get<std::string>().empty());
    for (auto& p : c["parameters"]) {
      CHECK(p.contains("unit"));
      CHECK_FALSE(p["doc"].get<std::string>().empty());
      CHECK(p.contains("default"));
      CHECK(p.contains("range"));
    }
  }
  const auto& kn = byType["elastic/linear"]["parameters"][0];
  CHECK(kn["name"] == "kn");
  CHECK(kn["unit"] == "N/m");
  CHECK(kn["required"] == true);
  CHECK(kn["range"] == "(0, inf)");
}

TEST_CASE("check prints the schedule and the defaults, and --verbose names the libraries loaded", "[cli]") {
  const Output o = run("check " + kScene + " --verbose");
  REQUIRE(o.status == 0);
  CHECK(o.text.find("integrate_first: velocity_verlet") != std::string::npos);
  CHECK(o.text.find("clip = false") != std::string::npos);           // a default, filled in
  CHECK(o.text.find("time-step bounds:") != std::string::npos);
  CHECK(o.text.find("plugin libraries loaded: contact, output, integrators") != std::string::npos);
  CHECK(o.text.find("generators") == std::string::npos);              // not named, not loaded
}

TEST_CASE("a time step beyond the stable bound is refused unless forced", "[cli]") {
  const Output refused = run("run " + kScene + " --set integrator.dt=1e-4 --dry-run");
  CHECK(refused.status == 2);
  CHECK(refused.text.find("exceeds the stable bound") != std::string::npos);
  CHECK(refused.text.find("use dt <=") != std::string::npos);
  const Output forced = run("run " + kScene + " --set integrator.dt=1e-4 --dry-run --force");
  CHECK(forced.status == 0);
  CHECK(forced.text.find("continuing: --force") != std::string::npos);
}

TEST_CASE("the version flag prints the version", "[cli]") {
  const Output o = run("--version");
  CHECK(o.status == 0);
  CHECK(o.text.find("granframe ") == 0);
}

TEST_CASE("GRANFRAME_SIMD: a bad value is named in a warning and the run goes on at the CPU's level", "[cli][simd]") {
  const auto dir = std::filesystem::temp_directory_path() / ("granframe_simd_env_" + std::to_string(::getpid()));
  const std::string out = dir.string();
  const Output bad = run("run " + kScene + " --quiet -o " + out + " --set run.time=1e-5", "GRANFRAME_SIMD=avx1024");
  CHECK(bad.status == 0);
  CHECK(bad.text.find("GRANFRAME_SIMD=avx1024: expected baseline, avx2 or avx512") != std::string::npos);
  const Output good = run("run " + kScene + " --quiet -o " + out + " --set run.time=1e-5", "GRANFRAME_SIMD=baseline");
  CHECK(good.status == 0);
  CHECK(good.text.find("GRANFRAME_SIMD") == std::string::npos);
  std::filesystem::remove_all(dir);
}
