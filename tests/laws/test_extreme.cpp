// Stiff and extreme cases: each either runs stably with physical output (no non-finite value in
// positions, velocities, spins, forces or torques at any step; the mechanical energy never grows
// without a source), or is refused before it starts (UsageError / SceneLoadError: exit 2), or is
// stopped by a run-time guard (NumericalError: exit 3) with a message that names the cause —
// never a crash, a hang or NaNs. Each case states which outcome it expects and why.
//
// Common setting unless a case says otherwise: two 1 mm glass spheres (m = 1.414e-6 kg, pair
// reduced mass 7.07e-7 kg), kn = 1000 N/m (omega0 = 3.76e4 rad/s, contact time pi/omega0 =
// 8.35e-5 s), velocity Verlet. The mechanical energy of a pair is
//   E = sum(m v^2/2 + I w^2/2) + kn overlap^2/2 + U_bridge(gap),
// with Richefeu's bridge (equal spheres: R = radius, lambda = 0.9 sqrt(V/R), rupture at
// V^(1/3)) deriving from U_bridge(gap) = -kappa R lambda (exp(-gap/lambda) - exp(-gap_max/lambda))
// for 0 <= gap <= gap_max, U(0) - kappa R |gap| in overlap, 0 once ruptured (continuous there, so
// rupture neither adds nor removes energy).
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>
#include <span>

using namespace granframe;

namespace {

constexpr double kRadius = 0.0005, kDensity = 2700;
const double kMass = kDensity * 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius;

enum class Outcome { ran, refused, stopped };
const char* name(Outcome o) { return o == Outcome::ran ? "ran" : o == Outcome::refused ? "refused" : "stopped"; }

struct Result {
  Outcome outcome = Outcome::ran;
  std::string message;  // what() of the refusal or the stop, plus the diagnosis
  bool finite = true;   // every value finite at every step run
  double energy_start = 0, energy_max = 0, energy_end = 0;
  // What a growth is measured against: the initial kinetic energy plus the magnitude of the
  // initial potential energy (a bound wet pair has E < 0).
  double energy_scale = 0;
  // The mechanical energy never exceeded its start by more than `tolerance` of the scale.
  bool energy_held(double tolerance) const { return energy_max <= energy_start + tolerance * energy_scale; }
  std::unique_ptr<testing::TestSim> sim;  // kept for checks on the final state (null if refused at load)
};

// Total mechanical energy and its scale (kinetic + |potential|).
struct Energy {
  double total = 0, scale = 0;
};
using EnergyFn = std::function<Energy(Simulation&)>;

// Runs a scene whose stage is `run: {steps: N}` as `granframe run` would: the time-step check
// (unless force), then the stages (guards armed from the initial state). If it ran to the end,
// a second, identical run is stepped by hand to watch every step's values and energy.
Result attempt(const std::string& yaml, const EnergyFn& energy, bool force = false) {
  Result r;
  RunOptions options;
  options.force = force;
  try {
    auto first = testing::make_sim(yaml, {}, options);
    if (!force) (*first)->check_timestep();
    (*first)->run_stages();
  } catch (const NumericalError& e) {
    r.outcome = Outcome::stopped;
    r.message = std::string(e.what()) + "\n" + e.diagnosis;
    return r;
  } catch (const UsageError& e) {  // SceneLoadError is a UsageError
    r.outcome = Outcome::refused;
    r.message = e.what();
    return r;
  }
  r.sim = testing::make_sim(yaml, {}, options);
  Simulation& sim = **r.sim;
  const std::int64_t steps = sim.scene().stages.at(0).steps;
  REQUIRE(steps > 0);
  auto all_finite = [&] {
    const auto& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!p.position[i].allFinite() || !p.velocity[i].allFinite() || !p.angular_velocity[i].allFinite() ||
          !p.force[i].allFinite() || !p.torque[i].allFinite())
        return false;
    return true;
  };
  if (energy) {
    const Energy e0 = energy(sim);
    r.energy_start = r.energy_max = r.energy_end = e0.total;
    r.energy_scale = e0.scale;
  }
  for (std::int64_t k = 0; k < steps; ++k) {
    sim.step();
    r.finite = r.finite && all_finite();
    if (energy) {
      r.energy_end = energy(sim).total;
      r.energy_max = std::max(r.energy_max, r.energy_end);
    }
  }
  return r;
}

