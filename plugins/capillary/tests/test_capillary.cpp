// Two-sphere checks of the capillary bridge laws against their formulas, derived here
// independently of the plugin: equilibrium overlap, force against gap while pulled apart,
// rupture, and the liquid going back to the spheres.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <numbers>

using namespace granframe;

namespace {

constexpr double kPi = std::numbers::pi;

double film_of(Simulation& sim, Index i) {
  const int f = sim.particles().find_field("film_volume");
  REQUIRE(f >= 0);
  return sim.particles().field(f)[i];
}

double bridge_of(Simulation& sim, std::size_t c) {
  const int s = sim.pairs().find_state("bridge_volume");
  REQUIRE(s >= 0);
  return sim.pairs().state(s)[c];
}

}  // namespace

TEST_CASE("a bonded pair at rest settles at the overlap kappa sqrt(Ri Rj) / kn", "[laws][capillary]") {
  // In overlap the bridge pulls with the constant kappa R, R = sqrt(Ri Rj) (eq. 4), and the spring
  // pushes with kn |gap|; damping vanishes at rest, so equilibrium is kn |gap| = kappa R:
  //   Ri = 0.5 mm, Rj = 1 mm: R = 7.0711e-4 m, |gap| = 0.4 * 7.0711e-4 / 1000 = 2.8284e-7 m.
  // Settling: omega0 = sqrt(kn / m_red) = 2.8e4 rad/s, decay time 1/(alpha omega0) = 7e-5 s with
  // alpha_n = 0.5; 3 ms is 40 decay times, so the residual is far below the 1e-6 tolerance.
  auto t = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0015, 0, 0], radius: 0.001}
integrator: {type: velocity_verlet, dt: 1.0e-7}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.5}
  - {type: capillary/richefeu, kappa: 0.4}
liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}
run: {time: 0.003}
)");
  auto& sim = **t;
  REQUIRE(sim.run_stages() == 0);
  REQUIRE(sim.pairs().size() == 1);
  const double expected = 0.4 * std::sqrt(0.0005 * 0.001) / 1000;
  CHECK(-sim.pairs().gap[0] == Approx(expected).epsilon(1e-6));
  CHECK(sim.pairs().fn_cohesion[0] == Approx(-0.4 * std::sqrt(0.0005 * 0.001)).epsilon(1e-12));
  CHECK(std::abs(sim.pairs().normal_force(0)) < 1e-6 * 0.4 * std::sqrt(0.0005 * 0.001));
  CHECK(bridge_of(sim, 0) == 1.0e-12);
}

namespace {

// One law's expected force magnitude at gap >= 0 and its rupture gap, written from the papers.
struct LawFormula {
  std::string yaml;  // the interactions: entry
  double force_at_contact;
  std::function<double(double gap)> force;
  double rupture;
};

LawFormula richefeu_formula(double ri, double rj, double v, double theta, double gamma_s) {
  // kappa = 2 pi gamma_s cos(theta); R = sqrt(Ri Rj); lambda = c r^(-1/2) sqrt(V/R'), c = 0.9,
  // R' = 2RiRj/(Ri+Rj), r = max(Ri/Rj, Rj/Ri); delta_max = (1 + theta/2) V^(1/3).
  const double kappa = 2 * kPi * gamma_s * std::cos(theta);
  const double R = std::sqrt(ri * rj), Rh = 2 * ri * rj / (ri + rj), r = std::max(ri / rj, rj / ri);
  const double lambda = 0.9 / std::sqrt(r) * std::sqrt(v / Rh);
  return {fmt::format("{{type: capillary/richefeu, surface_tension: {}, contact_angle: {}}}", gamma_s, theta),
          kappa * R, [=](double g) { return kappa * R * std::exp(-g / lambda); },
          (1 + theta / 2) * std::cbrt(v)};
}

LawFormula willett_formula(double ri, double rj, double v, double theta, double gamma_s) {
  // Willett et al. 2000 eq. (12): F/(2 pi R gamma) = cos(theta) / (1 + 2.1 S+ + 10 S+^2),
  // S+ = S sqrt(R/V) with S the half-separation gap/2, R = 2RiRj/(Ri+Rj);
  // rupture eq. (15): S_c/R = (1 + theta/2)((V/R^3)^(1/3) + 0.1 (V/R^3)^(2/3)).
  const double R = 2 * ri * rj / (ri + rj);
  const double f0 = 2 * kPi * R * gamma_s * std::cos(theta);
  const double vs = v / (R * R * R);
  return {fmt::format("{{type: capillary/willett, surface_tension: {}, contact_angle: {}}}", gamma_s, theta), f0,
          [=](double g) {
            const double s = g / 2 * std::sqrt(R / v);
            return f0 / (1 + 2.1 * s + 10 * s * s);
          },
          R * (1 + theta / 2) * (std::cbrt(vs) + 0.1 * std::cbrt(vs) * std::cbrt(vs))};
}

void check_pulled_pair(const LawFormula& law, double ri, double rj, double v) {
  // Both spheres fixed, moving apart at 5 mm/s each from contact: the gap grows by 1e-8 m a step,
  // so the rupture gap (~1e-4 m) is crossed after ~1e4 steps.
  const double speed = 0.005, dt = 1e-6;
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [0, 0, 0], radius: {ri}, velocity: [-{s}, 0, 0], fixed: true}}
  - add: {{position: [{x}, 0, 0], radius: {rj}, velocity: [{s}, 0, 0], fixed: true}}
