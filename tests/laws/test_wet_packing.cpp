// A wet, agitated periodic packing: the initial distribution matches the lattice's analytic
// bond count, bridges + films stay equal to the water to 1e-12 at every step while bridges
// rupture and form, and the same scene runs with capillary/willett (one line changed), whose
// force at contact differs from Richefeu's as the two formulas say.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>

using namespace granframe;
using testing::liquid_series;

namespace {

// 8 x 7 x 7 periodic cubic lattice. Along x the radii alternate 0.5 / 0.4 mm at spacing 0.9 mm
// (every x-neighbour pair touches); along y and z the spacing is 1 mm (0.5 - 0.5 pairs touch,
// 0.4 - 0.4 pairs are 0.2 mm apart; diagonals are >= 0.41 mm apart). Random velocities up to
// 1 m/s per component, several times the sticking speed of these bridges (~0.15-0.3 m/s), break
// bridges; spheres left with films then meet others and form new ones.
constexpr int kNx = 8, kNy = 7, kNz = 7;
constexpr double kWater = 0.005;
constexpr double kAgitation = 1.0;  // m/s, per velocity component

std::string packing_scene(const std::string& law) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-kAgitation, kAgitation);
  std::string particles;
  for (int i = 0; i < kNx; ++i)
    for (int j = 0; j < kNy; ++j)
      for (int k = 0; k < kNz; ++k)
        particles += fmt::format("  - add: {{position: [{:.17g}, {:.17g}, {:.17g}], radius: {}, velocity: [{:.6f}, {:.6f}, {:.6f}]}}\n",
                                 0.00045 + 0.0009 * i, 0.0005 + 0.001 * j, 0.0005 + 0.001 * k,
                                 i % 2 ? 0.0004 : 0.0005, u(rng), u(rng), u(rng));
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
{particles}domain: {{box: [[0, 0, 0], [{lx}, {ly}, {lz}]], periodic: [true, true, true]}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.3}}
  - {{type: capillary/{law}, kappa: 0.4}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}}
liquid: {{type: liquid/homogeneous, water_content: {w}}}
run: {{steps: 1}}
)", fmt::arg("particles", particles), fmt::arg("lx", 0.0009 * kNx), fmt::arg("ly", 0.001 * kNy),
                     fmt::arg("lz", 0.001 * kNz), fmt::arg("law", law), fmt::arg("w", kWater));
}

double total_mass(Simulation& sim) {
  double m = 0;
  for (double mi : sim.particles().mass) m += mi;
  return m;
}

}  // namespace

TEST_CASE("wet lattice: the distribution bonds exactly the touching pairs, 2 per sphere", "[laws][liquid][wet]") {
  // Touching pairs: N along x (2 per sphere, periodic) + N/2 spheres of 0.5 mm with 4 y/z
  // neighbours each = N more: Nb = 2N = 784. Vb = Vw/Nb with Vw = w sum(m)/rho_w = 2.1e-9 m^3
  // gives Vb = 2.7e-12 m^3, delta_max = Vb^(1/3) = 0.139 mm: the 0.2 mm gaps stay dry, so this
  // is the fixed point.
  auto t = testing::make_sim(packing_scene("richefeu"));
  auto& sim = **t;
  const double n = kNx * kNy * kNz;
  const double water = kWater * total_mass(sim) / 1000;
  const auto s = liquid_series(sim);
  CHECK(s.at("n_bridges") == 2 * n);
  CHECK(s.at("bridge_volume_sum") == Approx(water).epsilon(1e-13));
  CHECK(std::cbrt(water / (2 * n)) < 0.0002);
}