// E of a pair of equal spheres with elastic/linear kn and, if kappa > 0, one Richefeu bridge of
// volume V while the pair's bridge_volume column says it exists.
EnergyFn pair_energy(double kn, double kappa = 0, double volume = 0) {
  return [=](Simulation& sim) {
    const auto& p = sim.particles();
    double kinetic = 0, potential = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      kinetic += 0.5 * p.mass[i] * p.velocity[i].squaredNorm() + 0.5 * p.inertia[i] * p.angular_velocity[i].squaredNorm();
    const auto& t = sim.pairs();
    if (t.size() > 0) {
      const double gap = (p.position[t.j[0]] - p.position[t.i[0]]).norm() - p.radius[t.i[0]] - p.radius[t.j[0]];
      if (gap < 0) potential += 0.5 * kn * gap * gap;
      const int slot = t.find_state("bridge_volume");
      if (kappa > 0 && slot >= 0 && t.state(slot)[0] > 0) {
        const double R = p.radius[t.i[0]], lambda = 0.9 * std::sqrt(volume / R), gap_max = std::cbrt(volume);
        const double u0 = -kappa * R * lambda * (1 - std::exp(-gap_max / lambda));
        potential += gap < 0 ? u0 + kappa * R * gap
                             : -kappa * R * lambda * (std::exp(-gap / lambda) - std::exp(-gap_max / lambda));
      }
    }
    return Energy{kinetic + potential, kinetic + std::abs(potential)};
  };
}

// Two spheres of radii ra, rb on the x axis, `gap` apart (negative: overlapping), approaching
// at `speed` in total with zero momentum; one stage of `steps` steps.
struct Pair {
  double kn = 1000, alpha = 0.3, dt = 1e-6;
  int steps = 1000;
  double speed = 0.1, ra = kRadius, rb = kRadius, gap = 0;
  std::string integrator = "type: velocity_verlet";
  std::string laws;   // interactions after elastic/linear and damping/normal_viscous
  std::string extra;  // further top-level keys (liquid:, guards:)
  std::string yaml() const {
    const double ma = ra * ra * ra, mb = rb * rb * rb;
    return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: {rho}}}}}
particles:
  - add: {{position: [{xa:.17g}, 0, 0], radius: {ra}, velocity: [{va:.17g}, 0, 0]}}
  - add: {{position: [{xb:.17g}, 0, 0], radius: {rb}, velocity: [{vb:.17g}, 0, 0]}}
integrator: {{{integ}, dt: {dt:.17g}}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
  - {{type: damping/normal_viscous, alpha_n: {alpha}}}
{laws}run: {{steps: {steps}}}
{extra}
)", fmt::arg("rho", kDensity), fmt::arg("xa", -ra - gap / 2), fmt::arg("xb", rb + gap / 2), fmt::arg("ra", ra),
        fmt::arg("rb", rb), fmt::arg("va", speed * mb / (ma + mb)), fmt::arg("vb", -speed * ma / (ma + mb)),
        fmt::arg("integ", integrator), fmt::arg("dt", dt), fmt::arg("kn", kn), fmt::arg("alpha", alpha),
        fmt::arg("laws", laws), fmt::arg("steps", steps), fmt::arg("extra", extra));
  }
};

double reduced_mass(double ra, double rb) {
  const double ma = kDensity * 4.0 / 3.0 * std::numbers::pi * ra * ra * ra, mb = kDensity * 4.0 / 3.0 * std::numbers::pi * rb * rb * rb;
  return ma * mb / (ma + mb);
}
double contact_time(double kn, double m) { return std::numbers::pi / std::sqrt(kn / m); }
double restitution_unclipped(double alpha) { return std::exp(-alpha * std::numbers::pi / std::sqrt(1 - alpha * alpha)); }
double separation_speed(Simulation& sim) { return sim.particles().velocity[1][0] - sim.particles().velocity[0][0]; }

}  // namespace


TEST_CASE("stiffness 1e3 to 1e9 N/m: resolved steps bounce with the analytic restitution; the paper's dt is refused "
          "beyond the damped stability bound",
          "[extreme]") {
  // alpha_n = 0.3: e = exp(-pi alpha/sqrt(1 - alpha^2)) = 0.372. At 50 steps per contact time the
  // restitution is within 5 % (first order in dt, test_integrators.cpp). At the paper's 1e-6 s
  // the damped bound 2/omega0 (sqrt(1 + alpha^2) - alpha) = 1.49/omega0 is 4e-5 s (kn = 1e3),
  // 4e-6 s (1e5), 4e-7 s (1e7), 4e-8 s (1e9): the last two are refused before running.
  for (double kn : {1e3, 1e5, 1e7, 1e9}) {
    INFO("kn = " << kn);
    const double tc = contact_time(kn, kMass / 2);
    const Result resolved = attempt(Pair{.kn = kn, .dt = tc / 50, .steps = 160}.yaml(), pair_energy(kn));
    REQUIRE(resolved.outcome == Outcome::ran);
    CHECK(resolved.finite);
    CHECK(resolved.energy_held(1e-9));  // damped: it may only fall
    CHECK(separation_speed(**resolved.sim) / 0.1 == Approx(restitution_unclipped(0.3)).epsilon(0.05));
    const Result paper = attempt(Pair{.kn = kn, .dt = 1e-6, .steps = 400}.yaml(), pair_energy(kn));
    if (kn <= 1e5) {
      REQUIRE(paper.outcome == Outcome::ran);
      CHECK(paper.finite);
      CHECK(paper.energy_held(1e-9));
    } else {
      CHECK(paper.outcome == Outcome::refused);
      CHECK_THAT(paper.message, Catch::Contains("exceeds the stable bound") && Catch::Contains("damping/normal_viscous"));
    }
  }
}

