// liquid/homogeneous, new contacts and the films placement: a contact between spheres holding
// liquid takes a bridge from their films and, where those are empty, from their other bridges
// (new_bridge_source: films_and_bridges), conserving the liquid; two dry spheres stay dry; a
// cluster stirred hard keeps every touching pair of wet spheres bridged at every step; and
// initial_placement: films puts w m_i/rho_w on each sphere, with bridges only as contacts form.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>

using namespace granframe;
using testing::films;
using testing::liquid_series;

namespace {

std::span<double> bridges(Simulation& sim) { return sim.pairs().state(sim.pairs().find_state("bridge_volume")); }

double bridge_between(Simulation& sim, GlobalId a, GlobalId b) {
  auto& t = sim.pairs();
  for (std::size_t c = 0; c < t.size(); ++c)
    if ((t.key_i[c] == a && t.key_j[c] == b) || (t.key_i[c] == b && t.key_j[c] == a)) return bridges(sim)[c];
  return 0.0;
}

double liquid_sum(Simulation& sim) {
  double sum = 0;
  for (double v : bridges(sim)) sum += v;
  for (double f : films(sim)) sum += f;
  return sum;
}

// Imposed motions (every sphere fixed: true, moving at its velocity), bridge_volume V = 1e-12 m^3
// for every pair within delta_max = V^(1/3) = 0.1 mm; ids follow the listing; radii in mm.
//  0 P (0.5) and its partners 1 A (0.4, -x) and 2 B (0.6, -y) move together at +0.05 m/s toward
//    3 Q (0.5, 0.15 mm away), which holds 4 C (0.4, +x) and 5 D (0.6, +y): P meets Q at 3 ms.
//  6 F (0.5) holds 7 F2 (0.5, -x); 8 E (0.5, dry) comes from +x at 0.05 m/s: meets F at 2.4 ms.
//  9 G (0.5, dry, still); 10 H (0.5, dry) comes from -x at 0.05 m/s: meets G at 2.4 ms (a dry
//    contact), then 11 W (0.5) and 12 W2 (0.5), bonded, come from +x at 0.05 m/s: W meets G at 3 ms.
//  13 J and 14 K, both dry, meet at 2.4 ms.
// No other pair comes within 0.1 mm before 3.5 ms; no film exists before the contacts form.
std::unique_ptr<testing::TestSim> meeting_scene(const std::string& options) {
  return testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [0, 0, 0], radius: 0.0005, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [-0.0009, 0, 0], radius: 0.0004, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [0, -0.0011, 0], radius: 0.0006, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [0.00115, 0, 0], radius: 0.0005, fixed: true}}
  - add: {{position: [0.00205, 0, 0], radius: 0.0004, fixed: true}}
  - add: {{position: [0.00115, 0.0011, 0], radius: 0.0006, fixed: true}}
  - add: {{position: [0, 0.004, 0], radius: 0.0005, fixed: true}}
  - add: {{position: [-0.001, 0.004, 0], radius: 0.0005, fixed: true}}
  - add: {{position: [0.00112, 0.004, 0], radius: 0.0005, velocity: [-0.05, 0, 0], fixed: true}}
  - add: {{position: [0, -0.004, 0], radius: 0.0005, fixed: true}}
  - add: {{position: [-0.00112, -0.004, 0], radius: 0.0005, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [0.00115, -0.004, 0], radius: 0.0005, velocity: [-0.05, 0, 0], fixed: true}}
  - add: {{position: [0.00215, -0.004, 0], radius: 0.0005, velocity: [-0.05, 0, 0], fixed: true}}
  - add: {{position: [0, 0.008, 0], radius: 0.0005, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [0.00112, 0.008, 0], radius: 0.0005, fixed: true}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: capillary/richefeu, kappa: 0.4}}
liquid: {{type: liquid/homogeneous, bridge_volume: 1.0e-12{options}}}
run: {{steps: 1}}
)", fmt::arg("options", options)));
}

enum : GlobalId { P, A, B, Q, C, D, F, F2, E, G, H, W, W2, J, K };

}  // namespace

