// The integrators against exact and analytic motions: free flight, fixed particles, spin, the
// order of convergence on a collision and on a persistent contact, energy over many periods of
// an undamped contact, and checkpoint/resume of the schemes that keep a history (gear, beeman).
//
// Reference motions (independent of the code):
// - Free flight: x(t) = x0 + v0 t, v and omega constant; under gravity x(t) = x0 + v0 t + g t^2/2,
//   which a scheme exact for constant acceleration (velocity Verlet, Beeman, Gear) reproduces to
//   round-off, while symplectic Euler lands g·dt·t/2 too far (x_n = x0 + v0 t + g dt^2 n(n+1)/2).
// - Collision of two equal spheres (reduced mass m, overlap x, x(0) = 0, x'(0) = v0):
//   m x'' + c x' + k x = 0, c = 2 alpha sqrt(m k): undamped e = 1; damped with clip (the force
//   kx + cx' may not become attractive) the spheres fly apart when it reaches 0, at
//   tan(wd t) = -2 alpha sqrt(1-alpha^2)/(1 - 2 alpha^2), e = -x'(t)/v0 (as in test_collision.cpp).
// - Persistent contact: sphere B (mass m) rests on a fixed sphere A under gravity at the
//   equilibrium overlap m g / k and is kicked upwards by v0 (small enough never to leave
//   contact): u = z - z_eq obeys m u'' + c u' + k u = 0, u = v0/wd e^{-zeta w0 t} sin(wd t),
//   w0 = sqrt(k/m). The damping law uses the kernel's reduced mass m_A m_B/(m_A + m_B) = m/2
//   even though A is fixed, so c = 2 alpha sqrt(k m/2) and zeta = alpha/sqrt(2).
//
// Orders (global error ~ dt^p), what the tests assert and why:
// - Collisions: the contact force is only C0 at the start and end of contact (a kink; undamped)
//   or jumps there (the damping force c x' switches on at x = 0 with x' = v0 != 0). A kink limits
//   every scheme here to p = 2; a jump that no step straddles exactly costs O(dt) of impulse,
//   so damped restitution converges at p = 1 whatever the scheme (docs/numerics.md).
//   Symplectic Euler is the leapfrog (its velocity is Verlet's half-step one): on free-flight
//   outcomes of position-only forces it is second order, like velocity Verlet.
// - Persistent damped contact (smooth force): velocity Verlet half_step 1 (damping sees v half a
//   step old), predicted 2, symplectic Euler 1, Beeman 2, Gear 2 (its higher derivatives start
//   at 0, which costs the orders above 2 in this problem; docs/numerics.md).
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <numbers>

using namespace granframe;
namespace fs = std::filesystem;

namespace {

constexpr double kRadius = 0.0005, kDensity = 2700, kKn = 1000;
const double kMass = kDensity * 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius;

struct Scheme {
  const char* label;
  const char* yaml;  // the integrator's keys except dt
};
const Scheme kVV{"velocity_verlet", "type: velocity_verlet"};
const Scheme kVVPredicted{"velocity_verlet (predicted)", "type: velocity_verlet, velocity_estimate: predicted"};
const Scheme kEuler{"symplectic_euler", "type: symplectic_euler"};
const Scheme kBeeman{"beeman", "type: beeman"};
const Scheme kGear3{"gear order 3", "type: gear, order: 3"};
const Scheme kGear4{"gear order 4", "type: gear, order: 4"};
const Scheme kGear5{"gear order 5", "type: gear"};
const std::vector<Scheme> kAll{kVV, kVVPredicted, kEuler, kBeeman, kGear3, kGear4, kGear5};

std::string integrator(const Scheme& s, double dt) { return fmt::format("{{{}, dt: {:.17g}}}", s.yaml, dt); }

// Restitution of a head-on collision of two 1 mm spheres starting exactly in touch (gap 0).
double restitution(const Scheme& s, double alpha, bool clip, double dt) {
  const double v = 0.05;
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: {rho}}}}}
particles:
  - add: {{position: [{xa:.17g}, 0, 0], radius: {r}, velocity: [{v}, 0, 0]}}
  - add: {{position: [{xb:.17g}, 0, 0], radius: {r}, velocity: [-{v}, 0, 0]}}