integrator: {{type: velocity_verlet, dt: {dt}}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {law}
liquid: {{type: liquid/homogeneous, bridge_volume: {v}}}
run: {{time: 1}}
)", fmt::arg("ri", ri), fmt::arg("rj", rj), fmt::arg("x", ri + rj), fmt::arg("s", speed), fmt::arg("dt", dt),
                                       fmt::arg("law", law.yaml), fmt::arg("v", v));
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  double largest_bonded_gap = -1, smallest_free_gap = 1, worst_error = 0;
  int bonded_steps = 0, free_steps = 0;
  const int steps = static_cast<int>(1.3 * law.rupture / (2 * speed * dt));
  for (int s = 0; s < steps; ++s) {
    sim.step();
    auto& pairs = sim.pairs();
    if (pairs.size() == 0) continue;  // dropped from the neighbour list once far apart
    const double gap = pairs.gap[0], f = pairs.fn_cohesion[0];
    if (gap <= law.rupture) {
      ++bonded_steps;
      largest_bonded_gap = std::max(largest_bonded_gap, gap);
      const double expected = gap <= 0 ? law.force_at_contact : law.force(gap);
      worst_error = std::max(worst_error, std::abs(-f - expected) / expected);
      REQUIRE(pairs.active[0] == 1);
    } else {
      ++free_steps;
      smallest_free_gap = std::min(smallest_free_gap, gap);
      REQUIRE(f == 0.0);  // exactly nothing beyond the rupture gap
      REQUIRE(pairs.active[0] == 0);
    }
  }
  INFO("rupture gap " << law.rupture);
  CHECK(worst_error < 1e-12);  // the same formula: round-off only
  CHECK(bonded_steps > 5000);
  CHECK(free_steps > 100);
  // The bridge broke on the first step past the rupture gap (steps advance the gap by 1e-8 m).
  CHECK(largest_bonded_gap > law.rupture - 2.1 * speed * dt);
  CHECK(smallest_free_gap < law.rupture + 2.1 * speed * dt);
  // The bridge's liquid went back to the spheres, split in proportion to their radii.
  CHECK(film_of(sim, 0) == Approx(v * ri / (ri + rj)).epsilon(1e-14));
  CHECK(film_of(sim, 1) == Approx(v * rj / (ri + rj)).epsilon(1e-14));
  CHECK(film_of(sim, 0) + film_of(sim, 1) == Approx(v).epsilon(1e-15));
}

}  // namespace

TEST_CASE("pulled apart, the richefeu force follows -kappa R exp(-gap/lambda) and is zero past delta_max",
          "[laws][capillary]") {
  SECTION("unequal spheres, perfectly wetting") {
    check_pulled_pair(richefeu_formula(0.0005, 0.00075, 1e-12, 0.0, 0.0637), 0.0005, 0.00075, 1e-12);
  }
  SECTION("contact angle 0.3 rad: kappa = 2 pi gamma cos(theta), delta_max = 1.15 V^(1/3)") {
    check_pulled_pair(richefeu_formula(0.001, 0.0005, 2e-12, 0.3, 0.072), 0.001, 0.0005, 2e-12);
  }
}

