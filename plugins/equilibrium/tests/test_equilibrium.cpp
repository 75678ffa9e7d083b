// The equilibrium condition: met by a relaxed packing, not by a moving one, a pushed-apart one,
// a gas at rest, or a packing with one contact outside the Coulomb cone.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <filesystem>
#include <random>

using namespace granframe;

namespace {

// 3 x 3 x 3 spheres of 1 mm on a cubic lattice of spacing 0.999 mm, inside fixed walls 2.996 mm
// apart (2 spacings + 2 (radius - overlap)): every contact, particle and wall, overlaps by 1 um,
// a static state where every force (1e-3 N) balances by symmetry; optionally with random
// velocity components up to random_speed.
std::string squeezed_lattice(const std::string& condition, double random_speed = 0,
                             const std::string& until_extra = ", max_time: 0.05") {
  const double d = 1e-3, a = 0.999e-3, overlap = d - a;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-random_speed, random_speed);
  std::string items;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y)
      for (int z = 0; z < 3; ++z) {
        const Vec3 pos = Vec3::Constant(d / 2 - overlap) + a * Vec3(x, y, z);
        items += fmt::format("  - add: {{position: [{:.17g}, {:.17g}, {:.17g}], radius: {}, velocity: [{}, {}, {}], "
                             "material: glass}}\n",
                             pos[0], pos[1], pos[2], d / 2, u(rng), u(rng), u(rng));
      }
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
{items}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
boundaries:
  - {{type: boundary/wall_box, mode: fixed, box: [[0, 0, 0], [{box:.17g}, {box:.17g}, {box:.17g}]]}}
stages:
  - {{name: relax, until: {{equilibrium: {cond}{until}}}}}
)", fmt::arg("items", items), fmt::arg("box", 2 * a + d - 2 * overlap), fmt::arg("cond", condition),
                     fmt::arg("until", until_extra));
}

Condition& condition_of(Simulation& sim) {
  auto* c = dynamic_cast<Condition*>(sim.component("equilibrium"));
  REQUIRE(c != nullptr);
  return *c;
}

}  // namespace

TEST_CASE("equilibrium is met by a relaxed squeezed lattice and emits equilibrium_reached", "[equilibrium]") {
  auto t = testing::make_sim(squeezed_lattice("{check_every: 10}"));
  auto& sim = **t;
  REQUIRE(sim.particles().size() == 27);
  int events = 0;
  sim.context().events.subscribe("equilibrium_reached", [&](const Event& e) {
    ++events;
    CHECK(e.values.at("unbalanced_force") < 1e-3);
  });
  REQUIRE(sim.run_stages() == 0);
  CHECK(events == 1);
  // The lattice starts at rest with every force balanced, so the first checks pass: three in a row.
  CHECK(sim.context().step == 30);
}

TEST_CASE("equilibrium is not met while the packing moves", "[equilibrium]") {
  // Velocity components up to 10 mm/s: kinetic energy ~3 % of the elastic energy stored (108
  // contacts of 5e-10 J), and damping forces (~6e-4 N) comparable to the contact forces.
  auto t = testing::make_sim(squeezed_lattice("{check_every: 1, consecutive: 1}", 0.01));
  auto& sim = **t;
  auto& cond = condition_of(sim);
  for (int s = 0; s < 20; ++s) {
    sim.step();
    CHECK_FALSE(cond.satisfied(sim.context()));
  }
  // Given time, the damping relaxes it and the same condition is met.
  bool met = false;
  int steps = 20;
  for (; steps < 50000 && !met; ++steps) {
    sim.step();
    met = cond.satisfied(sim.context());
  }
  INFO("relaxed after " << steps << " steps");
  CHECK(met);
  // The velocities decay as exp(-alpha_n omega0 t), 1/(alpha_n omega0) = 33 us for a 1 mm pair;
  // the unbalanced forces (damping ~ velocity) must fall from ~0.6 to 1e-3 of the contact
  // force: ln(600) x 33 us = 210 us at the least. (Measured: 295 steps.)
  CHECK(steps > 200);
}

TEST_CASE("equilibrium needs balanced forces: two overlapping spheres at rest do not qualify", "[equilibrium]") {
  // At rest (kinetic energy 0) but each sphere carries its whole contact force unbalanced.
  const std::string yaml = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005, material: glass}
  - add: {position: [0.00099, 0, 0], radius: 0.0005, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
stages:
  - {name: s, until: {equilibrium: {check_every: 1, consecutive: 1}, max_steps: 10}}
)";
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  // Exit 4: the limit came first.
  CHECK(sim.run_stages() == 4);
}

TEST_CASE("equilibrium is not met by a gas at rest (no force-carrying contact)", "[equilibrium]") {
  const std::string yaml = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005, material: glass}
  - add: {position: [0.003, 0, 0], radius: 0.0005, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
stages:
  - {name: s, until: {equilibrium: {check_every: 1, consecutive: 1}, max_steps: 10}}
)";
  auto t = testing::make_sim(yaml);
  CHECK((*t)->run_stages() == 4);
}