TEST_CASE("every integrator bounces a 1e9 N/m contact at its resolved step with the analytic restitution", "[extreme]") {
  // 100 steps per contact time (omega0 dt = 0.031, inside every scheme's stated bound, gear's
  // 0.08 included); restitution within 5 %, energy never above its start — except as sampled by
  // symplectic Euler, whose velocity is the half-step one: its kinetic energy is up to O(omega0 dt)
  // off while the contact pushes (< 5 %), though nothing is gained over the collision.
  const double kn = 1e9, tc = contact_time(kn, kMass / 2);
  for (const char* integrator : {"type: velocity_verlet", "type: velocity_verlet, velocity_estimate: predicted",
                                 "type: symplectic_euler", "type: beeman", "type: gear"}) {
    INFO(integrator);
    const Result r = attempt(Pair{.kn = kn, .dt = tc / 100, .steps = 300, .integrator = integrator}.yaml(), pair_energy(kn));
    REQUIRE(r.outcome == Outcome::ran);
    CHECK(r.finite);
    INFO("E_max / E_start - 1 = " << r.energy_max / r.energy_start - 1);
    CHECK(r.energy_held(std::string(integrator) == "type: symplectic_euler" ? 0.05 : 1e-9));
    CHECK(separation_speed(**r.sim) / 0.1 == Approx(restitution_unclipped(0.3)).epsilon(0.05));
  }
}

TEST_CASE("a dt forced far beyond the stable bound is stopped at the first contact step with exit status 3", "[extreme]") {
  // kn = 1e9 at dt = 1e-6 (25x the bound) with --force: omega0 dt = sqrt(1e9 / 7.07e-7) 1e-6 =
  // 37.6, far beyond velocity Verlet's undamped limit 2; the contact-stability guard names the
  // pair at the step the spheres touch. Without that guard the energy guard still stops it: the
  // first contact step multiplies the kinetic energy by ~2e6 within the first window (10 steps).
  const std::string yaml = Pair{.kn = 1e9, .dt = 1e-6, .steps = 400}.yaml();
  const Result r = attempt(yaml, pair_energy(1e9), /*force=*/true);
  REQUIRE(r.outcome == Outcome::stopped);
  CHECK_THAT(r.message, Catch::Contains("omega0 dt = 37.6") && Catch::Contains("at step 1") &&
                            Catch::Contains("suggested time step"));
  const Result energy_only =
      attempt(Pair{.kn = 1e9, .dt = 1e-6, .steps = 400, .extra = "guards: {contact_stability: false}"}.yaml(),
              pair_energy(1e9), /*force=*/true);
  REQUIRE(energy_only.outcome == Outcome::stopped);
  CHECK_THAT(energy_only.message, Catch::Contains("kinetic energy grew") && Catch::Contains("suggested time step"));
  // The same through run(): exit status 3, not a crash.
  const auto dir = std::filesystem::temp_directory_path() / "granframe_extreme_forced";
  std::filesystem::remove_all(dir);
  RunOptions o;
  o.output_dir = dir.string();
  o.force = true;
  auto t = testing::make_sim(yaml, {}, o);
  CHECK((*t)->run() == kExitUnstable);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a dt forced 2.5x beyond the stable bound is stopped before a short collision gains energy", "[extreme]") {
  // kn = 1e7, alpha_n = 0.3 at dt = 1e-6 with --force (bound 3.96e-7 s): omega0 dt = 3.8 > 2.
  // The contact lasts only a few steps: unguarded, the pair left with 237 times the kinetic
  // energy it came with and the energy guard (1e4-fold within 10 steps) never fired. The
  // contact-stability guard checks every step once the lightest pair could be beyond the limit.
  const Result r = attempt(Pair{.kn = 1e7, .dt = 1e-6, .steps = 400}.yaml(), pair_energy(1e7), /*force=*/true);
  INFO("outcome " << name(r.outcome) << ", E_end / E_start = " << r.energy_end / r.energy_start);
  REQUIRE(r.outcome == Outcome::stopped);
  CHECK_THAT(r.message, Catch::Contains("omega0 dt = 3.76") && Catch::Contains("beyond 1.49"));
  // At the advisor's own bound the guard stays silent (omega0 dt = 1.49 < 2): no false alarm.
  const Result at_bound = attempt(Pair{.kn = 1e7, .dt = 3.9e-7, .steps = 1000}.yaml(), pair_energy(1e7));
  CHECK(at_bound.outcome == Outcome::ran);
}

