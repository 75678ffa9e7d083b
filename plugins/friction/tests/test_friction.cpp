// friction/viscous_coulomb: a sphere sliding on a plane ends rolling at 5/7 of its speed; the
// paper's gamma_t = 1 N s/m with dt = 1e-6 s makes a naive explicit update chatter, the default
// relaxed update does not; the mobilisation column and the stack order are checked. Multi-contact
// closed forms: test_friction_printed.cpp.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <numbers>

using namespace granframe;

namespace {

constexpr double kRadius = 0.0005, kDensity = 2700, kKn = 1000, kMu = 0.4, kG = 9.81, kV0 = 0.1;
const double kMass = kDensity * 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius;

// One 1 mm glass sphere resting on a frictional plane z = 0 under gravity (settled overlap
// m g / kn), launched along x at v0 without spin.
std::unique_ptr<testing::TestSim> sliding_sphere(const std::string& update, double plane_friction = kMu) {
  const double z = kRadius - kMass * kG / kKn;
  return testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: {rho}}}}}
gravity: [0, 0, -{g}]
particles:
  - add: {{position: [0, 0, {z}], radius: {r}, velocity: [{v0}, 0, 0]}}
domain: {{box: [[-0.01, -0.01, -0.001], [0.01, 0.01, 0.01]]}}
boundaries:
  - {{type: boundary/plane, point: [0, 0, 0], normal: [0, 0, 1], friction: {pf}}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
  - {{type: damping/normal_viscous, alpha_n: 0.3}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: {mu}, viscous_update: {upd}}}
run: {{time: 1}}
)", fmt::arg("rho", kDensity), fmt::arg("g", kG), fmt::arg("z", fmt::format("{:.17g}", z)), fmt::arg("r", kRadius),
                                       fmt::arg("v0", kV0), fmt::arg("pf", plane_friction), fmt::arg("kn", kKn),
                                       fmt::arg("mu", kMu), fmt::arg("upd", update)));
}

}  // namespace

TEST_CASE("a sphere sliding on a plane rolls without slipping at 5/7 of its initial speed", "[laws][friction]") {
  // Coulomb stage (the viscous branch gamma_t |vt| = 0.1 N dwarfs mu m g = 5.5e-5 N): the
  // friction mu m g decelerates the centre, v = v0 - mu g t, and spins the sphere up,
  // omega R = (mu m g R) R / I t = 5/2 mu g t (I = 2/5 m R^2). Sliding stops when v = omega R:
  //   t* = v0 / (7/2 mu g) = 7.28 ms, v* = v0 (1 - 2/7) = 5/7 v0 = 0.0714 m/s.
  auto t = sliding_sphere("relaxed");
  auto& sim = **t;
  const double t_star = kV0 / (3.5 * kMu * kG);
  const int half = static_cast<int>(0.5 * t_star / 1e-6);
  for (int s = 0; s < half; ++s) sim.step();
  const double tc = sim.context().time;
  // Mid-slide the deceleration is Coulomb's (1 % of the speed drop: gravity settles the contact).
  CHECK(kV0 - sim.particles().velocity[0][0] == Approx(kMu * kG * tc).epsilon(0.01));
  CHECK(sim.particles().angular_velocity[0][1] * kRadius == Approx(2.5 * kMu * kG * tc).epsilon(0.01));
  for (int s = 0; s < 2 * half; ++s) sim.step();  // well past t*
  const double v = sim.particles().velocity[0][0];
  const double omega_r = sim.particles().angular_velocity[0][1] * kRadius;
  CHECK(v == Approx(5.0 / 7.0 * kV0).epsilon(0.005));
  CHECK(omega_r == Approx(v).epsilon(1e-4));  // rolling without slipping
  CHECK(std::abs(sim.particles().angular_velocity[0][0]) < 1e-9);
}

TEST_CASE("on a frictionless plane the sphere keeps sliding without spin", "[laws][friction]") {
  auto t = sliding_sphere("relaxed", 0.0);
  auto& sim = **t;
  for (int s = 0; s < 5000; ++s) sim.step();
  CHECK(sim.particles().velocity[0][0] == Approx(kV0).epsilon(1e-12));
  CHECK(sim.particles().angular_velocity[0].norm() == 0.0);
}

namespace {

struct Chatter {
  double flip_fraction;     // steps whose tangential force reverses with a magnitude > mu fn / 2
  double mean_saturation;   // mean |ft| / (mu fn)
  double max_mobilisation;  // friction_mobilisation column, largest value seen
};

// Rolling after the slide (t > t*): the sliding velocity should be ~0 and the force with it.
Chatter measure_rolling(const std::string& update) {
  auto t = sliding_sphere(update);
  auto& sim = **t;
  for (int s = 0; s < 10000; ++s) sim.step();
  auto& w = sim.wall_contacts();
  REQUIRE(w.size() == 1);
  const int mob = w.find_state("friction_mobilisation");
  REQUIRE(mob >= 0);
  Chatter c{0, 0, 0};
  double previous = 0;
  const int n = 2000;
  for (int s = 0; s < n; ++s) {
    sim.step();
    const double ft = w.ft[0][0], limit = kMu * w.fn_contact[0];
    if (previous * ft < 0 && std::abs(ft) > 0.5 * limit) c.flip_fraction += 1.0 / n;
    c.mean_saturation += std::abs(ft) / limit / n;
    c.max_mobilisation = std::max(c.max_mobilisation, w.state(mob)[0]);
    previous = ft;
  }
  return c;
}

}  // namespace