TEST_CASE("pulled apart, the willett force follows its closed form and its rupture gap", "[laws][capillary]") {
  SECTION("unequal spheres, perfectly wetting") {
    check_pulled_pair(willett_formula(0.0005, 0.00075, 1e-12, 0.0, 0.0637), 0.0005, 0.00075, 1e-12);
  }
  SECTION("contact angle 0.3 rad") {
    check_pulled_pair(willett_formula(0.001, 0.0005, 2e-12, 0.3, 0.072), 0.001, 0.0005, 2e-12);
  }
}

TEST_CASE("the capillary range covers the largest debonding gap present", "[laws][capillary]") {
  // Range must never be below (1 + theta/2) V^(1/3) of the largest bridge, else the neighbour
  // search could miss a bonded pair.
  auto t = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.00105, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-7}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0.2}
liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}
run: {steps: 1}
)");
  auto& sim = **t;
  auto* law = dynamic_cast<Interaction*>(sim.component("capillary/richefeu"));
  REQUIRE(law);
  CHECK(law->range(sim.context()) >= 1.1 * std::cbrt(1e-12) * (1 - 1e-15));
  CHECK(law->bridge_rupture_distance(1e-12, 0.0005, 0.0005) == Approx(1.1e-4).epsilon(1e-14));
}

namespace {
// Two spheres bridged by a 1e-12 m^3 bridge (`particles`: the scene's particle list), the
// richefeu law (its shapes cached per bridge).
std::string bridged_pair(const std::string& particles, const std::string& liquid_options = "") {
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
{}integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: capillary/richefeu, kappa: 0.4}}
liquid: {{type: liquid/homogeneous, bridge_volume: 1.0e-12{}}}
run: {{steps: 1}}
)", particles, liquid_options);
}
}  // namespace

TEST_CASE("the bridge force at every step is eq. (4) at that step's gap, from contact to rupture", "[laws][capillary]") {
  // A 1 mm and a 1.5 mm sphere 5 um in overlap, flying apart at 0.3 m/s (enough to break the
  // bridge): the force is -kappa R in overlap, -kappa R exp(-gap / lambda) across the gap, 0 once
  // the gap passes V^(1/3) (the bridge ruptures).
  auto t = testing::make_sim(bridged_pair("  - add: {position: [0, 0, 0], radius: 0.0005, velocity: [-0.1, 0, 0]}\n"
                                          "  - add: {position: [0.001245, 0, 0], radius: 0.00075, velocity: [0.2, 0, 0]}\n"));
  const double ri = 5e-4, rj = 7.5e-4, v = 1e-12, kappa = 0.4;
  const double R = std::sqrt(ri * rj), R_harmonic = 2 * ri * rj / (ri + rj), ratio = rj / ri;
  const double lambda = 0.9 * std::sqrt(v / (R_harmonic * ratio)), rupture = std::cbrt(v);
  std::size_t in_overlap = 0, across = 0, ruptured = 0, wrong = 0;
  for (int s = 0; s < 1500; ++s) {
    t->sim->step();
    const ContactTable& pairs = t->sim->pairs();
    if (pairs.size() == 0) {
      ++ruptured;
      continue;
    }
    const double gap = pairs.gap[0], f = pairs.fn_cohesion[0];
    const double expected = gap < 0 ? -kappa * R : gap <= rupture ? -kappa * R * std::exp(-gap / lambda) : 0.0;
    (gap < 0 ? in_overlap : gap <= rupture ? across : ruptured) += 1;
    wrong += std::abs(f - expected) > 1e-12 * kappa * R;
  }
  CHECK(wrong == 0);
  CHECK(in_overlap > 10);
  CHECK(across > 200);
  CHECK(ruptured > 100);
}