TEST_CASE("gear order 5 forced to 10 steps per damped contact is stopped, not returned with energy gained", "[extreme]") {
  // At alpha_n = 0.8 the contact lasts pi / (omega0 sqrt(1 - 0.64)) = 10 steps for omega0 dt =
  // 0.188, beyond Gear 5's damped limit 0.102 (tools/integrator_limits.py): unguarded the pair
  // left with e = 3.9 (docs/numerics.md, table a).
  const double omega0 = std::sqrt(1000 / (kMass / 2));
  const double dt = std::numbers::pi * std::sqrt(1 - 0.64) / 10 / omega0;
  const Result r = attempt(Pair{.alpha = 0.8, .dt = dt, .steps = 200, .integrator = "type: gear"}.yaml(), pair_energy(1000),
                           /*force=*/true);
  REQUIRE(r.outcome == Outcome::stopped);
  CHECK_THAT(r.message, Catch::Contains("omega0 dt = 0.188") && Catch::Contains("beyond 0.102"));
}

TEST_CASE("the guard's damped limits agree with the advisor's worst-case bounds at alpha_n = 1", "[extreme]") {
  // Two tables written independently: the advisor's factors at alpha_n = 1 (integrator plugins'
  // advise_timestep) and the guard's interpolated limits. At alpha_n = 0 the symplectic schemes
  // reach 2 and Gear stays below it.
  struct Expected {
    const char* integrator;
    double at_zero, at_one;
  };
  for (const Expected& e : {Expected{"type: velocity_verlet", 2.0, 0.828}, Expected{"type: symplectic_euler", 2.0, 0.828},
                            Expected{"type: velocity_verlet, velocity_estimate: predicted", 2.0, 0.47},
                            Expected{"type: beeman", 2.0, 0.29}, Expected{"type: gear, order: 3", 1.419, 0.26},
                            Expected{"type: gear, order: 4", 0.94, 0.14}, Expected{"type: gear", 0.806, 0.08}}) {
    INFO(e.integrator);
    auto t = testing::make_sim(Pair{.integrator = e.integrator}.yaml());
    const auto* integrator = (**t).context().integrator;
    REQUIRE(integrator != nullptr);
    CHECK(integrator->stable_omega_dt(0.0) == Approx(e.at_zero).epsilon(0.01));
    // The guard tolerates 1 % growth per step where the advisor tolerates none: Gear 4, whose
    // spectral radius rises slowest past 1, differs most (0.149 against 0.14).
    CHECK(integrator->stable_omega_dt(1.0) == Approx(e.at_one).epsilon(0.07));
    // Overdamped: the damping rate sets the limit, 2 / (sqrt(1 + alpha^2) + alpha) times a constant.
    CHECK(integrator->stable_omega_dt(2.0) ==
          Approx(integrator->stable_omega_dt(1.0) * (std::sqrt(2.0) + 1) / (std::sqrt(5.0) + 2)).epsilon(0.01));
  }
}

TEST_CASE("a size ratio of 1:20 bounces with the reduced-mass restitution and holds a bridge at kappa sqrt(Ri Rj)/kn",
          "[extreme]") {
  // 0.25 mm on 5 mm (mass ratio 8000): the reduced mass is that of the small sphere within 1e-4;
  // e = 0.372 within 5 % at 50 steps per contact. Wet, at rest at contact with a 1 nL bridge
  // (alpha_n = 0.3, kappa = 0.4 N/m): the pair settles at the overlap where kn delta equals the
  // bridge force kappa R, R = sqrt(Ri Rj) = 1.118 mm (eq. 4 of the paper), i.e. 4.47e-7 m.
  const double rs = 0.25e-3, rb = 5e-3;
  const double tc = contact_time(1000, reduced_mass(rs, rb));
  const Result dry = attempt(Pair{.dt = tc / 50, .steps = 200, .ra = rs, .rb = rb}.yaml(), pair_energy(1000));
  REQUIRE(dry.outcome == Outcome::ran);
  CHECK(dry.finite);
  CHECK(dry.energy_held(1e-9));
  CHECK(separation_speed(**dry.sim) / 0.1 == Approx(restitution_unclipped(0.3)).epsilon(0.05));
  const Result wet = attempt(Pair{.steps = 20000, .speed = 0, .ra = rs, .rb = rb,
                                  .laws = "  - {type: capillary/richefeu, kappa: 0.4}\n",
                                  .extra = "liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}"}
                                 .yaml(),
                             nullptr);
  REQUIRE(wet.outcome == Outcome::ran);
  CHECK(wet.finite);
  CHECK(-(**wet.sim).pairs().gap[0] == Approx(0.4 * std::sqrt(rs * rb) / 1000).epsilon(1e-6));
}

