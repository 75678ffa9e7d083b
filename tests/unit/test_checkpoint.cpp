// Checkpoints: a run stopped mid-stage and resumed ends in the same state as an uninterrupted
// run (one thread), and the results file continues without duplicated series rows.
#include "harness.hpp"

#include <catch2/catch.hpp>

#include <filesystem>

using namespace granframe;
namespace fs = std::filesystem;

namespace {
// 64 spheres with random velocities in a periodic box: many collisions, rebuilds and
// made/broken contacts, so any state the checkpoint forgot would show in the positions.
const char* kScene = R"(
granframe: 1
seed: 7
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]], periodic: true}
particles:
  - {generate: lattice, diameter: 0.001, spacing: 0.0012, material: glass, random_velocity: 0.05,
     region: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.3}
observers:
  - {type: snapshot, at: end}
output: {series_every: 50}
stages:
  - {name: first, until: {steps: 400}}
  - {name: second, set: {integrator.dt: 5.0e-7}, until: {steps: 600}}
)";

std::vector<Vec3> run_scene(const fs::path& dir, std::int64_t stop_at = -1, const std::string& resume = "",
                            int* status = nullptr) {
  RunOptions o;
  o.output_dir = dir.string();
  o.stop_at_step = stop_at;
  o.resume = resume;
  auto t = testing::make_sim(kScene, {}, o);
  const int s = (*t)->run();
  if (status) *status = s;
  // Positions ordered by global id, for comparison across runs.
  auto& p = (*t)->particles();
  std::vector<Vec3> x(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) x[p.id[i]] = p.position[i];
  return x;
}
}  // namespace

TEST_CASE("a resumed run reproduces the uninterrupted run", "[checkpoint]") {
  const fs::path a = fs::temp_directory_path() / "granframe_ckpt_a", b = fs::temp_directory_path() / "granframe_ckpt_b";
  fs::remove_all(a);
  fs::remove_all(b);
  int status = -1;
  const auto reference = run_scene(a, -1, "", &status);
  REQUIRE(status == kExitOk);
  // Stop mid-way through the second stage (step 650 of 1000), then resume from the checkpoint.
  const auto stopped = run_scene(b, 650, "", &status);
  REQUIRE(status == kExitInterrupted);
  REQUIRE(fs::exists(b / "checkpoint.h5"));
  REQUIRE_FALSE(fs::exists(b / "checkpoint.h5.tmp"));
  const auto resumed = run_scene(b, -1, (b / "checkpoint.h5").string(), &status);
  REQUIRE(status == kExitOk);
  REQUIRE(resumed.size() == reference.size());
  double moved = 0, worst = 0;
  for (std::size_t k = 0; k < reference.size(); ++k) {
    worst = std::max(worst, (resumed[k] - reference[k]).norm());
    moved = std::max(moved, (stopped[k] - reference[k]).norm());
  }
  CHECK(moved > 1e-6);    // the stop really happened before the end: positions differ there
  CHECK(worst < 1e-15);   // round-off (the order of operations is the same)

  auto f = h5::File::open((b / "results.h5").string(), false);
  auto root = f.root();
  const auto steps = root.read_double("series/step");
  REQUIRE(steps.size() >= 2);
  for (std::size_t k = 1; k < steps.size(); ++k) CHECK(steps[k] > steps[k - 1]);  // no duplicated rows
  CHECK(steps.back() == 1000);
  CHECK(root.read_double("series/time").size() == steps.size());
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("resuming from a file that is not a checkpoint is a clear usage error", "[checkpoint]") {
  const fs::path bad = fs::temp_directory_path() / "granframe_not_a_checkpoint.h5";
  { h5::File::create(bad.string()); }
  RunOptions o;
  o.resume = bad.string();
  CHECK_THROWS_WITH(testing::make_sim(kScene, {}, o), Catch::Contains("not a granframe checkpoint"));
  fs::remove(bad);
}

TEST_CASE("a checkpoint resumes in a scene that appends stages with their own stop conditions", "[checkpoint]") {
  const fs::path dir = fs::temp_directory_path() / "granframe_ckpt_append";
  fs::remove_all(dir);
  int status = -1;
  run_scene(dir, -1, "", &status);
  REQUIRE(status == kExitOk);
  const std::string checkpoint = (dir / "checkpoint.h5").string();
  REQUIRE(fs::exists(checkpoint));
  // The third stage's condition is a component the checkpoint does not have: it starts fresh.
  const std::string appended = std::string(kScene) +
      "  - {name: third, until: {equilibrium: {kinetic_energy: 1.0e-30}, max_time: 1.0e-4, on_limit: continue}}\n";
  RunOptions o;
  o.output_dir = (dir / "appended").string();
  o.resume = checkpoint;
  auto t = testing::make_sim(appended, {}, o);
  CHECK((*t)->run() == kExitOk);
  CHECK((*t)->context().step == 1000 + 100);  // 0.1 ms at the base dt (a stage's set ends with it)
  {  // its new results file names the scene it ran and the checkpoint it came from
    auto f = h5::File::open((dir / "appended" / "results.h5").string(), false);
    auto root = f.root();
    REQUIRE(root.exists("meta"));
    auto meta = root.open_group("meta");
    CHECK_THAT(meta.attr_string("scene_yaml"), Catch::Contains("name: third"));
    CHECK(meta.attr_string("resumed_from") == checkpoint);
  }

  // A condition on a stage the checkpoint has already entered is not an appended stage.
  std::string changed = kScene;
  const std::string second = "until: {steps: 600}";
  changed.replace(changed.find(second), second.size(), "until: {equilibrium: {}, max_time: 1.0}");
  RunOptions o2;
  o2.output_dir = (dir / "changed").string();
  o2.resume = checkpoint;
  CHECK_THROWS_WITH(testing::make_sim(changed, {}, o2), Catch::Contains("only adds stages after the checkpoint's stage"));
  fs::remove_all(dir);
}