TEST_CASE("a bridge volume written between steps reaches the cached shapes and the range", "[laws][capillary]") {
  // The law keeps the bridges' shapes and its largest volume while no one takes the volume
  // column for writing (ContactTable::state_version): a volume written through state() between
  // two steps must reach the force at the next step, as with the shapes recomputed every step.
  auto run = [] {
    // The volume is written behind the liquid's back, so the liquid's conservation check would
    // stop the run: it is set to come after the run's 600 steps.
    auto t = testing::make_sim(bridged_pair("  - add: {position: [0, 0, 0], radius: 0.0005}\n"
                                            "  - add: {position: [0.00105, 0, 0], radius: 0.0005}\n",
                                            ", check_every: 1000"));
    auto& sim = **t;
    auto* law = dynamic_cast<Interaction*>(sim.component("capillary/richefeu"));
    std::vector<double> f, range;
    for (int s = 0; s < 600; ++s) {
      if (s == 200 || s == 400) {  // the bridge's volume grown by a component between two steps
        const int slot = sim.pairs().find_state("bridge_volume");
        sim.pairs().state(slot)[0] = s == 200 ? 8e-12 : 27e-12;
      }
      sim.step();
      f.push_back(sim.pairs().fn_cohesion[0]);
      range.push_back(law->range(sim.context()));
    }
    return std::pair{f, range};
  };
  const auto [cached, cached_range] = run();
  // the range follows the largest volume: (1 + theta/2) V^(1/3), theta = 0
  CHECK(cached_range[199] == Approx(std::cbrt(1e-12)).epsilon(1e-12));
  CHECK(cached_range[200] == Approx(std::cbrt(8e-12)).epsilon(1e-12));
  CHECK(cached_range[400] == Approx(std::cbrt(27e-12)).epsilon(1e-12));
  CHECK(cached[200] != cached[199]);  // the force changed with the volume
}

TEST_CASE("capillary and liquid refuse scenes that cannot work", "[laws][capillary][errors]") {
  const std::string head = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.00105, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-7}
run: {steps: 1}
)";
  auto message = [](const std::string& yaml) -> std::string {
    try {
      testing::make_sim(yaml);
    } catch (const UsageError& e) {
      return e.what();
    }
    return "";
  };
  SECTION("a capillary law without a liquid component") {
    const auto m = message(head + "interactions:\n  - {type: elastic/linear, kn: 1000}\n  - {type: capillary/richefeu, kappa: 0.4}\n");
    CHECK_THAT(m, Catch::Contains("need a liquid component"));
  }
  SECTION("a liquid without a capillary law") {
    const auto m = message(head + "interactions:\n  - {type: elastic/linear, kn: 1000}\nliquid: {type: liquid/homogeneous, water_content: 0.01}\n");
    CHECK_THAT(m, Catch::Contains("no capillary law"));
  }
  SECTION("bridges with walls") {
    const auto m = message(head + "interactions:\n  - {type: capillary/richefeu, kappa: 0.4, walls: true}\nliquid: {type: liquid/homogeneous, water_content: 0.01}\n");
    CHECK_THAT(m, Catch::Contains("bridges with walls"));
  }
  SECTION("kappa and surface_tension both, or neither") {
    auto both = testing::scene_errors(head + "interactions:\n  - {type: capillary/richefeu, kappa: 0.4, surface_tension: 0.07}\nliquid: {type: liquid/homogeneous, water_content: 0.01}\n");
    REQUIRE(both.size() == 1);
    CHECK_THAT(both[0], Catch::Contains("not both"));
    auto neither = testing::scene_errors(head + "interactions:\n  - {type: capillary/willett}\nliquid: {type: liquid/homogeneous, water_content: 0.01}\n");
    REQUIRE(neither.size() == 1);
    CHECK_THAT(neither[0], Catch::Contains("kappa"));
  }
  SECTION("a contact angle in degrees is caught by its range") {
    auto e = testing::scene_errors(head + "interactions:\n  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 30}\nliquid: {type: liquid/homogeneous, water_content: 0.01}\n");
    REQUIRE(e.size() == 1);
    CHECK_THAT(e[0], Catch::Contains("contact_angle"));
  }
  SECTION("water_content and bridge_volume both") {
    auto e = testing::scene_errors(head + "interactions:\n  - {type: capillary/richefeu, kappa: 0.4}\nliquid: {type: liquid/homogeneous, water_content: 0.01, bridge_volume: 1e-12}\n");
    REQUIRE(e.size() == 1);
    CHECK_THAT(e[0], Catch::Contains("not both"));
  }
}