TEST_CASE("alpha_n = 0 conserves energy, 0.99 and overdamped 1.5 end at rest in contact without a bounce", "[extreme]") {
  // alpha_n = 0: e = 1 and E conserved within the scheme's O((omega0 dt)^2) ripple (2e-3 at 50
  // steps per contact). alpha_n = 0.99: e = exp(-22) = 3e-10, i.e. no visible bounce.
  // alpha_n = 1.5 (accepted, overdamped: the law warns): the slow mode relaxes the overlap
  // without crossing zero, the unclipped viscous force then holds the pair — at rest, touching.
  const double tc = contact_time(1000, kMass / 2);
  const Result elastic = attempt(Pair{.alpha = 0, .dt = tc / 50, .steps = 200}.yaml(), pair_energy(1000));
  REQUIRE(elastic.outcome == Outcome::ran);
  CHECK(elastic.finite);
  CHECK(elastic.energy_held(2e-3));
  CHECK(separation_speed(**elastic.sim) / 0.1 == Approx(1.0).epsilon(1e-3));
  for (double alpha : {0.99, 1.5}) {
    INFO("alpha_n = " << alpha);
    const Result r = attempt(Pair{.alpha = alpha, .dt = tc / 50, .steps = 2000}.yaml(), pair_energy(1000));
    REQUIRE(r.outcome == Outcome::ran);
    CHECK(r.finite);
    CHECK(r.energy_held(1e-9));
    CHECK(std::abs(separation_speed(**r.sim)) < 1e-9);
    CHECK(r.energy_end < 1e-12 * r.energy_start);
  }
}

TEST_CASE("bridge volumes from 1e-21 to 1e-9 m^3 capture or release a pair as the energy balance says; zero is refused",
          "[extreme]") {
  // Two spheres separating from contact at v = 0.9 or 1.1 times the escape speed
  // sqrt(2 |U(0)| / m), U(0) = -kappa R lambda (1 - exp(-gap_max/lambda)): below it the bridge
  // pulls them back (bridge kept, E < 0 and falling through damped contacts), above it they part
  // (bridge ruptured) with the speed sqrt(v^2 - v_escape^2) = 0.458 v_escape. Between collisions
  // the bridge is conservative: E may never grow (tolerance 2e-3 of the scale: Verlet's ripple).
  // 1e-21 m^3 (a 1 um cube): lambda = 1.3 nm, crossed in about one step at these speeds: the
  // escape speed comes out ~15 % low and energy is lost, never gained (an accuracy limit the
  // capillary advisor does not flag: it reports 4e-6 s, from the stiffness kappa R/lambda).
  // 1e-9 m^3 (twice the sphere's volume, rupture at 1 mm): the neighbour range follows it.
  for (double volume : {1e-21, 1e-12, 1e-9}) {
    const double R = kRadius, lambda = 0.9 * std::sqrt(volume / R), gap_max = std::cbrt(volume);
    const double u0 = 0.4 * R * lambda * (1 - std::exp(-gap_max / lambda));
    const double v_escape = std::sqrt(2 * u0 / (kMass / 2));
    for (double factor : {0.9, 1.1}) {
      INFO("V = " << volume << " m^3, v = " << factor << " x " << v_escape << " m/s");
      const double v = factor * v_escape;
      const int steps = static_cast<int>(3 * gap_max / v / 1e-6) + 100;
      const Result r = attempt(Pair{.steps = steps, .speed = -v, .laws = "  - {type: capillary/richefeu, kappa: 0.4}\n",
                                    .extra = fmt::format("liquid: {{type: liquid/homogeneous, bridge_volume: {}}}", volume)}
                                   .yaml(),
                               pair_energy(1000, 0.4, volume));
      REQUIRE(r.outcome == Outcome::ran);
      CHECK(r.finite);
      CHECK(r.energy_held(2e-3));
      auto& sim = **r.sim;
      const double bridge = sim.pairs().size() ? sim.pairs().state(sim.pairs().find_state("bridge_volume"))[0] : 0.0;
      if (factor < 1) {
        CHECK(bridge == volume);
        CHECK(r.energy_end < 0);
      } else {
        CHECK(bridge == 0.0);
        const double expected = std::sqrt(v * v - v_escape * v_escape);
        CHECK(separation_speed(sim) == Approx(expected).epsilon(volume < 1e-18 ? 0.2 : 0.02));
      }
    }
  }
  const auto errors = testing::scene_errors(
      Pair{.laws = "  - {type: capillary/richefeu, kappa: 0.4}\n", .extra = "liquid: {type: liquid/homogeneous, bridge_volume: 0}"}
          .yaml());
  REQUIRE(errors.size() == 1);
  CHECK_THAT(errors[0], Catch::Contains("bridge_volume"));
}