integrator: {integ}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
  - {{type: damping/normal_viscous, alpha_n: {alpha}, clip: {clip}}}
run: {{time: 1}}
)", fmt::arg("rho", kDensity), fmt::arg("r", kRadius), fmt::arg("xa", -kRadius), fmt::arg("xb", kRadius),
    fmt::arg("v", v), fmt::arg("integ", integrator(s, dt)), fmt::arg("kn", kKn), fmt::arg("alpha", alpha),
    fmt::arg("clip", clip ? "true" : "false"));
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  const double contact_time = std::numbers::pi / std::sqrt(kKn / (kMass / 2));
  const int steps = static_cast<int>(std::ceil(3 * contact_time / dt));  // well past separation
  for (int k = 0; k < steps; ++k) sim.step();
  REQUIRE_FALSE(sim.pairs().active[0]);
  return (sim.particles().velocity[1][0] - sim.particles().velocity[0][0]) / (2 * v);
}

double clipped_restitution(double alpha) {
  const double w0 = std::sqrt(kKn / (kMass / 2)), wd = w0 * std::sqrt(1 - alpha * alpha);
  double phase = std::atan2(-2 * alpha * std::sqrt(1 - alpha * alpha), 1 - 2 * alpha * alpha);
  if (phase <= 0) phase += std::numbers::pi;
  const double t = phase / wd;
  return -std::exp(-alpha * w0 * t) * (std::cos(wd * t) - alpha * w0 / wd * std::sin(wd * t));
}

// The persistent contact: sphere B on fixed sphere A under gravity, kicked by v0 from the
// equilibrium overlap. Returns the scene; B is particle 1.
constexpr double kGravity = 9.81, kKick = 2e-4;
const double kSag = kMass * kGravity / kKn;  // equilibrium overlap
std::string resting_pair(const Scheme& s, double dt, double alpha) {
  const std::string damping = alpha > 0 ? fmt::format("  - {{type: damping/normal_viscous, alpha_n: {}}}\n", alpha) : "";
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: {rho}}}}}
gravity: [0, 0, -{g}]
particles:
  - add: {{position: [0, 0, 0], radius: {r}, fixed: true}}
  - add: {{position: [0, 0, {z:.17g}], radius: {r}, velocity: [0, 0, {v0}]}}
integrator: {integ}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
{damping}run: {{time: 1}}
)", fmt::arg("rho", kDensity), fmt::arg("g", kGravity), fmt::arg("r", kRadius), fmt::arg("z", 2 * kRadius - kSag),
    fmt::arg("v0", kKick), fmt::arg("integ", integrator(s, dt)), fmt::arg("kn", kKn), fmt::arg("damping", damping));
}

// Error of (u, u') against the analytic damped oscillation after `periods` periods, in units of
// the kick: sqrt((w0 du)^2 + du'^2) / v0.
double resting_pair_error(const Scheme& s, double alpha, int steps_per_period, double periods) {
  const double w0 = std::sqrt(kKn / kMass), zeta = alpha / std::sqrt(2.0), wd = w0 * std::sqrt(1 - zeta * zeta);
  const double dt = 2 * std::numbers::pi / wd / steps_per_period;
  auto t = testing::make_sim(resting_pair(s, dt, alpha));
  auto& sim = **t;
  const int steps = static_cast<int>(std::lround(periods * steps_per_period));
  for (int k = 0; k < steps; ++k) sim.step();
  REQUIRE(sim.pairs().active[0]);  // never left contact
  const double time = sim.context().time;
  const double decay = std::exp(-zeta * w0 * time);
  const double u = kKick / wd * decay * std::sin(wd * time);
  const double du = kKick * decay * (std::cos(wd * time) - zeta * w0 / wd * std::sin(wd * time));
  const auto& p = sim.particles();
  const double error_u = p.position[1][2] - (2 * kRadius - kSag) - u, error_du = p.velocity[1][2] - du;
  return std::hypot(w0 * error_u, error_du) / kKick;
}

double order(double coarse_error, double fine_error, double refinement) {
  return std::log(coarse_error / fine_error) / std::log(refinement);
}

}  // namespace