TEST_CASE("a new contact between spheres whose films are empty takes its bridge from their other bridges",
          "[laws][liquid]") {
  const double V = 1e-12;
  auto t = meeting_scene("");
  auto& sim = **t;
  REQUIRE(liquid_series(sim).at("n_bridges") == 6);  // P-A, P-B, Q-C, Q-D, F-F2, W-W2
  for (int s = 0; s < 3500; ++s) {
    sim.step();
    REQUIRE(std::abs(liquid_sum(sim) - 6 * V) <= 1e-15 * 6 * V);
  }
  // P holds its part of each bridge (split by radii, the rupture rule): L = V (rP/(rP + rA) +
  // rP/(rP + rB)), and gives the new bridge L/3 (its liquid spread equally over 2 + 1 bridges),
  // each of its bridges losing a third of P's part; Q is P's mirror image.
  const double part_a = V * 0.5 / 0.9, part_b = V * 0.5 / 1.1, give_p = (part_a + part_b) / 3;
  const double pq = bridge_between(sim, P, Q);
  CHECK(pq == Approx(2 * give_p).epsilon(1e-14));
  CHECK(bridge_between(sim, P, A) == Approx(V - part_a / 3).epsilon(1e-14));
  CHECK(bridge_between(sim, P, B) == Approx(V - part_b / 3).epsilon(1e-14));
  CHECK(bridge_between(sim, Q, C) == Approx(V - part_a / 3).epsilon(1e-14));
  CHECK(bridge_between(sim, Q, D) == Approx(V - part_b / 3).epsilon(1e-14));
  // The donors lost exactly what the new bridge holds (to round-off).
  const double drop = 4 * V - bridge_between(sim, P, A) - bridge_between(sim, P, B) - bridge_between(sim, Q, C) -
                      bridge_between(sim, Q, D);
  CHECK(std::abs(drop - pq) <= 4e-16 * V);
  // E has no liquid and gives nothing; F gives half its part (V/2) of its one bridge.
  CHECK(bridge_between(sim, E, F) == Approx(V / 4).epsilon(1e-14));
  CHECK(bridge_between(sim, F, F2) == Approx(3 * V / 4).epsilon(1e-14));
  // G and H met dry and stayed dry; W then gave G V/4 (half its part of W-W2), and G, wet now,
  // wets its contact with H from its part of G-W: (V/8)/2 = V/16.
  CHECK(bridge_between(sim, W, W2) == Approx(3 * V / 4).epsilon(1e-14));
  CHECK(bridge_between(sim, G, W) == Approx(3 * V / 16).epsilon(1e-14));
  CHECK(bridge_between(sim, G, H) == Approx(V / 16).epsilon(1e-14));
  // Two dry spheres form no bridge.
  auto& p = sim.particles();
  REQUIRE((p.position[p.local(K)] - p.position[p.local(J)]).norm() < 0.001);  // J and K do touch
  CHECK(bridge_between(sim, J, K) == 0.0);
  for (double f : films(sim)) CHECK(f == 0.0);
  // Every bridge's cached shape is that of its volume now (the capillary law saw the column
  // change): rupture gap V^(1/3) (theta = 0), decay 1/lambda = 1/(0.9 sqrt(V/(R' r))); and the
  // law's range is the rupture gap of the largest volume.
  auto& pairs = sim.pairs();
  const auto cached = pairs.state(pairs.find_state("capillary_richefeu.cached_volume"));
  const auto rupture = pairs.state(pairs.find_state("capillary_richefeu.rupture_gap"));
  const auto decay = pairs.state(pairs.find_state("capillary_richefeu.decay"));
  double largest = 0;
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    const double v = bridges(sim)[c];
    if (!(v > 0)) continue;
    largest = std::max(largest, v);
    const double ri = p.radius[pairs.i[c]], rj = p.radius[pairs.j[c]];
    const double lambda = 0.9 * std::sqrt(v / (2 * ri * rj / (ri + rj) * std::max(ri / rj, rj / ri)));
    CHECK(cached[c] == v);
    CHECK(rupture[c] == Approx(std::cbrt(v)).epsilon(1e-15));
    CHECK(decay[c] == Approx(1 / lambda).epsilon(1e-14));
  }
  auto* law = dynamic_cast<Interaction*>(sim.component("capillary/richefeu"));
  REQUIRE(law);
  CHECK(law->range(sim.context()) == Approx(std::cbrt(largest)).epsilon(1e-15));
  const auto s = liquid_series(sim);
  CHECK(s.at("n_bridges") == 10);
  CHECK(s.at("liquid_formations") == 4);
  CHECK(s.at("liquid_ruptures") == 0);
  CHECK(s.at("bridge_volume_sum") == Approx(6 * V).epsilon(1e-15));
}

TEST_CASE("new_bridge_source: films leaves a contact dry when both films are empty", "[laws][liquid]") {
  const double V = 1e-12;
  auto t = meeting_scene(", new_bridge_source: films");
  auto& sim = **t;
  for (int s = 0; s < 3500; ++s) sim.step();
  for (auto [a, b] : {std::pair{P, Q}, {E, F}, {G, W}, {G, H}, {J, K}}) CHECK(bridge_between(sim, a, b) == 0.0);
  for (auto [a, b] : {std::pair{P, A}, {P, B}, {Q, C}, {Q, D}, {F, F2}, {W, W2}}) CHECK(bridge_between(sim, a, b) == V);
  CHECK(liquid_series(sim).at("liquid_formations") == 0);
}