TEST_CASE("kappa 1000 times the paper's pulls the pair to 0.4 radii: stopped by the overlap guard at alpha_n 0.3, "
          "at rest there at 0.8",
          "[extreme]") {
  // kappa = 400 N/m: the bridge force kappa R = 0.2 N balances kn delta at delta = 2e-4 m = 0.4 R.
  // Released at contact from rest, the pair overshoots to delta_eq (1 + e): 0.55 R at alpha_n = 0.3
  // (e = 0.37) -> beyond the guard's 0.5 R: stopped, the message says why; 0.41 R at 0.8 ->
  // runs and rests at 0.4 R. Across the gap the bridge is stiffer (kappa R/lambda = 5e3 N/m) than
  // the contact; the capillary advisor reports 2/sqrt(kappa R/(lambda m)) = 2.4e-5 s (accuracy:
  // the attraction softens with the gap, nothing oscillates), well above dt.
  const std::string wet = "  - {type: capillary/richefeu, kappa: 400}\n";
  const std::string liquid = "liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}";
  const Result bouncy = attempt(Pair{.alpha = 0.3, .steps = 5000, .speed = 0, .laws = wet, .extra = liquid}.yaml(), nullptr);
  REQUIRE(bouncy.outcome == Outcome::stopped);
  CHECK_THAT(bouncy.message, Catch::Contains("overlap of 0.5") && Catch::Contains("guard: 0.5"));
  const Result damped = attempt(Pair{.alpha = 0.8, .steps = 5000, .speed = 0, .laws = wet, .extra = liquid}.yaml(),
                                pair_energy(1000, 400, 1e-12));
  REQUIRE(damped.outcome == Outcome::ran);
  CHECK(damped.finite);
  CHECK(damped.energy_held(1e-9));
  CHECK(-(**damped.sim).pairs().gap[0] == Approx(0.4 * kRadius).epsilon(1e-9));
  const double lambda = 0.9 * std::sqrt(1e-12 / kRadius);
  const double capillary_bound = 2 / std::sqrt(400 * kRadius / lambda / (kMass / 2));
  int capillary_bounds = 0;
  for (const auto& b : (**damped.sim).timestep_bounds())
    if (b.source == "capillary/richefeu") {
      ++capillary_bounds;
      CHECK_FALSE(b.stability);
      CHECK(b.dt_max == Approx(capillary_bound).epsilon(1e-6));
    }
  CHECK(capillary_bounds == 1);
}

TEST_CASE("an initial overlap of half a radius is released without energy gain; beyond the guard fraction it is stopped",
          "[extreme]") {
  // 0.5 R at rest (paper's alpha_n = 0.8): the stored kn delta^2/2 = 3.1e-5 J turns into motion,
  // E only falls, the pair separates. 0.6 R: at the first guard check (step 10) the overlap is
  // still 0.56 R > 0.5 R: stopped, naming the overlap; raising guards.max_overlap_fraction to 0.7
  // lets the same start run.
  const Result half = attempt(Pair{.alpha = 0.8, .speed = 0, .gap = -0.5 * kRadius}.yaml(), pair_energy(1000));
  REQUIRE(half.outcome == Outcome::ran);
  CHECK(half.finite);
  CHECK(half.energy_held(1e-9));
  CHECK(separation_speed(**half.sim) > 0);
  CHECK_FALSE((**half.sim).pairs().active[0]);
  const Result more = attempt(Pair{.alpha = 0.8, .speed = 0, .gap = -0.6 * kRadius}.yaml(), pair_energy(1000));
  REQUIRE(more.outcome == Outcome::stopped);
  CHECK_THAT(more.message, Catch::Contains("overlap of 0.56"));
  const Result allowed = attempt(
      Pair{.alpha = 0.8, .speed = 0, .gap = -0.6 * kRadius, .extra = "guards: {max_overlap_fraction: 0.7}"}.yaml(),
      pair_energy(1000));
  REQUIRE(allowed.outcome == Outcome::ran);
  CHECK(allowed.finite);
  CHECK(allowed.energy_held(1e-9));
}