TEST_CASE("free flight and torque-free spin are exact for every integrator", "[integrators]") {
  // Two spheres far apart (no contact), moving and spinning: nothing may change but x += v dt.
  for (const Scheme& s : kAll) {
    INFO(s.label);
    const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [0, 0, 0], radius: 0.0005, velocity: [0.3, -0.2, 0.1], angular_velocity: [50, -20, 7]}}
  - add: {{position: [0.01, 0, 0], radius: 0.0005, velocity: [-0.1, 0, 0.05], angular_velocity: [0, 0, -300]}}
integrator: {}
interactions:
  - {{type: elastic/linear, kn: 1000}}
run: {{time: 1}}
)", integrator(s, 1e-6));
    auto t = testing::make_sim(yaml);
    auto& sim = **t;
    const auto& p = sim.particles();
    const std::vector<Vec3> x0 = p.position, v0 = p.velocity, w0 = p.angular_velocity;
    const int steps = 500;
    for (int k = 0; k < steps; ++k) sim.step();
    for (std::size_t i = 0; i < 2; ++i) {
      CHECK(p.velocity[i] == v0[i]);
      CHECK(p.angular_velocity[i] == w0[i]);
      CHECK((p.position[i] - (x0[i] + steps * 1e-6 * v0[i])).norm() < 1e-15);  // round-off of 500 additions
    }
  }
}

TEST_CASE("a fall under gravity is exact for velocity Verlet, Beeman and Gear; symplectic Euler is g dt t / 2 ahead",
          "[integrators]") {
  // Exactness also needs the forces of the initial state at the first step (the kernel evaluates
  // them when the simulation is built): with F(0) = 0 every scheme would lag by g dt/2 in speed.
  const double dt = 1e-4, g = 9.81;
  const int steps = 200;
  const double time = steps * dt;
  for (const Scheme& s : kAll) {
    INFO(s.label);
    const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
gravity: [0, 0, -{g}]
particles:
  - add: {{position: [0, 0, 1], radius: 0.0005, velocity: [0.1, 0, 0.5]}}
integrator: {integ}
run: {{time: 1}}
)", fmt::arg("g", g), fmt::arg("integ", integrator(s, dt)));
    auto t = testing::make_sim(yaml);
    auto& sim = **t;
    for (int k = 0; k < steps; ++k) sim.step();
    const auto& p = sim.particles();
    const double z_exact = 1 + 0.5 * time - 0.5 * g * time * time;
    const double vz_exact = 0.5 - g * time;
    const double z_expected = std::string(s.yaml) == kEuler.yaml ? z_exact - 0.5 * g * dt * time : z_exact;
    CHECK(p.position[0][2] == Approx(z_expected).epsilon(1e-12));
    CHECK(p.position[0][0] == Approx(0.1 * time).epsilon(1e-12));
    CHECK(p.velocity[0][2] == Approx(vz_exact).epsilon(1e-12));
  }
}

TEST_CASE("a fixed particle keeps its imposed velocity and spin and moves with them while pushed", "[integrators]") {
  // A fixed sphere driven at constant velocity into a free one: the contact force acts on both,
  // but the fixed sphere's velocity and spin stay as given and its position advances with them.
  for (const Scheme& s : kAll) {
    INFO(s.label);
    const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [0, 0, 0], radius: 0.0005, velocity: [0.02, 0, 0], angular_velocity: [0, 0, 10], fixed: true}}
  - add: {{position: [0.00099, 0, 0], radius: 0.0005}}
integrator: {}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.3}}
run: {{time: 1}}
)", integrator(s, 1e-6));
    auto t = testing::make_sim(yaml);
    auto& sim = **t;
    const int steps = 300;
    bool pushed = false;
    for (int k = 0; k < steps; ++k) {
      sim.step();
      pushed = pushed || sim.particles().force[0].norm() > 0;
    }
    const auto& p = sim.particles();
    CHECK(pushed);
    CHECK(p.velocity[0] == Vec3(0.02, 0, 0));
    CHECK(p.angular_velocity[0] == Vec3(0, 0, 10));
    CHECK(p.position[0][0] == Approx(0.02 * steps * 1e-6).epsilon(1e-12));
    CHECK(p.velocity[1][0] > 0.02);  // the free sphere was pushed ahead
  }
}