namespace {

// Eight spheres of 0.8 - 1.2 mm between six fixed walls, seven of them on the corners of a cube
// with 0.15 mm gaps and the eighth alone in the far corner (dry: nothing is within its reach at
// the distribution), stirred at up to 2 m/s per component, several times the sticking speed of
// their bridges: they collide, bridges rupture and form, the lone sphere meets the others.
std::string cluster_scene(const std::string& options) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::string particles;
  const double radii[8] = {0.0005, 0.0004, 0.0006, 0.0005, 0.00045, 0.00055, 0.0005, 0.0005};
  int k = 0;
  for (int x = 0; x < 2; ++x)
    for (int y = 0; y < 2; ++y)
      for (int z = 0; z < 2; ++z, ++k) {
        const bool lone = k == 7;
        const double step = 0.0012;
        particles += fmt::format("  - add: {{position: [{}, {}, {}], radius: {}, velocity: [{:.6f}, {:.6f}, {:.6f}]}}\n",
                                 lone ? 0.0042 : 0.0007 + step * x, lone ? 0.0042 : 0.0007 + step * y,
                                 lone ? 0.0042 : 0.0007 + step * z, radii[k], u(rng), u(rng), u(rng));
      }
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
domain: {{box: [[0, 0, 0], [0.005, 0.005, 0.005]]}}
boundaries:
  - {{type: boundary/wall_box, mode: fixed}}
particles:
{particles}integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.3}}
  - {{type: capillary/richefeu, kappa: 0.4}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}}
liquid: {{type: liquid/homogeneous, water_content: 0.005{options}}}
run: {{steps: 1}}
)", fmt::arg("particles", particles), fmt::arg("options", options));
}

struct ClusterRun {
  double worst_budget_error = 0;
  std::size_t negative_volumes = 0, touching_checked = 0, touching_wet_without_bridge = 0;
  double ruptures = 0, formations = 0;
  bool lone_sphere_wetted = false;
};

ClusterRun stir(const std::string& options, int steps) {
  auto t = testing::make_sim(cluster_scene(options));
  auto& sim = **t;
  auto& p = sim.particles();
  auto& pairs = sim.pairs();
  const double water = liquid_series(sim).at("liquid_total");
  ClusterRun r;
  std::vector<char> wet(p.size());
  for (int s = 0; s < steps; ++s) {
    sim.step();
    const auto volume = bridges(sim);
    const auto film = films(sim);
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      wet[i] = film[i] > 0;
      sum += film[i];
      r.negative_volumes += film[i] < 0;
    }
    for (std::size_t c = 0; c < pairs.size(); ++c) {
      sum += volume[c];
      r.negative_volumes += volume[c] < 0;
      if (volume[c] > 0) wet[pairs.i[c]] = wet[pairs.j[c]] = 1;
    }
    r.worst_budget_error = std::max(r.worst_budget_error, std::abs(sum - water) / water);
    for (std::size_t c = 0; c < pairs.size(); ++c) {
      if (!(pairs.gap[c] <= 0)) continue;
      ++r.touching_checked;
      if ((wet[pairs.i[c]] || wet[pairs.j[c]]) && !(volume[c] > 0)) ++r.touching_wet_without_bridge;
    }
    r.lone_sphere_wetted = r.lone_sphere_wetted || wet[p.local(7)];
  }
  const auto s = liquid_series(sim);
  r.ruptures = s.at("liquid_ruptures");
  r.formations = s.at("liquid_formations");
  return r;
}

}  // namespace

TEST_CASE("a stirred cluster: every touching pair with liquid on a sphere holds a bridge, at every step",
          "[laws][liquid]") {
  SECTION("new_bridge_source: films_and_bridges (default)") {
    const ClusterRun r = stir("", 20000);
    INFO("ruptures " << r.ruptures << ", formations " << r.formations << ", touching pair-steps " << r.touching_checked);
    CHECK(r.worst_budget_error < 1e-13);
    CHECK(r.negative_volumes == 0);
    CHECK(r.touching_wet_without_bridge == 0);
    // Not vacuous: contacts formed and broke, and the dry sphere met the others (measured: 10
    // ruptures, 11 formations, 42 746 touching pair-steps).
    CHECK(r.ruptures >= 8);
    CHECK(r.formations >= 8);
    CHECK(r.touching_checked > 10000);
    CHECK(r.lone_sphere_wetted);
  }
  SECTION("new_bridge_source: films leaves touching pairs of wet spheres dry (what the default fixes)") {
    const ClusterRun r = stir(", new_bridge_source: films", 20000);
    CHECK(r.worst_budget_error < 1e-13);
    CHECK(r.negative_volumes == 0);
    CHECK(r.touching_wet_without_bridge > 100);  // measured: 457 pair-steps
  }
}