TEST_CASE("a 10 m/s impact bounces when damping keeps the overlap under half a radius, else it is stopped", "[extreme]") {
  // Undamped, the overlap peaks at v/omega0 = 2.7e-4 m = 0.53 R (more than 10 steps above 0.5 R):
  // stopped by the overlap guard ("the contact is too soft for the impact"). alpha_n = 0.3 peaks at
  // 0.36 R and bounces with e = 0.372 (2 %); alpha_n = 0.8 peaks at 0.23 R, e = 0.015 analytic,
  // 0.013 at dt = 1e-6 (the half-step velocity estimate, physics.md): within [0, 0.03].
  const Result undamped = attempt(Pair{.alpha = 0, .speed = 10, .gap = 1e-5}.yaml(), pair_energy(1000));
  REQUIRE(undamped.outcome == Outcome::stopped);
  CHECK_THAT(undamped.message, Catch::Contains("overlap of 0.5") && Catch::Contains("too soft for the impact"));
  const Result mild = attempt(Pair{.alpha = 0.3, .speed = 10, .gap = 1e-5}.yaml(), pair_energy(1000));
  REQUIRE(mild.outcome == Outcome::ran);
  CHECK(mild.finite);
  CHECK(mild.energy_held(1e-9));
  CHECK(separation_speed(**mild.sim) / 10 == Approx(restitution_unclipped(0.3)).epsilon(0.02));
  const Result paper = attempt(Pair{.alpha = 0.8, .speed = 10, .gap = 1e-5}.yaml(), pair_energy(1000));
  REQUIRE(paper.outcome == Outcome::ran);
  CHECK(paper.finite);
  CHECK(paper.energy_held(1e-9));
  CHECK(separation_speed(**paper.sim) / 10 > 0);
  CHECK(separation_speed(**paper.sim) / 10 < 0.03);
}

namespace {
// Step-to-step alternations of a sliding velocity: increments that change sign twice in a row
// (down-up-down), the signature of an over-corrected viscous update. A smooth extremum (the
// sliding following the normal force through the collision) changes sign once and is not one.
int count_zigzags(std::span<const double> v) {
  int n = 0;
  for (std::size_t k = 3; k < v.size(); ++k)
    if ((v[k] - v[k - 1]) * (v[k - 1] - v[k - 2]) < 0 && (v[k - 1] - v[k - 2]) * (v[k - 2] - v[k - 3]) < 0) ++n;
  return n;
}
}  // namespace

TEST_CASE("the paper's gamma_t = 1 N s/m at dt = 1e-6 s: the relaxed viscous branch stops sliding without "
          "zigzag; the explicit one is refused",
          "[extreme][friction]") {
  // Oblique 1 mm pair, 0.1 m/s normal and 0.01 m/s tangential, alpha_n = 0.8, mu = 0.4: the
  // sliding stops early in the contact, which then rolls. The viscous relaxation time
  // mt/gamma_t = 0.2 us is shorter than dt, so the explicit update overshoots (gamma_t dt/mt = 5):
  // the sliding reverses to ~2e-3 m/s and then zigzags step to step, held only by the Coulomb cap.
  // viscous_update: relaxed takes the force at the sliding velocity the step leads to: the
  // sliding velocity varies smoothly (count_zigzags: no step-to-step alternation past the
  // start) and stays ~1e-5 m/s. Both keep the energy (with spin) from growing. explicit is
  // refused unless forced: its stability bound 2 mt/gamma_t = 4e-7 s is below dt.
  struct Replay {
    Result result;
    int zigzags = 0;
    double after_stop = 0;  // largest |sliding velocity| once it first changed sign (stopped)
  };
  auto run = [](const std::string& update, bool force) {
    const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [-0.0005, 0, 0], radius: 0.0005, velocity: [0.05, 0.005, 0]}}
  - add: {{position: [0.0005, 0, 0], radius: 0.0005, velocity: [-0.05, -0.005, 0]}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4, viscous_update: {}}}
run: {{steps: 400}}
)", update);
    Replay r{attempt(yaml, pair_energy(1000), force)};
    if (r.result.outcome != Outcome::ran) return r;
    auto t = testing::make_sim(yaml, {}, RunOptions{.force = force});
    auto& sim = **t;
    const auto& p = sim.particles();
    std::vector<double> sliding;
    for (int k = 0; k < 400; ++k) {
      sim.step();
      if (sim.pairs().active[0])
        sliding.push_back(p.velocity[1][1] - p.velocity[0][1] - kRadius * (p.angular_velocity[1][2] + p.angular_velocity[0][2]));
    }
    r.zigzags = count_zigzags(sliding);
    bool stopped = false;
    for (std::size_t k = 1; k < sliding.size(); ++k) {
      stopped = stopped || sliding[k] * sliding[0] <= 0;
      if (stopped) r.after_stop = std::max(r.after_stop, std::abs(sliding[k]));
    }
    return r;
  };
  const Replay relaxed = run("relaxed", false);
  REQUIRE(relaxed.result.outcome == Outcome::ran);
  CHECK(relaxed.result.finite);
  CHECK(relaxed.result.energy_held(1e-9));
  INFO("relaxed: " << relaxed.zigzags << " zigzags, sliding after the stop " << relaxed.after_stop << " m/s");
  CHECK(relaxed.zigzags <= 1);
  CHECK(relaxed.after_stop < 3e-5);
  const Replay refused = run("explicit", false);
  REQUIRE(refused.result.outcome == Outcome::refused);
  CHECK_THAT(refused.result.message, Catch::Contains("friction/viscous_coulomb") && Catch::Contains("exceeds the stable bound"));
  const Replay forced = run("explicit", true);
  REQUIRE(forced.result.outcome == Outcome::ran);
  CHECK(forced.result.finite);
  CHECK(forced.result.energy_held(1e-9));
  INFO("explicit, forced: " << forced.zigzags << " zigzags, sliding after the stop " << forced.after_stop << " m/s");
  CHECK(forced.zigzags > 20);
  CHECK(forced.after_stop > 1e-3);  // the overshoot of the first explicit viscous step
}