TEST_CASE("an oblique frictional collision conserves total angular momentum with spin I = 2/5 m R^2",
          "[integrators][rotation]") {
  // Friction torques b_i n x ft and b_j n x ft (b = R + gap/2, b_i + b_j = the centre distance)
  // exactly balance the orbital torque of ft: L = sum m x x v + I omega is conserved. Velocity
  // Verlet and symplectic Euler conserve it to round-off (forces and torques come from the same
  // positions and both schemes are linear in them); Beeman and Gear evaluate forces at
  // predicted positions they then correct, so they conserve it to their truncation error. A
  // wrong inertia, a sign error or a forgotten spin update would miss by the whole friction
  // spin, which the tolerance is measured against.
  for (const Scheme& s : kAll) {
    INFO(s.label);
    const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [-0.0005, 0, 0], radius: 0.0005, velocity: [0.05, 0.02, 0], angular_velocity: [0, 0, 5]}}
  - add: {{position: [0.0005, 0, 0], radius: 0.0005, velocity: [-0.05, -0.02, 0]}}
integrator: {}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.3}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.1}}
run: {{time: 1}}
)", integrator(s, 1e-6));
    auto t = testing::make_sim(yaml);
    auto& sim = **t;
    const auto& p = sim.particles();
    auto angular_momentum = [&] {
      Vec3 L = Vec3::Zero();
      for (int i = 0; i < 2; ++i) L += p.mass[i] * p.position[i].cross(p.velocity[i]) + p.inertia[i] * p.angular_velocity[i];
      return L;
    };
    CHECK(p.inertia[0] == Approx(0.4 * kMass * kRadius * kRadius).epsilon(1e-12));
    const Vec3 L0 = angular_momentum();
    const std::vector<Vec3> w0 = p.angular_velocity;
    for (int k = 0; k < 300; ++k) sim.step();
    REQUIRE_FALSE(sim.pairs().active[0]);
    double spin = 0;  // angular momentum the friction moved into spin
    for (int i = 0; i < 2; ++i) spin += p.inertia[i] * (p.angular_velocity[i] - w0[i]).norm();
    REQUIRE(spin > 0.1 * L0.norm());
    const double miss = (angular_momentum() - L0).norm() / spin;
    INFO("friction spin " << spin << " kg m^2/s, |L - L0| / spin = " << miss);
    const bool exact = std::string(s.yaml) == kVV.yaml || std::string(s.yaml) == kVVPredicted.yaml ||
                       std::string(s.yaml) == kEuler.yaml;
    CHECK(miss < (exact ? 1e-9 : 1e-3));
  }
}

TEST_CASE("collision restitution converges at second order undamped and first order damped, for every integrator",
          "[integrators][collision]") {
  // dt = t_c/(N + 0.37): the end of contact falls at an arbitrary place within a step (as in a
  // packing), the start exactly on a step. Errors from N = 20 to 40 (undamped) and 40 to 80
  // (damped, clip), orders within 0.25 of the expectation (header comment).
  const double contact_time = std::numbers::pi / std::sqrt(kKn / (kMass / 2));
  const double e_damped = clipped_restitution(0.3);
  for (const Scheme& s : kAll) {
    INFO(s.label);
    const double coarse = std::abs(restitution(s, 0.0, false, contact_time / 20.37) - 1.0);
    const double fine = std::abs(restitution(s, 0.0, false, contact_time / 40.37) - 1.0);
    const double p_undamped = order(coarse, fine, 40.37 / 20.37);
    INFO("undamped: |e - 1| = " << coarse << " -> " << fine << ", order " << p_undamped);
    CHECK(fine < 1e-3);
    CHECK(std::abs(p_undamped - 2.0) < 0.25);
    const double coarse_d = std::abs(restitution(s, 0.3, true, contact_time / 40.37) - e_damped);
    const double fine_d = std::abs(restitution(s, 0.3, true, contact_time / 80.37) - e_damped);
    const double p_damped = order(coarse_d, fine_d, 80.37 / 40.37);
    INFO("damped (alpha_n = 0.3, clip): |e - e_exact| = " << coarse_d << " -> " << fine_d << ", order " << p_damped);
    CHECK(fine_d < 0.015 * e_damped);
    CHECK(std::abs(p_damped - 1.0) < 0.25);
  }
}

