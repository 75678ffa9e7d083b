// Isotropic compaction of a dry granular gas by the wall_box servo, relaxed to equilibrium: the
// wall pressure holds its target and the stress from the particles' moment tensors equals it.
#include "harness.hpp"

#include <granframe/snapshot.hpp>

#include <catch2/catch.hpp>

#include <cmath>

using namespace granframe;

namespace {

// 250 spheres of the paper's mix (1, 1.5, 2 mm in equal numbers) placed at solid fraction 0.25
// in a 13 mm box, frictionless (the friction plugin is not needed for the statics checked here).
const char* kCompactionScene = R"(
granframe: 1
seed: 1
materials: {glass: {density: 2700}}
particles:
  - generate: random
    count: 250
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    material: glass
    region: {box: [[0, 0, 0], [0.013, 0.013, 0.013]]}
domain: {box: [[0, 0, 0], [0.013, 0.013, 0.013]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  - name: compact
    until: {equilibrium: {}, max_time: 0.8}
)";

// Sum over particles of M_i = sum_j f^ij (x) r^ij, with f^ij the force on i and r^ij the branch
// vector from i's centre to the contact point. A pair contributes f^ij (x) (b_i - b_j) (its two
// terms, f^ji = -f^ij); a wall contact contributes f (x) b_i. Built from the contact tables only.
Mat3 moment_sum(Simulation& sim) {
  Mat3 m = Mat3::Zero();
  const auto& p = sim.particles();
  for (const ContactTable* t : {&sim.pairs(), &sim.wall_contacts()}) {
    for (std::size_t c = 0; c < t->size(); ++c) {
      if (!t->active[c]) continue;
      const Vec3 f = -(t->fn_contact[c] + t->fn_cohesion[c]) * t->normal[c] + t->ft[c];
      Vec3 lever = branch_i(p.radius[t->i[c]], t->gap[c], t->normal[c]);
      if (!t->walls()) lever -= branch_j(p.radius[t->j[c]], t->gap[c], t->normal[c]);
      m += f * lever.transpose();
    }
  }
  return m;
}

}  // namespace

TEST_CASE("isotropic servo compaction to 100 Pa: wall pressure on target, sum of moment tensors / V equals it",
          "[walls][compaction][equilibrium]") {
  auto t = testing::make_sim(kCompactionScene);
  auto& sim = **t;
  bool reached = false;
  sim.context().events.subscribe("equilibrium_reached", [&](const Event&) { reached = true; });
  REQUIRE(sim.run_stages() == 0);
  CHECK(reached);

  const auto& w = sim.domain().walls;
  REQUIRE(w.size() == 6);
  Vec3 length;
  for (int a = 0; a < 3; ++a) length[a] = w[2 * a + 1].point[a] - w[2 * a].point[a];
  const double volume = length.prod();
  double wall_pressure = 0;
  for (int k = 0; k < 6; ++k) {
    const int a = k / 2;
    wall_pressure += -w[k].force.dot(w[k].normal) / (length[(a + 1) % 3] * length[(a + 2) % 3]) / 6;
  }
  // The gas was compacted: solid fraction from ~0.25 to a jammed value (frictionless, with
  // walls 6 diameters apart: measured 0.56-0.58 over seeds).
  double solid = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) solid += 4.0 / 3.0 * M_PI * std::pow(sim.particles().radius[i], 3);
  INFO("solid fraction " << solid / volume << ", wall pressure " << wall_pressure << " Pa, time " << sim.context().time);
  CHECK(solid / volume > 0.5);
  CHECK(solid / volume < 0.66);

  CHECK(wall_pressure == Approx(100).epsilon(0.01));

  // Tension-positive tensor: the mean stress is -tr/3, compression positive like the walls'.
  const Mat3 stress = moment_sum(sim) / volume;
  const double moment_pressure = -stress.trace() / 3;
  INFO("moment-tensor pressure " << moment_pressure << " Pa; diagonal " << stress(0, 0) << ", " << stress(1, 1) << ", "
                                 << stress(2, 2));
  CHECK(moment_pressure == Approx(wall_pressure).epsilon(0.02));
  // Isotropic: each diagonal component holds the pressure too, and the tensor is symmetric
  // (no torques without friction) to within the unbalanced forces.
  for (int a = 0; a < 3; ++a) CHECK(-stress(a, a) == Approx(wall_pressure).epsilon(0.05));
  CHECK(std::abs(stress(0, 1) - stress(1, 0)) < 0.01 * wall_pressure);
}
