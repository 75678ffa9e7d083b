// Head-on impact of a wet pair: below a sticking speed the bridge holds the spheres together,
// above it they separate. The DEM threshold is compared with an independent fine-step RK4
// integration of the pair's 1-D equation of motion (and, undamped, with energy conservation).
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <numbers>

using namespace granframe;

namespace {

// The pair: two 1 mm glass spheres, kn = 1000 N/m, kappa = 0.4 N/m, one 1 nL bridge (theta = 0).
constexpr double kRadius = 0.0005, kDensity = 2700, kKn = 1000, kKappa = 0.4, kVolume = 1e-12;
const double kMass = kDensity * 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius;
const double kReducedMass = kMass / 2;
// Richefeu's law for equal spheres: R = R' = radius, r = 1, lambda = 0.9 sqrt(V/R),
// delta_max = V^(1/3).
const double kLambda = 0.9 * std::sqrt(kVolume / kRadius);
const double kRupture = std::cbrt(kVolume);

// Force along the normal, positive = pushes the spheres apart, on the gap x and its rate v.
double pair_force(double x, double v, double alpha) {
  if (x < 0) return -kKn * x - 2 * alpha * std::sqrt(kReducedMass * kKn) * v - kKappa * kRadius;
  if (x <= kRupture) return -kKappa * kRadius * std::exp(-x / kLambda);
  return 0.0;
}

// m x'' = F(x, x') from x = 0, x' = -v0 (approach). The outcome is settled on the first
// rebound: the pair separates if the gap passes delta_max while opening; it sticks if the gap
// stops opening (x' <= 0) inside the bridge, since every later bounce only loses energy.
bool rk4_separates(double v0, double alpha) {
  const double omega0 = std::sqrt(kKn / kReducedMass);
  // ~3000 steps per contact. The damping switches off at x = 0 within a step: halving or
  // doubling h moves the damped threshold by ~1e-4 relative, the reference's accuracy.
  const double h = 1e-3 / omega0;
  double x = 0, v = -v0;
  bool touched = false;
  for (long k = 0; k < 50'000'000; ++k) {
    auto a = [&](double xx, double vv) { return pair_force(xx, vv, alpha) / kReducedMass; };
    const double k1x = v, k1v = a(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = a(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = a(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = a(x + h * k3x, v + h * k3v);
    x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (x < 0) touched = true;
    if (x > kRupture) return true;
    if (touched && x > 0 && v <= 0) return false;
  }
  FAIL("RK4 reference did not settle");
  return false;
}

// Bisection for the speed where the outcome switches from sticking to separating.
template <class Outcome>
double threshold(Outcome separates, double lo, double hi, double rel) {
  REQUIRE(!separates(lo));
  REQUIRE(separates(hi));
  while (hi - lo > rel * lo) {
    const double mid = 0.5 * (lo + hi);
    (separates(mid) ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

// The same collision in granframe: the spheres start touching (gap 0) with the bridge, each at
// v0/2 towards the other.
bool dem_separates(double v0, double alpha, double dt) {
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: {rho}}}}}
particles:
  - add: {{position: [0, 0, 0], radius: {r}, velocity: [{u}, 0, 0]}}
  - add: {{position: [{x}, 0, 0], radius: {r}, velocity: [-{u}, 0, 0]}}
integrator: {{type: velocity_verlet, dt: {dt}}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
  - {{type: damping/normal_viscous, alpha_n: {alpha}}}
  - {{type: capillary/richefeu, kappa: {kappa}}}
liquid: {{type: liquid/homogeneous, bridge_volume: {vol}}}
run: {{time: 1}}
)", fmt::arg("rho", kDensity), fmt::arg("r", kRadius), fmt::arg("u", v0 / 2), fmt::arg("x", 2 * kRadius),
                                       fmt::arg("dt", dt), fmt::arg("kn", kKn), fmt::arg("alpha", alpha),
                                       fmt::arg("kappa", kKappa), fmt::arg("vol", kVolume));
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  const int slot = sim.pairs().find_state("bridge_volume");
  bool touched = false;
  for (long s = 0; s < 2'000'000; ++s) {
    sim.step();
    auto& p = sim.pairs();
    if (p.size() == 0 || p.state(slot)[0] == 0.0) return true;  // the bridge ruptured
    const double gap = p.gap[0];
    const double opening = sim.particles().velocity[1][0] - sim.particles().velocity[0][0];
    if (gap < 0) touched = true;
    if (touched && gap > 0 && opening <= 0) return false;
  }
  FAIL("DEM collision did not settle");
  return false;
}

}  // namespace

TEST_CASE("wet impact: the sticking speed matches a fine RK4 integration (undamped and damped)",
          "[laws][capillary][impact]") {
  const double omega0 = std::sqrt(kKn / kReducedMass);
  const double dt = 2e-3 / omega0;  // ~1600 steps per contact duration pi/omega0

  SECTION("alpha_n = 0: the threshold is the bridge's escape energy") {
    // Undamped, the overlap phase is conservative (spring + constant kappa R), so the pair leaves
    // contact at the approach speed v0 and must then climb the bridge's energy well:
    //   W = int_0^dmax kappa R exp(-x/lambda) dx = kappa R lambda (1 - exp(-dmax/lambda)),
    //   v* = sqrt(2 W / m_red).
    // Numbers: lambda = 4.025e-5 m, dmax = 1e-4 m, W = 7.43e-9 J, m_red = 7.07e-7 kg -> 0.145 m/s.
    const double W = kKappa * kRadius * kLambda * (1 - std::exp(-kRupture / kLambda));
    const double v_energy = std::sqrt(2 * W / kReducedMass);
    const double v_rk4 = threshold([](double v) { return rk4_separates(v, 0.0); }, 0.5 * v_energy, 2 * v_energy, 1e-5);
    CHECK(v_rk4 == Approx(v_energy).epsilon(1e-3));  // the reference agrees with the closed form
    INFO("v* energy " << v_energy << ", RK4 " << v_rk4);
    // The DEM threshold lies within 0.2 % of the reference: the pair sticks 0.2 % below it and
    // separates 0.2 % above. (Bisected once: DEM 0.144505 m/s, 1e-4 above the reference.)
    CHECK(!dem_separates(0.998 * v_rk4, 0.0, dt));
    CHECK(dem_separates(1.002 * v_rk4, 0.0, dt));
  }

  SECTION("alpha_n = 0.3: damping in overlap raises the sticking speed") {
    const double v_rk4 = threshold([](double v) { return rk4_separates(v, 0.3); }, 0.1, 2.0, 1e-5);
    INFO("v* RK4 " << v_rk4);
    // Undamped it is 0.145 m/s; with alpha_n = 0.3 the pair loses ~60 % of its speed in contact.
    CHECK(v_rk4 > 0.2);
    // Within 0.2 % again. (Bisected once: RK4 0.40512, DEM 0.40527 m/s, 4e-4 above: the
    // half-step velocity seen by the damping.)
    CHECK(!dem_separates(0.998 * v_rk4, 0.3, dt));
    CHECK(dem_separates(1.002 * v_rk4, 0.3, dt));
  }
}