TEST_CASE("a persistent damped contact converges at each scheme's order: Verlet half-step 1, predicted 2, "
          "symplectic Euler 1, Beeman 2, Gear >= 2",
          "[integrators]") {
  // alpha_n = 0.3 (zeta = 0.21), 3.25 periods (a turning point, where a velocity lag shows),
  // 80 and 160 steps per period.
  struct Expectation {
    Scheme scheme;
    double order;
    bool at_least;
  };
  const std::vector<Expectation> cases{{kVV, 1, false},     {kVVPredicted, 2, false}, {kEuler, 1, false}, {kBeeman, 2, false},
                                       {kGear3, 2, true},   {kGear4, 2, true},        {kGear5, 2, true}};
  for (const auto& c : cases) {
    INFO(c.scheme.label);
    const double coarse = resting_pair_error(c.scheme, 0.3, 80, 3.25), fine = resting_pair_error(c.scheme, 0.3, 160, 3.25);
    const double p = order(coarse, fine, 2.0);
    INFO("error " << coarse << " -> " << fine << ", order " << p);
    CHECK(fine < 0.01);
    if (c.at_least) CHECK(p > c.order - 0.2);
    else CHECK(std::abs(p - c.order) < 0.2);
  }
}

TEST_CASE("an undamped contact keeps its energy over 1000 periods with the symplectic schemes; Gear drifts slowly",
          "[integrators][energy]") {
  // The resting pair without damping: E = m u'^2/2 + k u^2/2 (gravity and the equilibrium
  // overlap cancel in u = z - z_eq) is conserved. At 20 steps per period (w0 dt = 0.31) a
  // symplectic scheme's energy oscillates by O((w0 dt)^2) without secular change: we require
  // |E/E0 - 1| < 5 % everywhere and the mean of the last 50 periods within 0.1 % of the first 50.
  // Symplectic Euler's velocity is the half-step one, so its E oscillates at O(w0 dt): < 35 %.
  // Gear (not symplectic) at 40 steps per period loses energy steadily: order 5 loses less than
  // 1 % over the 1000 periods, but loses.
  const double w0 = std::sqrt(kKn / kMass);
  auto energy_ratio = [&](const Scheme& s, int steps_per_period, double& worst, double& early, double& late) {
    const double dt = 2 * std::numbers::pi / w0 / steps_per_period;
    auto t = testing::make_sim(resting_pair(s, dt, 0.0));
    auto& sim = **t;
    const auto& p = sim.particles();
    const double e0 = 0.5 * kMass * kKick * kKick;
    const int periods = 1000, window = 50 * steps_per_period;
    worst = early = late = 0;
    for (int k = 0; k < periods * steps_per_period; ++k) {
      sim.step();
      const double u = p.position[1][2] - (2 * kRadius - kSag), du = p.velocity[1][2];
      const double e = (0.5 * kMass * du * du + 0.5 * kKn * u * u) / e0;
      worst = std::max(worst, std::abs(e - 1));
      if (k < window) early += e / window;
      if (k >= periods * steps_per_period - window) late += e / window;
    }
  };
  for (const Scheme& s : {kVV, kBeeman, kEuler}) {
    INFO(s.label);
    double worst, early, late;
    energy_ratio(s, 20, worst, early, late);
    INFO("max |E/E0 - 1| = " << worst << ", first 50 periods " << early << ", last 50 " << late);
    CHECK(worst < (std::string(s.yaml) == kEuler.yaml ? 0.35 : 0.05));
    CHECK(std::abs(late - early) < 1e-3);
  }
  double worst, early, late;
  energy_ratio(kGear5, 40, worst, early, late);
  INFO("gear: first 50 periods " << early << ", last 50 " << late);
  CHECK(late < early);
  CHECK(early - late < 0.01);
}

