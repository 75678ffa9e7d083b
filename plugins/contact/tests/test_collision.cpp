// Two-sphere head-on collision against the analytic linear spring-dashpot solution.
//
// Derivation (independent of the code): with overlap x > 0 and reduced mass m, the contact obeys
//   m x'' + c x' + k x = 0,  c = 2 alpha sqrt(m k)  =>  damping ratio zeta = alpha,
// omega0 = sqrt(k/m), omega_d = omega0 sqrt(1 - alpha^2). With x(0) = 0, x'(0) = v0:
//   x(t) = v0/omega_d e^{-alpha omega0 t} sin(omega_d t).
// Without clipping the spheres separate when x returns to 0, at t_c = pi/omega_d, with
//   e = -x'(t_c)/v0 = exp(-alpha pi / sqrt(1 - alpha^2)).
// With clipping the contact force k x + c x' cannot become attractive; the spheres fly apart
// once it reaches 0 (then x'' = 0 and the relative speed is frozen), i.e. at the t where
//   tan(omega_d t) = -2 alpha sqrt(1-alpha^2) / (1 - 2 alpha^2)  (the root in (0, pi/omega_d)),
// and e = -x'(t)/v0 evaluated there; the overlap itself ends later, once the spheres have
// moved apart by the remaining overlap at speed e v0. Computed below from the closed form.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <numbers>

using namespace granframe;

namespace {

struct Analytic {
  double restitution, duration;
};

Analytic spring_dashpot(double k, double m, double alpha, bool clip) {
  const double w0 = std::sqrt(k / m), wd = w0 * std::sqrt(1 - alpha * alpha);
  double t = std::numbers::pi / wd;
  if (clip) {
    // k x + c x' = 0 with x = A e^{-a w0 t} sin(wd t): k sin + c(-a w0 sin + wd cos) = 0
    // (dividing by A e^{..}); with c = 2 a m w0: (w0^2 - 2 a^2 w0^2) sin + 2 a w0 wd cos = 0.
    double phase = std::atan2(-2 * alpha * std::sqrt(1 - alpha * alpha), 1 - 2 * alpha * alpha);
    if (phase <= 0) phase += std::numbers::pi;  // alpha = 0: the force vanishes with x, at pi
    t = phase / wd;
  }
  // x'(t)/v0 = e^{-a w0 t}(cos(wd t) - a w0/wd sin(wd t))
  const double xdot = std::exp(-alpha * w0 * t) * (std::cos(wd * t) - alpha * w0 / wd * std::sin(wd * t));
  const double e = -xdot;
  // Clipped: the force is 0 but the spheres still overlap by x(t)/v0 = e^{-a w0 t} sin(wd t)/wd;
  // they close it at the frozen relative speed e v0, so the overlap lasts that much longer.
  if (clip) t += std::exp(-alpha * w0 * t) * std::sin(wd * t) / wd / e;
  return {e, t};
}

struct Measured {
  double restitution, duration;
};

Measured collide(double alpha, bool clip, double dt, const std::string& estimate = "half_step") {
  const double v = 0.05;
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [-0.000501, 0, 0], radius: 0.0005, velocity: [{v}, 0, 0]}}
  - add: {{position: [0.000501, 0, 0], radius: 0.0005, velocity: [-{v}, 0, 0]}}
integrator: {{type: velocity_verlet, dt: {dt}, velocity_estimate: {est}}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: {alpha}, clip: {clip}}}
run: {{time: 0.001}}
)", fmt::arg("v", v), fmt::arg("dt", dt), fmt::arg("alpha", alpha), fmt::arg("clip", clip ? "true" : "false"),
                                       fmt::arg("est", estimate));
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  double t_start = -1, t_end = -1;
  const double steps = 0.001 / dt;
  for (int s = 0; s < steps; ++s) {
    sim.step();
    const bool touching = sim.pairs().size() && sim.pairs().active[0];
    const double now = sim.context().time;
    if (touching && t_start < 0) t_start = now - dt;
    if (!touching && t_start >= 0 && t_end < 0) t_end = now - dt;
  }
  const double v_after = sim.particles().velocity[1][0] - sim.particles().velocity[0][0];
  return {v_after / (2 * v), t_end - t_start};
}

}  // namespace

TEST_CASE("head-on collision: restitution and contact duration match the linear spring-dashpot", "[laws][collision]") {
  const double m = 2700 * 4.0 / 3.0 * std::numbers::pi * std::pow(0.0005, 3);
  const double m_red = m / 2;
  for (double alpha : {0.0, 0.1, 0.3, 0.8}) {
    for (bool clip : {false, true}) {
      const Analytic a = spring_dashpot(1000, m_red, alpha, clip);
      const double dt = a.duration / 4000;  // fine enough that integrator error is < 0.1 %
      const Measured got = collide(alpha, clip, dt);
      INFO("alpha_n = " << alpha << ", clip = " << clip << ", dt = " << dt);
      // Tolerances: restitution within 1 % (relative, plus 1e-4 absolute for alpha=0.8 unclipped
      // where e = 0.015); contact duration within 2 steps.
      CHECK(got.restitution == Approx(a.restitution).epsilon(0.01).margin(1e-4));
      CHECK(std::abs(got.duration - a.duration) <= 2 * dt);
    }
  }
}

TEST_CASE("collision restitution converges to the analytic value as dt shrinks", "[laws][collision]") {
  const double m_red = 2700 * 4.0 / 3.0 * std::numbers::pi * std::pow(0.0005, 3) / 2;
  const Analytic a = spring_dashpot(1000, m_red, 0.8, false);
  const double coarse = std::abs(collide(0.8, false, a.duration / 100).restitution - a.restitution);
  const double fine = std::abs(collide(0.8, false, a.duration / 1000).restitution - a.restitution);
  CHECK(fine < coarse / 5);  // at least first order
}

TEST_CASE("the paper's alpha_n = 0.8 gives e = 0.015 unclipped and 0.18 clipped (physics.md)", "[laws][collision]") {
  // The simulated collision, not only the closed form: the kernel's spring and dashpot must give
  // the paper's figures (the closed form is checked alongside, as the derivation's sanity check).
  const double m_red = 2700 * 4.0 / 3.0 * std::numbers::pi * std::pow(0.0005, 3) / 2;
  for (bool clip : {false, true}) {
    const double expected = clip ? 0.18 : 0.0152, margin = clip ? 0.01 : 0.0005;
    const Analytic a = spring_dashpot(1000, m_red, 0.8, clip);
    const Measured got = collide(0.8, clip, a.duration / 4000);
    INFO("clip = " << clip);
    CHECK(a.restitution == Approx(expected).margin(margin));
    CHECK(got.restitution == Approx(expected).margin(margin));
    CHECK(got.duration > 0);  // the spheres touched and parted within the run
  }
}
