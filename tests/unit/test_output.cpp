// Output files: the results file is renamed into place at close, and results.xdmf indexes every
// snapshot for ParaView with radius, velocity and the pressure of particle_stress (docs/output.md).
#include "harness.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

using namespace granframe;
namespace fs = std::filesystem;

namespace {
// 64 touching spheres; snapshots every 100 steps, particle pressures every 200: the XDMF must
// carry pressure exactly at the steps where both exist (200, 400), and not at 100, 300.
const char* kScene = R"(
granframe: 1
seed: 3
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]], periodic: true}
particles:
  - {generate: lattice, diameter: 0.001, spacing: 0.00101, material: glass, random_velocity: 0.05,
     region: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
observers:
  - {type: snapshot, every: 100}
  - {type: particle_stress, every: 200}
output: {flush_every: 50}
run: {steps: 400}
)";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The <Grid Name="step ..."> ... </Grid> block of one snapshot.
std::string grid_of(const std::string& xdmf, const std::string& step) {
  const auto start = xdmf.find("<Grid Name=\"step " + step + "\"");
  if (start == std::string::npos) return {};
  return xdmf.substr(start, xdmf.find("</Grid>", start) - start);
}

// kScene run to its end into a fresh folder of the temporary directory (removed by the caller).
fs::path run_scene_in(const std::string& tag) {
  const fs::path dir = fs::temp_directory_path() / ("granframe_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  RunOptions o;
  o.output_dir = dir.string();
  auto t = testing::make_sim(kScene, {}, o);
  REQUIRE((*t)->run() == kExitOk);
  return dir;
}
}  // namespace

TEST_CASE("results.xdmf lists every snapshot with radius, velocity and particle_stress pressure", "[output]") {
  const fs::path dir = run_scene_in("output");
  // Closed: renamed into place, no live file; the index names the final file.
  REQUIRE(fs::exists(dir / "results.h5"));
  CHECK_FALSE(fs::exists(dir / "results.h5.tmp"));
  CHECK_FALSE(fs::exists(dir / "results.xdmf.tmp"));
  const std::string xdmf = slurp(dir / "results.xdmf");
  CHECK(xdmf.find("results.h5.tmp") == std::string::npos);
  CHECK(xdmf.find("CollectionType=\"Temporal\"") != std::string::npos);
  const std::regex grid("<Grid Name=\"step ");
  CHECK(std::distance(std::sregex_iterator(xdmf.begin(), xdmf.end(), grid), std::sregex_iterator()) == 4);
  for (const char* step : {"0000000100", "0000000200", "0000000300", "0000000400"}) {
    INFO("step " << step);
    const std::string g = grid_of(xdmf, step);
    REQUIRE_FALSE(g.empty());
    CHECK(g.find("TopologyType=\"Polyvertex\" NumberOfElements=\"64\"") != std::string::npos);
    CHECK(g.find("results.h5:/snapshots/" + std::string(step) + "/particles/position") != std::string::npos);
    CHECK(g.find("Attribute Name=\"radius\"") != std::string::npos);
    CHECK(g.find("Attribute Name=\"velocity\" AttributeType=\"Vector\"") != std::string::npos);
    const bool has_pressure = g.find("results.h5:/observers/particle_stress/" + std::string(step) + "/pressure") != std::string::npos;
    CHECK(has_pressure == (std::string(step) == "0000000200" || std::string(step) == "0000000400"));
  }
  // Every dataset the index names exists with the size it states.
  auto f = h5::File::open((dir / "results.h5").string(), false);
  auto root = f.root();
  CHECK(root.dims("xdmf/vertex_index_64") == h5::Dims{64});
  CHECK(root.read_int64("xdmf/vertex_index_64").back() == 63);
  CHECK(root.dims("observers/particle_stress/0000000400/pressure") == h5::Dims{64});
  fs::remove_all(dir);
}

TEST_CASE("a new run replaces results.h5 at its close and keeps a killed run's live file aside", "[output]") {
  const fs::path dir = fs::temp_directory_path() / ("granframe_output_keep_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "results.h5") << "previous results";
  std::ofstream(dir / "results.h5.tmp") << "left by a killed run";
  RunOptions o;
  o.output_dir = dir.string();
  auto t = testing::make_sim(kScene, {}, o);
  // (That the old results.h5 survives a run killed before its close: tests/unit/test_interrupt.cpp.)
  REQUIRE((*t)->run() == kExitOk);
  CHECK(slurp(dir / "results.h5") != "previous results");
  // The killed run's live file was moved aside, not overwritten.
  CHECK(slurp(dir / "results.h5.tmp.bak") == "left by a killed run");
  fs::remove_all(dir);
}

TEST_CASE("the timer table in /profile covers the run's steps, every part named, the set-up left out", "[output][profile]") {
  const fs::path dir = run_scene_in("profile");
  auto f = h5::File::open((dir / "results.h5").string(), false);
  auto prof = f.root().group("profile");
  const std::string report = prof.attr_string("report");
  INFO(report);
  // 400 steps of 64 spheres: the build's first force evaluation is not a step of the table.
  CHECK(report.find("time per part over 400 steps") != std::string::npos);
  for (const char* part : {"(kernel) contact geometry", "(kernel) force assembly", "elastic/linear", "velocity_verlet",
                           "snapshot", "particle_stress"})
    CHECK(report.find(part) != std::string::npos);
  const std::vector<double> seconds = prof.read_double("seconds");
  std::istringstream names(prof.read_string("names"));
  std::size_t named = 0;
  for (std::string line; std::getline(names, line);) ++named;
  CHECK(named == seconds.size());
  double total = 0;
  for (double s : seconds) {
    CHECK(s >= 0);
    total += s;
  }
  // The report's own total is the sum of the slots: "(x s measured, y s per particle-step)".
  std::smatch m;
  REQUIRE(std::regex_search(report, m, std::regex(R"(\(([0-9.e+-]+) s measured, ([0-9.e+-]+) s per particle-step\))")));
  CHECK(std::stod(m[1]) == Approx(total).epsilon(0.01).margin(1e-4));
  CHECK(std::stod(m[2]) == Approx(total / (400.0 * 64)).epsilon(0.01));
  fs::remove_all(dir);

  // Against a clock: the slots time disjoint parts of the steps, so over steps timed from outside
  // their sum is at most the elapsed time, and it misses only the few statements between slots.
  auto t = testing::make_sim(kScene);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 400; ++k) (*t)->step();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double timed = 0;
  for (double s : (*t)->timers().seconds) timed += s;
  INFO("timer slots " << timed << " s, clock " << elapsed << " s");
  CHECK(timed <= elapsed);
  CHECK(timed >= 0.5 * elapsed);
}