TEST_CASE("gear and beeman resume from a checkpoint exactly as the uninterrupted run", "[integrators][checkpoint]") {
  // The checkpoint scene of tests/unit/test_checkpoint.cpp (64 spheres, collisions, rebuilds, a
  // stage that halves dt) with the schemes whose state lives in particle fields and in their
  // save_state(): a forgotten derivative or previous acceleration would show in the positions.
  for (const Scheme& s : {kGear5, kBeeman}) {
    INFO(s.label);
    const std::string scene = fmt::format(R"(
granframe: 1
seed: 7
materials: {{glass: {{density: 2700}}}}
domain: {{box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]], periodic: true}}
particles:
  - {{generate: lattice, diameter: 0.001, spacing: 0.0012, material: glass, random_velocity: 0.05,
     region: {{box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]]}}}}
integrator: {}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.3}}
output: {{series_every: 50}}
stages:
  - {{name: first, until: {{steps: 400}}}}
  - {{name: second, set: {{integrator.dt: 5.0e-7}}, until: {{steps: 600}}}}
)", integrator(s, 1e-6));
    auto run = [&](const fs::path& dir, std::int64_t stop_at, const std::string& resume, int& status) {
      RunOptions o;
      o.output_dir = dir.string();
      o.stop_at_step = stop_at;
      o.resume = resume;
      auto t = testing::make_sim(scene, {}, o);
      status = (*t)->run();
      auto& p = (*t)->particles();
      std::vector<Vec3> x(p.size());
      for (std::size_t i = 0; i < p.size(); ++i) x[p.id[i]] = p.position[i];
      return x;
    };
    const std::string tag = std::string(s.yaml) == kBeeman.yaml ? "beeman" : "gear";
    const fs::path a = fs::temp_directory_path() / ("granframe_integrators_ckpt_a_" + tag);
    const fs::path b = fs::temp_directory_path() / ("granframe_integrators_ckpt_b_" + tag);
    fs::remove_all(a);
    fs::remove_all(b);
    int status = -1;
    const auto reference = run(a, -1, "", status);
    REQUIRE(status == kExitOk);
    const auto stopped = run(b, 650, "", status);
    REQUIRE(status == kExitInterrupted);
    const auto resumed = run(b, -1, (b / "checkpoint.h5").string(), status);
    REQUIRE(status == kExitOk);
    double moved = 0, worst = 0;
    for (std::size_t k = 0; k < reference.size(); ++k) {
      worst = std::max(worst, (resumed[k] - reference[k]).norm());
      moved = std::max(moved, (stopped[k] - reference[k]).norm());
    }
    CHECK(moved > 1e-6);
    CHECK(worst < 1e-15);
    fs::remove_all(a);
    fs::remove_all(b);
  }
}

TEST_CASE("gear, beeman and predicted Verlet state their stability bounds and a larger dt is refused",
          "[integrators][timestep]") {
  // On a linear spring-dashpot with damping ratio up to 1 (the integrator cannot see alpha_n):
  // omega0·dt <= 0.08 (gear order 5), 0.29 (beeman), 0.47 (predicted Verlet); the 1 mm pair at
  // kn = 1000 N/m has omega0 = 3.76e4 rad/s. Half-step Verlet and symplectic Euler add nothing:
  // the damping law's 2/omega0 (sqrt(1 + alpha^2) - alpha) is their exact bound.
  const double omega0 = std::sqrt(kKn / (kMass / 2));
  struct Case {
    Scheme scheme;
    double factor;
    const char* type;
  };
  for (const auto& c : {Case{kGear5, 0.08, "gear"}, Case{kBeeman, 0.29, "beeman"}, Case{kVVPredicted, 0.47, "velocity_verlet"}}) {
    INFO(c.scheme.label);
    auto make = [&](double dt) {
      return testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [-0.0006, 0, 0], radius: 0.0005}}
  - add: {{position: [0.0006, 0, 0], radius: 0.0005}}
integrator: {}
interactions:
  - {{type: elastic/linear, kn: 1000}}
run: {{steps: 1}}
)", integrator(c.scheme, dt)));
    };
    const double bound = c.factor / omega0;
    auto below = make(0.9 * bound);
    CHECK_NOTHROW((*below)->check_timestep());
    auto above = make(1.1 * bound);
    CHECK_THROWS_AS((*above)->check_timestep(), UsageError);
    CHECK_THROWS_WITH((*above)->check_timestep(), Catch::Contains(std::string("of ") + c.type));
  }
}