TEST_CASE("equilibrium reads friction_mobilisation: one contact at the Coulomb cone blocks it", "[equilibrium]") {
  auto t = testing::make_sim(squeezed_lattice("{check_every: 1, consecutive: 1}"));
  auto& sim = **t;
  auto& cond = condition_of(sim);
  sim.step();
  REQUIRE(cond.satisfied(sim.context()));  // no friction column: the cone part is vacuous
  // Stand in for friction/viscous_coulomb: its column, with one active contact at the cone.
  auto& pairs = sim.pairs();
  const int slot = pairs.register_state("friction_mobilisation");
  std::size_t active = 0;
  while (active < pairs.size() && !pairs.active[active]) ++active;
  REQUIRE(active < pairs.size());
  auto mobilisation = pairs.state(slot);
  std::fill(mobilisation.begin(), mobilisation.end(), 0.5);
  mobilisation[active] = 1.0;  // on the cone: "strictly inside" fails
  sim.step();
  CHECK_FALSE(cond.satisfied(sim.context()));
  mobilisation = pairs.state(slot);
  mobilisation[active] = 0.999;
  sim.step();
  CHECK(cond.satisfied(sim.context()));
}

TEST_CASE("equilibrium's cone_min_force leaves contacts with little elastic force out of the Coulomb test",
          "[equilibrium]") {
  // Every contact of the squeezed lattice carries the mean force: a threshold of half the mean
  // keeps them all in the test, twice the mean leaves them all out.
  for (double fraction : {0.5, 2.0}) {
    auto t = testing::make_sim(squeezed_lattice(fmt::format("{{check_every: 1, consecutive: 1, cone_min_force: {}}}", fraction)));
    auto& sim = **t;
    auto& cond = condition_of(sim);
    auto& pairs = sim.pairs();
    const int slot = pairs.register_state("friction_mobilisation");
    sim.step();
    auto mobilisation = pairs.state(slot);
    std::fill(mobilisation.begin(), mobilisation.end(), 3.0);
    INFO("cone_min_force = " << fraction);
    CHECK(cond.satisfied(sim.context()) == (fraction > 1));
  }
}

TEST_CASE("equilibrium's outside_cone_fraction tolerates that fraction of contacts outside the cone", "[equilibrium]") {
  // The squeezed lattice has 54 pair contacts; one at the cone is 1.9 % of them (the walls'
  // contacts get no column here, so only the pairs are tested).
  for (double fraction : {0.01, 0.02}) {
    auto t = testing::make_sim(
        squeezed_lattice(fmt::format("{{check_every: 1, consecutive: 1, outside_cone_fraction: {}}}", fraction)));
    auto& sim = **t;
    auto& cond = condition_of(sim);
    auto& pairs = sim.pairs();
    const int slot = pairs.register_state("friction_mobilisation");
    sim.step();
    auto mobilisation = pairs.state(slot);
    std::size_t active = 0, first = pairs.size();
    for (std::size_t c = 0; c < pairs.size(); ++c)
      if (pairs.active[c]) {
        ++active;
        if (first == pairs.size()) first = c;
      }
    REQUIRE(active == 54);
    mobilisation[first] = 2.0;
    INFO("outside_cone_fraction = " << fraction);
    CHECK(cond.satisfied(sim.context()) == (fraction > 1.0 / 54));
  }
}

TEST_CASE("a stage waiting for equilibrium, stopped and resumed mid-streak, ends at the same step", "[equilibrium][checkpoint]") {
  namespace fs = std::filesystem;
  const std::string scene = squeezed_lattice("{check_every: 10, consecutive: 5}", 0.01);
  auto end_step = [&](const fs::path& dir, std::int64_t stop_at, const std::string& resume) {
    RunOptions o;
    o.output_dir = dir.string();
    o.stop_at_step = stop_at;
    o.resume = resume;
    auto t = testing::make_sim(scene, {}, o);
    const int status = (*t)->run();
    return std::pair<int, std::int64_t>(status, (*t)->context().step);
  };
  const fs::path a = fs::temp_directory_path() / "granframe_eq_ckpt_a", b = fs::temp_directory_path() / "granframe_eq_ckpt_b";
  fs::remove_all(a);
  fs::remove_all(b);
  const auto reference = end_step(a, -1, "");
  REQUIRE(reference.first == 0);
  // Stop two checks before the end: the checkpoint holds a streak of three passing checks.
  const auto stopped = end_step(b, reference.second - 15, "");
  REQUIRE(stopped.first == kExitInterrupted);
  REQUIRE(stopped.second == reference.second - 15);
  REQUIRE(fs::exists(b / "checkpoint.h5"));
  const auto resumed = end_step(b, -1, (b / "checkpoint.h5").string());
  CHECK(resumed.first == 0);
  CHECK(resumed.second == reference.second);
  fs::remove_all(a);
  fs::remove_all(b);
}