namespace {

struct AgitatedRun {
  double ruptures, formations, worst_budget_error;
  std::size_t bridged_pairs_checked, unequal_at_contact, negative_volumes;
  double contact_force_ratio;  // mean over unequal bridged pairs at contact: |fn_cohesion| / (kappa sqrt(Ri Rj))
};

AgitatedRun agitate(const std::string& law, int steps) {
  auto t = testing::make_sim(packing_scene(law));
  auto& sim = **t;
  const double water = kWater * total_mass(sim) / 1000;
  auto& pairs = sim.pairs();
  auto& p = sim.particles();
  const int film = p.find_field("film_volume");
  AgitatedRun r{0, 0, 0, 0, 0, 0, 0};
  for (int s = 0; s < steps; ++s) {
    sim.step();
    const int vol = pairs.find_state("bridge_volume");
    double sum = 0;
    for (std::size_t c = 0; c < pairs.size(); ++c) {
      const double v = pairs.state(vol)[c];
      r.negative_volumes += v < 0;
      sum += v;
      if (s != 0 || !(v > 0)) continue;
      // Step 1: each bridged pair's force is its law's formula at its gap (kappa = 0.4).
      const double ri = p.radius[pairs.i[c]], rj = p.radius[pairs.j[c]], gap = pairs.gap[c];
      const double Rg = std::sqrt(ri * rj), Rh = 2 * ri * rj / (ri + rj);
      double expected;
      if (law == "richefeu") {
        const double lambda = 0.9 / std::sqrt(std::max(ri / rj, rj / ri)) * std::sqrt(v / Rh);
        expected = 0.4 * Rg * (gap <= 0 ? 1.0 : std::exp(-gap / lambda));
      } else {
        const double x = std::max(gap, 0.0) / 2 * std::sqrt(Rh / v);
        expected = 0.4 * Rh / (1 + 2.1 * x + 10 * x * x);
      }
      REQUIRE(-pairs.fn_cohesion[c] == Approx(expected).epsilon(1e-12));
      ++r.bridged_pairs_checked;
      if (ri != rj && gap <= 0) {
        ++r.unequal_at_contact;
        r.contact_force_ratio += -pairs.fn_cohesion[c] / (0.4 * Rg);
      }
    }
    for (double f : p.field(film)) {
      r.negative_volumes += f < 0;
      sum += f;
    }
    r.worst_budget_error = std::max(r.worst_budget_error, std::abs(sum - water) / water);
  }
  if (r.unequal_at_contact) r.contact_force_ratio /= double(r.unequal_at_contact);
  const auto s = liquid_series(sim);
  r.ruptures = s.at("liquid_ruptures");
  r.formations = s.at("liquid_formations");
  return r;
}

}  // namespace

TEST_CASE("agitated wet packing: bridges + films = water at every step while bridges break and form",
          "[laws][liquid][wet]") {
  const AgitatedRun r = agitate("richefeu", 6000);
  INFO("ruptures " << r.ruptures << ", formations " << r.formations << ", worst budget error " << r.worst_budget_error);
  CHECK(r.worst_budget_error < 1e-12);
  CHECK(r.negative_volumes == 0);
  CHECK(r.ruptures > 150);  // the test is not vacuous: liquid did move (measured: 370 and 487)
  CHECK(r.formations > 10);
  CHECK(r.bridged_pairs_checked == 2 * kNx * kNy * kNz);
  REQUIRE(r.unequal_at_contact > 100);
  CHECK(r.contact_force_ratio == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("the same packing with capillary/willett: its force at contact is kappa R' instead of kappa sqrt(Ri Rj)",
          "[laws][liquid][wet]") {
  // At contact Richefeu gives kappa sqrt(Ri Rj), Willett kappa R' = kappa 2RiRj/(Ri+Rj): for the
  // 0.5 / 0.4 mm pairs R'/sqrt(Ri Rj) = 2 sqrt(0.2)/0.9 = 0.99381 (equal spheres: identical).
  const AgitatedRun r = agitate("willett", 6000);
  INFO("ruptures " << r.ruptures << ", formations " << r.formations);
  CHECK(r.worst_budget_error < 1e-12);
  CHECK(r.negative_volumes == 0);
  CHECK(r.ruptures > 150);
  CHECK(r.formations > 10);
  CHECK(r.bridged_pairs_checked == 2 * kNx * kNy * kNz);
  REQUIRE(r.unequal_at_contact > 100);
  CHECK(r.contact_force_ratio == Approx(2 * std::sqrt(0.2) / 0.9).epsilon(1e-12));
}
