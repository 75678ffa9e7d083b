// Run-time guards stop a run with exit status 3, a diagnosis naming step, particles and a
// suggested time step, and a results file that is closed and readable with /diagnostics.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <filesystem>

#include <unistd.h>

using namespace granframe;
namespace fs = std::filesystem;

namespace {
struct Stopped {
  int status;
  std::string reason, report;
};

Stopped run_until_stopped(const std::string& yaml, bool force = false) {
  // A folder of this process and call: `ctest -j` runs the cases side by side.
  static int calls = 0;
  const fs::path dir = fs::temp_directory_path() / fmt::format("granframe_guard_test_{}_{}", ::getpid(), calls++);
  fs::remove_all(dir);
  RunOptions o;
  o.output_dir = dir.string();
  o.force = force;
  Stopped s{-1, "", ""};
  {
    auto t = testing::make_sim(yaml, {}, o);
    s.status = (*t)->run();
  }
  auto f = h5::File::open((dir / "results.h5").string(), false);  // closed cleanly: it opens
  auto root = f.root();
  if (root.exists("diagnostics")) {
    s.reason = root.open_group("diagnostics").attr_string("reason");
    s.report = root.open_group("diagnostics").read_string("report");
  }
  CHECK(root.read_double("series/time").size() >= 1);
  f.close();
  fs::remove_all(dir);
  return s;
}

std::string pair(double speed, double kn, double dt, const std::string& extra = "") {
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [-0.00051, 0, 0], radius: 0.0005, velocity: [{v}, 0, 0]}}
  - add: {{position: [0.00051, 0, 0], radius: 0.0005, velocity: [-{v}, 0, 0]}}
integrator: {{type: velocity_verlet, dt: {dt}}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
run: {{time: 0.002}}
{extra}
)", fmt::arg("v", speed), fmt::arg("kn", kn), fmt::arg("dt", dt), fmt::arg("extra", extra));
}
}  // namespace

TEST_CASE("an overlap beyond the guard fraction stops the run with a diagnosis", "[guards]") {
  // 10 m/s into a 10 N/m spring: the overlap would reach v sqrt(m/k) ~ 2.7 mm > radius.
  const auto s = run_until_stopped(pair(10.0, 10, 1e-6));
  CHECK(s.status == kExitUnstable);
  CHECK(s.reason.find("overlap of") != std::string::npos);
  CHECK(s.report.find("between particle 0") != std::string::npos);
  CHECK(s.report.find("suggested time step") != std::string::npos);
}

// 27 spheres touching in a periodic box, so contacts persist; dt = 1.5e-4 s against the stable
// 2/omega0 = 5.3e-5 s of the 1 mm pair: every contact amplifies each step. `guards:` follows.
constexpr const char* kForcedLattice = R"(
granframe: 1
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.003, 0.003, 0.003]], periodic: true}
particles:
  - {generate: lattice, diameter: 0.001, spacing: 0.001, material: glass, random_velocity: 0.01,
     region: {box: [[0, 0, 0], [0.003, 0.003, 0.003]]}}
integrator: {type: velocity_verlet, dt: 1.5e-4}
interactions:
  - {type: elastic/linear, kn: 1000}
run: {time: 0.1}
)";

TEST_CASE("a time step beyond stability (forced) blows up and is stopped, not written as NaN", "[guards]") {
  const auto s = run_until_stopped(std::string(kForcedLattice) + "guards: {max_overlap_fraction: 1000}\n", true);
  CHECK(s.status == kExitUnstable);
  // omega0 dt = 5.6 > 2: the contact-stability guard names the first unstable contact.
  CHECK(s.reason.find("beyond the integrator's stability limit") != std::string::npos);
  // pi/omega0/20 = 4.18e-6 s (20 steps per contact) is tighter than half of 2/omega0 = 5.3e-5 s.
  CHECK(s.report.find("suggested time step <= 4.18e-06") != std::string::npos);
  INFO(s.report);
}

TEST_CASE("without the contact-stability guard the energy guard stops the same blow-up", "[guards]") {
  const auto s = run_until_stopped(
      std::string(kForcedLattice) + "guards: {max_overlap_fraction: 1000, contact_stability: false}\n", true);
  CHECK(s.status == kExitUnstable);
  const bool named = s.reason.find("kinetic energy grew") != std::string::npos || s.reason.find("non-finite") != std::string::npos;
  CHECK(named);
  CHECK(s.report.find("suggested time step <= 4.18e-06") != std::string::npos);
}

TEST_CASE("a particle leaving an explicit box stops the run", "[guards]") {
  const auto s = run_until_stopped(R"(
granframe: 1
materials: {glass: {density: 2700}}
domain: {box: [[-0.002, -0.002, -0.002], [0.002, 0.002, 0.002]]}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005, velocity: [1, 0, 0]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.01}
)");
  CHECK(s.status == kExitUnstable);
  CHECK(s.reason.find("left the domain") != std::string::npos);
}

TEST_CASE("guards stay quiet on a sound run", "[guards]") {
  const auto s = run_until_stopped(pair(0.05, 1000, 1e-6));
  CHECK(s.status == kExitOk);
  CHECK(s.reason.empty());
}