namespace {

// Three spheres of a gas, none within reach of another, and a fourth touching the third.
// Sphere 0 comes at 0.05 m/s toward sphere 1 (0.1 mm away): they touch at 2 ms.
std::string gas_scene(const std::string& liquid, const std::string& tail) {
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [0, 0, 0], radius: 0.0005, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [0.0011, 0, 0], radius: 0.0005, fixed: true}}
  - add: {{position: [0, 0.004, 0], radius: 0.00075, fixed: true}}
  - add: {{position: [0.00124, 0.004, 0], radius: 0.0005, fixed: true}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: capillary/richefeu, kappa: 0.4}}
liquid: {liquid}
{tail}
)", fmt::arg("liquid", liquid), fmt::arg("tail", tail));
}

double sphere_mass(double r) { return 2700 * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// Checks the films placement right after the distribution, then the collision of 0 and 1.
void check_films_then_collision(Simulation& sim, int steps_to_contact) {
  const double w = 0.007, rho = 1000;
  auto& p = sim.particles();
  const double radii[4] = {0.0005, 0.0005, 0.00075, 0.0005};
  double total = 0;
  for (int k = 0; k < 4; ++k) total += w * sphere_mass(radii[k]) / rho;
  auto s = liquid_series(sim);
  CHECK(s.at("liquid_total") == Approx(total).epsilon(1e-15));
  // Spheres 2 and 3 touch as the water is placed: their bridge forms from their films at once.
  CHECK(s.at("n_bridges") == 1);
  CHECK(bridge_between(sim, 2, 3) == Approx(w * (sphere_mass(0.00075) + sphere_mass(0.0005)) / rho).epsilon(1e-15));
  CHECK(films(sim)[p.local(2)] == 0.0);
  CHECK(films(sim)[p.local(3)] == 0.0);
  for (GlobalId id : {0, 1}) CHECK(films(sim)[p.local(id)] == Approx(w * sphere_mass(0.0005) / rho).epsilon(1e-15));
  CHECK(liquid_sum(sim) == Approx(total).epsilon(1e-15));
  for (int k = 0; k < steps_to_contact - 50; ++k) sim.step();
  CHECK(bridge_between(sim, 0, 1) == 0.0);  // no bridge before contact, though within reach
  for (int k = 0; k < 100; ++k) sim.step();
  CHECK(bridge_between(sim, 0, 1) == Approx(2 * w * sphere_mass(0.0005) / rho).epsilon(1e-15));
  CHECK(films(sim)[p.local(0)] == 0.0);
  CHECK(films(sim)[p.local(1)] == 0.0);
  s = liquid_series(sim);
  CHECK(s.at("liquid_formations") == 1);
  CHECK(s.at("film_volume_sum") == 0.0);
  CHECK(s.at("bridge_volume_sum") == Approx(total).epsilon(1e-15));
}

}  // namespace

TEST_CASE("initial_placement: films puts w m_i / rho_w on each sphere, and bridges form as contacts form",
          "[laws][liquid]") {
  SECTION("distribute_at: start") {
    auto t = testing::make_sim(gas_scene(
        "{type: liquid/homogeneous, water_content: 0.007, density: 1000, initial_placement: films}", "run: {steps: 1}"));
    check_films_then_collision(**t, 2000);
  }
  SECTION("distribute_at: action, the protocol study's scene keys") {
    auto t = testing::make_sim(gas_scene(
        "{type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action, initial_placement: films}",
        "stages:\n  - {name: dry, until: {steps: 10}}\n  - {name: wet, actions: [liquid.distribute], until: {steps: 1}}"));
    auto& sim = **t;
    double total_after_dry_stage = -1;
    sim.context().events.subscribe("stage_end", [&](const Event&) {
      if (total_after_dry_stage < 0) total_after_dry_stage = liquid_series(sim).at("liquid_total");
    });
    REQUIRE(sim.run_stages() == 0);  // 10 dry steps, then liquid.distribute and one wet step
    CHECK(total_after_dry_stage == 0.0);
    check_films_then_collision(sim, 2000 - 11);
  }
}

TEST_CASE("initial_placement: films needs water_content", "[laws][liquid][errors]") {
  const auto errors = testing::scene_errors(gas_scene(
      "{type: liquid/homogeneous, bridge_volume: 1.0e-12, initial_placement: films}", "run: {steps: 1}"));
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].find("initial_placement: films needs water_content") != std::string::npos);
}