TEST_CASE("the paper's gamma_t dt / mt = 2.5 makes explicit friction chatter; the relaxed update does not",
          "[laws][friction][chatter]") {
  // For a 1 mm sphere on a plane mt = m / 3.5 = 4.0e-7 kg, so gamma_t dt / mt = 2.47 > 2: each
  // explicit step turns the sliding velocity u into (1 - 2.47) u, the force flips sign every step
  // and grows until the Coulomb cap holds it: |ft| = mu fn, alternating.
  const Chatter naive = measure_rolling("explicit");
  const Chatter relaxed = measure_rolling("relaxed");
  INFO("explicit: flips " << naive.flip_fraction << ", |ft|/(mu fn) " << naive.mean_saturation);
  INFO("relaxed: flips " << relaxed.flip_fraction << ", |ft|/(mu fn) " << relaxed.mean_saturation);
  CHECK(naive.flip_fraction > 0.9);
  CHECK(naive.mean_saturation > 0.9);
  CHECK(naive.max_mobilisation > 1.0);  // never inside the Coulomb cone: equilibrium unreachable
  CHECK(relaxed.flip_fraction == 0.0);
  CHECK(relaxed.mean_saturation < 1e-3);
  CHECK(relaxed.max_mobilisation < 1.0);
}

TEST_CASE("the friction time-step bound is a stability limit only for the explicit update", "[laws][friction]") {
  for (const std::string update : {"explicit", "relaxed"}) {
    auto t = sliding_sphere(update);
    bool found = false;
    for (const auto& b : (*t)->timestep_bounds()) {
      if (b.source != "friction/viscous_coulomb") continue;
      found = true;
      // 2 mt / gamma_t with mt = m / 3.5 (one sphere, its partner the fixed plane).
      CHECK(b.dt_max == Approx(2 * kMass / 3.5 / 1.0).epsilon(1e-12));
      CHECK(b.stability == (update == "explicit"));
    }
    CHECK(found);
  }
}

TEST_CASE("friction acts on i along the sliding of j relative to i, torques on both spheres", "[laws][friction]") {
  // Sphere 1 (fixed) moves along +y past sphere 0 while pressed into it: friction on 0 must drag
  // it along +y; applied on 0's +x side that spins 0 about +z. Sphere 1 gets -ft on its -x side:
  // (-x) x (-y) = +z, the same sense (the surfaces roll on each other like gears).
  auto t = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.00099, 0, 0], radius: 0.0005, velocity: [0, 0.01, 0], fixed: true}
integrator: {type: velocity_verlet, dt: 1.0e-7}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
run: {steps: 1}
)");
  auto& sim = **t;
  sim.step();
  const auto& ft = sim.pairs().ft[0];
  // Overlap 1e-5 m: fn = 0.01 N, the Coulomb cap 4 mN is below both the viscous force (10 mN)
  // and the one-step limit, so |ft| = mu fn exactly.
  CHECK(ft[1] == Approx(kMu * sim.pairs().fn_contact[0]).epsilon(1e-12));
  CHECK(std::abs(ft[0]) < 2e-6 * ft[1]);  // ft is normal to n, tilted 1e-6 rad by the 1e-9 m step of sphere 1
  // Torques: ft times the branch length R + gap/2 = 0.5 mm - 5 um, both about +z.
  CHECK(sim.particles().torque[0][2] == Approx(ft[1] * (0.0005 - 0.5e-5)).epsilon(1e-6));
  CHECK(sim.particles().torque[1][2] == Approx(ft[1] * (0.0005 - 0.5e-5)).epsilon(1e-6));
}

TEST_CASE("friction must follow the elastic and damping laws in the stack", "[laws][friction][errors]") {
  auto message = [](const std::string& stack) -> std::string {
    try {
      testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-7}
run: {steps: 1}
interactions:
)" + stack);
    } catch (const UsageError& e) {
      return e.what();
    }
    return "";
  };
  CHECK_THAT(message("  - {type: friction/viscous_coulomb, gamma_t: 1, mu: 0.4}\n  - {type: elastic/linear, kn: 1000}\n"),
             Catch::Contains("list elastic/linear before"));
  CHECK_THAT(message("  - {type: elastic/linear, kn: 1000}\n  - {type: friction/viscous_coulomb, gamma_t: 1, mu: 0.4}\n"
                     "  - {type: damping/normal_viscous, alpha_n: 0.3}\n"),
             Catch::Contains("list damping/normal_viscous before"));
  CHECK_THAT(message("  - {type: friction/viscous_coulomb, gamma_t: 1, mu: 0.4}\n"), Catch::Contains("needs an elastic law"));
  CHECK(message("  - {type: elastic/linear, kn: 1000}\n  - {type: damping/normal_viscous, alpha_n: 0.3}\n"
                "  - {type: friction/viscous_coulomb, gamma_t: 1, mu: 0.4}\n") == "");
}