namespace {
// Zigzags (reversals of the step-to-step change) of the sliding velocity at the contact point
// while an oblique 1 mm pair with the paper's friction is in contact (as in the test above).
struct Sliding {
  int zigzags = 0;         // sign changes of the sliding velocity's increments while in contact
  int late_zigzags = 0;    // the same from step 60 on, once any start-up transient is over
  double final_speed = 0;  // sliding speed of the contact point after the collision (m/s)
};

Sliding sliding_through_collision(const std::string& integrator) {
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [-0.0005, 0, 0], radius: 0.0005, velocity: [0.05, 0.005, 0]}}
  - add: {{position: [0.0005, 0, 0], radius: 0.0005, velocity: [-0.05, -0.005, 0]}}
integrator: {{{}, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}}
run: {{steps: 400}}
)", integrator);
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  const auto& p = sim.particles();
  auto sliding_velocity = [&] {
    return p.velocity[1][1] - p.velocity[0][1] - kRadius * (p.angular_velocity[1][2] + p.angular_velocity[0][2]);
  };
  std::vector<double> sliding;
  std::vector<int> at_step;
  for (int k = 0; k < 400; ++k) {
    sim.step();
    REQUIRE(p.velocity[0].allFinite());
    if (sim.pairs().active[0]) {
      sliding.push_back(sliding_velocity());
      at_step.push_back(k);
    }
  }
  Sliding out;
  out.zigzags = count_zigzags(sliding);
  std::size_t late = 0;
  while (late < at_step.size() && at_step[late] < 60) ++late;
  out.late_zigzags = count_zigzags(std::span<const double>(sliding).subspan(std::min(late, sliding.size())));
  out.final_speed = std::abs(sliding_velocity());
  return out;
}
}  // namespace

TEST_CASE("the relaxed viscous friction stops sliding cleanly with half-step and predicted Verlet and symplectic Euler",
          "[extreme][friction]") {
  // The relaxed update takes the viscous force at the sliding velocity the step leads to, with
  // the integrator's viscous_rate_limit (tools/integrator_limits.py) scaling its stiffness: 1 for
  // half-step Verlet and symplectic Euler, which hand the next force v + dt F/m; 0.66 for
  // predicted velocities, which hand it v + 1.5 dt F/m (and are not extrapolated again). One
  // alternation is the start, where the Coulomb cap grows with the normal force step by step;
  // the explicit update alternates at every step.
  for (const char* integrator : {"type: velocity_verlet", "type: symplectic_euler",
                                 "type: velocity_verlet, velocity_estimate: predicted"}) {
    INFO(integrator);
    CHECK(sliding_through_collision(integrator).zigzags <= 1);
  }
}

TEST_CASE("with Beeman and Gear the relaxed viscous friction settles after a start-up transient",
          "[extreme][friction]") {
  // Multistep predictors extrapolate the force history: the Coulomb-capped friction of a contact
  // born sliding, whose cap grows with the normal force step by step, excites their parasitic
  // mode at the start. With the relaxed update's stiffness scaled by their viscous_rate_limit
  // (0.39 to 0.12) it dies out before step 60; Beeman and Gear 3 then leave rolling like
  // half-step Verlet (within 15 %; measured 7 % and 14 %).
  const double reference = sliding_through_collision("type: velocity_verlet").final_speed;
  REQUIRE(reference > 0);
  REQUIRE(reference < 1e-4);
  for (const char* integrator : {"type: beeman", "type: gear, order: 3", "type: gear, order: 4", "type: gear"}) {
    INFO(integrator);
    const Sliding s = sliding_through_collision(integrator);
    CHECK(s.late_zigzags == 0);
    INFO("final sliding " << s.final_speed << " m/s, half-step Verlet " << reference << " m/s");
    // Gear 4 and 5 leave the collision sliding 30 % slower and 14 times faster (1.4e-4 m/s, 2 %
    // of the start's sliding) than Verlet: their predictors see the Coulomb-capped start.
    const bool high_order = std::string(integrator) != "type: beeman" && std::string(integrator) != "type: gear, order: 3";
    if (high_order)
      CHECK(s.final_speed < 0.03 * 5.7e-3);
    else
      CHECK(s.final_speed == Approx(reference).epsilon(0.15));
  }
}
