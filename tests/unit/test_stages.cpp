// Stages: end conditions, limits (exit 4), set: lasting one stage, observer triggers.
#include "harness.hpp"
#include "run/progress.hpp"

#include <catch2/catch.hpp>

#include <filesystem>

using namespace granframe;

namespace {
const char* kBase = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005, velocity: [0.01, 0, 0]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
)";
}

TEST_CASE("stages end on steps and on time, in order", "[stages]") {
  auto t = testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: a, until: {steps: 10}}
  - {name: b, until: {time: 2.0e-5}}
)");
  CHECK((*t)->run_stages() == kExitOk);
  CHECK((*t)->context().step == 30);
  CHECK((*t)->particles().position[0][0] == Approx(0.01 * 30e-6));  // free flight
}

TEST_CASE("a stage limit reached before its condition gives exit status 4", "[stages]") {
  auto t = testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: a, until: {event: never_happens, max_steps: 5}}
  - {name: b, until: {steps: 10}}
)");
  CHECK((*t)->run_stages() == kExitLimit);
  CHECK((*t)->context().step == 5);  // the later stage did not run
}

TEST_CASE("on_limit: continue ends a stage at its limit and goes on with the next", "[stages]") {
  auto t = testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: a, until: {event: never_happens, max_steps: 5, on_limit: continue}}
  - {name: b, until: {steps: 10}}
)");
  CHECK((*t)->run_stages() == kExitOk);
  CHECK((*t)->context().step == 15);
}

TEST_CASE("on_limit: continue is noted in the results file", "[stages][output]") {
  const auto dir = std::filesystem::temp_directory_path() / "granframe_test_on_limit";
  std::filesystem::remove_all(dir);
  RunOptions o;
  o.output_dir = dir.string();
  auto t = testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: a, until: {event: never_happens, max_steps: 5, on_limit: continue}}
  - {name: b, until: {steps: 3}}
)", {}, o);
  REQUIRE((*t)->run() == kExitOk);
  auto f = h5::File::open((dir / "results.h5").string(), false);
  auto g = f.root().open_group("stages_at_limit");
  CHECK(g.children() == std::vector<std::string>{"a"});
  CHECK(g.open_group("a").attr_int64("step") == 5);
  CHECK(g.open_group("a").attr_string("limit") == "max_steps = 5");
  std::filesystem::remove_all(dir);
}

TEST_CASE("on_limit takes stop or continue, with a limit", "[stages][errors]") {
  CHECK_THROWS_WITH(testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: a, until: {event: x, max_steps: 5, on_limit: carry_on}}
)"), Catch::Contains("on_limit") && Catch::Contains("expected 'stop'") && Catch::Contains("carry_on"));
  CHECK_THROWS_WITH(testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: a, until: {event: x, on_limit: continue}}
)"), Catch::Contains("on_limit needs a limit"));
}

TEST_CASE("a stage's set: lasts for that stage only", "[stages]") {
  auto t = testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: fine, set: {integrator.dt: 1.0e-7}, until: {steps: 10}}
  - {name: normal, until: {steps: 10}}
)");
  auto& sim = **t;
  REQUIRE(sim.run_stages() == kExitOk);
  // 10 steps of 1e-7 then 10 of 1e-6 — only if the integrator was reconfigured and restored.
  CHECK(sim.particles().position[0][0] == Approx(0.01 * (10e-7 + 10e-6)));
  CHECK(sim.scene().integrator.params.real("dt") == 1.0e-6);
}

TEST_CASE("observers fire on their triggers and write their groups", "[stages][output]") {
  const auto dir = std::filesystem::temp_directory_path() / "granframe_test_triggers";
  std::filesystem::remove_all(dir);
  RunOptions o;
  o.output_dir = dir.string();
  auto t = testing::make_sim(std::string(kBase) + R"(
observers:
  - {type: snapshot, name: every10, every: 10}
  - {type: snapshot, name: ends, at: [start, end]}
output: {series_every: 5}
stages:
  - {name: a, until: {steps: 25}}
)", {}, o);
  REQUIRE((*t)->run() == kExitOk);
  auto f = h5::File::open((dir / "results.h5").string(), false);
  auto root = f.root();
  // snapshots at 0 (start), 10, 20 (every 10), 25 (end)
  CHECK(root.open_group("snapshots").children() == std::vector<std::string>{"0000000000", "0000000010", "0000000020", "0000000025"});
  auto steps = root.read_double("series/step");
  CHECK(steps == std::vector<double>{0, 5, 10, 15, 20, 25});
  CHECK(root.open_group("meta").attr_string("scene_yaml").find("every10") != std::string::npos);
  auto pos = root.read_double("snapshots/0000000025/particles/position");
  REQUIRE(pos.size() == 3);
  CHECK(pos[0] == Approx(0.01 * 25e-6));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a stage that sets the integrator's dt moves the clock by that dt, and the next stage restores it",
          "[stages]") {
  // 10 steps of 1e-6 s, 10 of 4e-6 s, 10 of 1e-6 s again: t = 6e-5 s; the free sphere has moved
  // 0.01 m/s * 6e-5 s. With the clock stuck at the first dt, t would read 3e-5 s.
  auto t = testing::make_sim(std::string(kBase) + R"(
stages:
  - {name: fine, until: {steps: 10}}
  - {name: coarse, set: {integrator.dt: 4.0e-6}, until: {steps: 10}}
  - {name: fine_again, until: {steps: 10}}
)");
  REQUIRE((*t)->run_stages() == kExitOk);
  CHECK((*t)->context().time == Approx(6e-5).epsilon(1e-12));
  CHECK((*t)->context().dt == 1e-6);
  CHECK((*t)->particles().position[0][0] == Approx(0.01 * 6e-5).epsilon(1e-12));
}

TEST_CASE("the progress line's stage progress comes from the stage's end, else from its limit", "[stages][progress]") {
  StageInfo info{"s", 0, 1.0, 1000};
  StageSpec timed;
  timed.time = 0.5;
  // 0.1 s into a 0.5 s stage at dt = 1e-3 s: a fifth done, 400 steps left.
  auto p = stage_progress(timed, info, 1100, 1.1, 1e-3);
  CHECK(p.fraction == Approx(0.2));
  CHECK(p.steps_left == Approx(400));
  CHECK_FALSE(p.bounded_by_limit);
  StageSpec counted;
  counted.steps = 400;
  counted.max_time = 10;  // a limit does not bound a stage with an end of its own
  p = stage_progress(counted, info, 1100, 1.1, 1e-3);
  CHECK(p.fraction == Approx(0.25));
  CHECK(p.steps_left == Approx(300));
  CHECK_FALSE(p.bounded_by_limit);
  StageSpec waiting;  // a condition with a limit: at most this far, at most this long
  waiting.condition = ComponentSpec{};
  waiting.max_steps = 1000;
  p = stage_progress(waiting, info, 1100, 1.1, 1e-3);
  CHECK(p.fraction == Approx(0.1));
  CHECK(p.steps_left == Approx(900));
  CHECK(p.bounded_by_limit);
  StageSpec open;  // a condition without a limit: unknown
  open.condition = ComponentSpec{};
  p = stage_progress(open, info, 1100, 1.1, 1e-3);
  CHECK(p.fraction < 0);
  CHECK(p.steps_left < 0);
}
