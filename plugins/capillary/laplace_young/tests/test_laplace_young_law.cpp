// capillary/laplace_young in a simulation, against the Laplace-Young solver run here: a pair
// pulled apart through its rupture gap, and a wet tetrahedron relaxed to its contacts.
#include "harness.hpp"

#include <capillary/laplace_young/solver.hpp>
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <numbers>

using namespace granframe;
namespace ly = granframe::laplace_young;

TEST_CASE("pulled apart, the laplace_young force follows the solver and is zero past its rupture gap",
          "[laws][capillary][laplace_young]") {
  // Both spheres fixed, moving apart at 5 mm/s each from contact (1e-8 m of gap a step); the law
  // is the capillary/richefeu scene's with one line changed. Expected values: the solver itself
  // (F = 2 pi gamma times its F/(2 pi gamma)), within the table's 1 %.
  const double ri = 0.0005, rj = 0.00075, v = 1e-12, gamma = 0.0637, theta = 0.0, speed = 0.005, dt = 1e-6;
  auto t = testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [0, 0, 0], radius: {ri}, velocity: [-{s}, 0, 0], fixed: true}}
  - add: {{position: [{x}, 0, 0], radius: {rj}, velocity: [{s}, 0, 0], fixed: true}}
integrator: {{type: velocity_verlet, dt: {dt}}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: capillary/laplace_young, surface_tension: {gamma}, contact_angle: {theta}}}
liquid: {{type: liquid/homogeneous, bridge_volume: {v}}}
run: {{time: 1}}
)", fmt::arg("ri", ri), fmt::arg("rj", rj), fmt::arg("x", ri + rj), fmt::arg("s", speed), fmt::arg("dt", dt),
                                         fmt::arg("gamma", gamma), fmt::arg("theta", theta), fmt::arg("v", v)));
  auto& sim = **t;
  const ly::Pair pair{ri, rj, theta};
  const double rupture = ly::rupture_gap(pair, v), two_pi_gamma = 2 * std::numbers::pi * gamma;
  const int steps = static_cast<int>(1.3 * rupture / (2 * speed * dt));
  double worst = 0, largest_bonded_gap = -1, smallest_free_gap = 1;
  int compared = 0;
  for (int s = 0; s < steps; ++s) {
    sim.step();
    auto& pairs = sim.pairs();
    if (pairs.size() == 0) continue;
    const double gap = pairs.gap[0], f = -pairs.fn_cohesion[0];
    if (pairs.active[0]) {
      largest_bonded_gap = std::max(largest_bonded_gap, gap);
      if (s % 500 == 0) {
        const auto b = ly::solve(pair, std::max(gap, 0.0), v);
        REQUIRE(b);
        worst = std::max(worst, std::abs(f / (two_pi_gamma * b->force()) - 1));
        ++compared;
      }
    } else {
      smallest_free_gap = std::min(smallest_free_gap, gap);
      REQUIRE(f == 0.0);
    }
  }
  INFO("solver's rupture gap " << rupture << " m, largest bonded gap " << largest_bonded_gap << ", smallest free "
                               << smallest_free_gap << ", worst force error " << worst);
  CHECK(compared > 15);
  CHECK(worst < 0.01);
  // The bridge breaks at the table's rupture gap, within 1 % of the solver's.
  CHECK(largest_bonded_gap > 0.99 * rupture);
  CHECK(smallest_free_gap < 1.01 * rupture);
  CHECK(smallest_free_gap > largest_bonded_gap);
  // Its liquid went back to the spheres.
  const int film = sim.particles().find_field("film_volume");
  REQUIRE(film >= 0);
  CHECK(sim.particles().field(film)[0] + sim.particles().field(film)[1] == Approx(v).epsilon(1e-14));
}

TEST_CASE("a wet tetrahedron held by laplace_young bridges relaxes to overlaps F0/kn, F0 the solver's",
          "[laws][capillary][laplace_young][wet]") {
  // Four 0.5 mm spheres at the corners of a regular tetrahedron, 10 um apart, bridges of 1e-11 m^3
  // (V/R^3 = 0.08), contact angle 0.3 rad. The bridges pull the spheres into contact; damped, they
  // settle where each sphere's three pair forces cancel. The three directions from a corner are
  // independent, so each pair force vanishes: kn |gap| = F0, F0 the bridge force at contact (the
  // solver's 2 pi gamma F/(2 pi gamma), within the table's 1 %). Settling: omega0 = 3.8e4 rad/s,
  // decay time 1/(alpha omega0) = 5e-5 s at alpha_n = 0.5; 10 ms is 200 of them.
  const double R = 0.0005, V = 1e-11, gamma = 0.072, theta = 0.3, kn = 1000, gap0 = 1e-5;
  const double side = 2 * R + gap0, h = side / std::sqrt(2.0);
  std::string spheres;
  for (auto [x, y, z] : {std::array<double, 3>{h, h, h}, {h, -h, -h}, {-h, h, -h}, {-h, -h, h}})
    spheres += fmt::format("  - add: {{position: [{:.17g}, {:.17g}, {:.17g}], radius: {}}}\n", 0.5 * x, 0.5 * y, 0.5 * z, R);
  auto t = testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
{spheres}integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
  - {{type: damping/normal_viscous, alpha_n: 0.5}}
  - {{type: capillary/laplace_young, surface_tension: {gamma}, contact_angle: {theta}}}
liquid: {{type: liquid/homogeneous, bridge_volume: {V}}}
run: {{time: 0.01}}
)", fmt::arg("spheres", spheres), fmt::arg("kn", kn), fmt::arg("gamma", gamma), fmt::arg("theta", theta),
                                         fmt::arg("V", V)));
  auto& sim = **t;
  REQUIRE(sim.run_stages() == 0);
  const double F0 = 2 * std::numbers::pi * gamma * ly::solve_at_contact({R, R, theta}, V).force();
  auto& pairs = sim.pairs();
  int bridges = 0;
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    if (!pairs.active[c]) continue;
    ++bridges;
    INFO("pair " << c << ": gap " << pairs.gap[c] << " m, cohesion " << pairs.fn_cohesion[c] << " N, F0 " << F0);
    CHECK(-pairs.fn_cohesion[c] == Approx(F0).epsilon(0.01));
    CHECK(-pairs.gap[c] * kn == Approx(-pairs.fn_cohesion[c]).epsilon(1e-6));  // each pair force vanishes
  }
  CHECK(bridges == 6);
}
