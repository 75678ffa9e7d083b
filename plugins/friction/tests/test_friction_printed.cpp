// friction/viscous_coulomb converges to the law as printed (paper eq. 8) whatever the time step
// and a sphere's number of contacts: steady sliding at F / sum(gamma_t) with 2, 4 and 8
// frictional contacts (planes, the wall table's path, and fixed spheres, the pair table's),
// the relaxation time mt / gamma_t of a pair, and Coulomb sliding once the load exceeds the cap.
// Single-contact tests cannot see a friction whose effective viscosity falls with the number
// of contacts; these compare with closed forms at the paper's dt = 1e-6 s, where
// gamma_t dt / mt is 5 for a 1 mm pair.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <string>

using namespace granframe;

namespace {

constexpr double kDensity = 2700, kKn = 1000, kMu = 0.4, kG = 9.81;

double sphere_mass(double radius) { return kDensity * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius; }

// A free sphere of `radius` at the origin held by `contacts` neighbours whose contact normals
// lie in the y-z plane at equal angles (so their forces and torques cancel by symmetry), each
// overlapping it by `overlap`; gravity along x pulls it through them. Neighbours are frictional
// planes (`spheres` false) or fixed spheres of `partner_fraction` times its radius (`spheres` true).
std::string squeezed_scene(int contacts, double radius, bool spheres, double overlap, double gamma_t, double dt,
                           const std::string& update, double partner_fraction = 0.3,
                           const std::string& integrator = "type: velocity_verlet") {
  std::string neighbours, boundaries;
  const double partner_radius = partner_fraction * radius;  // 8 partners around it do not touch each other
  for (int k = 0; k < contacts; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / contacts;
    const double ny = std::cos(angle), nz = std::sin(angle);
    if (spheres) {
      const double d = radius + partner_radius - overlap;
      neighbours += fmt::format("  - add: {{position: [0, {:.17g}, {:.17g}], radius: {}, fixed: true}}\n", d * ny,
                                d * nz, partner_radius);
    } else {
      const double d = radius - overlap;
      boundaries += fmt::format(
          "  - {{type: boundary/plane, point: [0, {:.17g}, {:.17g}], normal: [0, {:.17g}, {:.17g}], friction: {}}}\n",
          d * ny, d * nz, -ny, -nz, kMu);
    }
  }
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: {rho}}}}}
gravity: [{g}, 0, 0]
particles:
  - add: {{position: [0, 0, 0], radius: {r}}}
{neighbours}domain: {{box: [[-0.02, -0.02, -0.02], [0.02, 0.02, 0.02]]}}
{boundaries_key}{boundaries}integrator: {{{integrator}, dt: {dt}}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: friction/viscous_coulomb, gamma_t: {gt}, mu: {mu}, viscous_update: {upd}}}
run: {{time: 1}}
)",
                     fmt::arg("rho", kDensity), fmt::arg("g", kG), fmt::arg("r", radius),
                     fmt::arg("neighbours", neighbours), fmt::arg("boundaries_key", spheres ? "" : "boundaries:\n"),
                     fmt::arg("boundaries", boundaries), fmt::arg("integrator", integrator), fmt::arg("dt", dt),
                     fmt::arg("kn", kKn), fmt::arg("gt", gamma_t), fmt::arg("mu", kMu), fmt::arg("upd", update));
}

struct Slide {
  double speed;   // the free sphere's velocity along x at the end
  double spread;  // largest |v - speed| over the last quarter of the run, relative to speed
  double spin;    // its largest |omega| R over the run, relative to the final speed
};

Slide slide(const std::string& yaml, double radius, int steps, bool force = false) {
  RunOptions options;
  options.force = force;
  auto t = testing::make_sim(yaml, {}, options);
  auto& sim = **t;
  const auto& p = sim.particles();
  // The free sphere is the one added first; sort order may move it.
  Index free = 0;
  for (Index i = 0; i < static_cast<Index>(p.size()); ++i)
    if (!p.is_fixed(i)) free = i;
  double lo = 1e300, hi = -1e300, spin = 0;
  for (int s = 0; s < steps; ++s) {
    sim.step();
    REQUIRE(p.velocity[free].allFinite());
    spin = std::max(spin, p.angular_velocity[free].norm() * radius);
    if (s >= steps * 3 / 4) {
      lo = std::min(lo, p.velocity[free][0]);
      hi = std::max(hi, p.velocity[free][0]);
    }
  }
  const double v = p.velocity[free][0];
  return {v, std::max(hi - v, v - lo) / std::abs(v), spin / std::abs(v)};
}

}  // namespace

TEST_CASE("steady sliding through 2, 4 and 8 frictional contacts is F / sum(gamma_t) at the paper's dt",
          "[laws][friction][printed]") {
  // Each contact's force is gamma_t vt at steady sliding (the Coulomb cap mu kn overlap =
  // 4e-4 N is far above it), so m g = contacts gamma_t v. The translational relaxation time
  // m / (contacts gamma_t) is 0.2e-6 to 1.4e-6 s for a 1 mm sphere, up to 5.7e-6 s for 2 mm:
  // 2000 steps of 1e-6 s are hundreds of them. Not many more: a sphere leaving a ring of fixed
  // spheres along x is pushed on by their repulsion, which tilts as it goes (+3 % of the
  // friction after 20 000 steps for the 1 mm sphere, +0.3 % after 2000).
  const int steps = 2000;
  for (const bool spheres : {false, true})
    for (const double radius : {0.0005, 0.001})
      for (const int contacts : {2, 4, 8}) {
        const double m = sphere_mass(radius), expected = m * kG / (contacts * 1.0);
        const Slide s = slide(squeezed_scene(contacts, radius, spheres, 1e-6, 1.0, 1e-6, "relaxed"), radius, steps);
        INFO((spheres ? "fixed spheres" : "planes") << ", d = " << 2e3 * radius << " mm, " << contacts
                                                    << " contacts: v = " << s.speed << ", m g / (n gamma_t) = "
                                                    << expected << ", spread " << s.spread << ", spin " << s.spin);
        CHECK(s.speed == Approx(expected).epsilon(0.01));
        CHECK(s.spread < 1e-3);  // steady: no oscillation left (the ring's push drifts it by 1e-4)
        CHECK(s.spin < 1e-6);    // the symmetric contacts' torques cancel
      }
}

TEST_CASE("the printed arithmetic (explicit) reaches the same steady sliding where it is stable",
          "[laws][friction][printed]") {
  // Cross-check of the closed form on the peer's arithmetic: at dt = 2e-8 s explicit is stable
  // for a 1 mm sphere with 8 contacts (gamma_t dt sum(1/m + R^2/I) / 1 = 0.8 < 2).
  const double radius = 0.0005, m = sphere_mass(radius);
  for (const int contacts : {2, 8}) {
    const Slide s = slide(squeezed_scene(contacts, radius, false, 1e-6, 1.0, 2e-8, "explicit"), radius, 5000, true);
    INFO(contacts << " contacts: v = " << s.speed);
    CHECK(s.speed == Approx(m * kG / contacts).epsilon(0.01));
  }
}

TEST_CASE("past the Coulomb cap the sphere slides with the printed dynamic friction", "[laws][friction][printed]") {
  // Overlap 2e-9 m: mu kn overlap = 8e-7 N per contact, below m g / 4 = 3.5e-6 N for a 1 mm
  // sphere with 4 contacts, so every contact sits on the cap and the sphere accelerates at
  // g - 4 mu kn overlap / m, exactly the printed sliding law (the normal force is elastic:
  // the overlap does not change as the sphere slides along x).
  const double radius = 0.0005, m = sphere_mass(radius), overlap = 2e-9;
  for (const std::string update : {"relaxed", "explicit"}) {
    auto t = testing::make_sim(squeezed_scene(4, radius, false, overlap, 1.0, 1e-6, update), {},
                               RunOptions{.force = true});
    auto& sim = **t;
    for (int s = 0; s < 2000; ++s) sim.step();
    const double v1 = sim.particles().velocity[0][0], t1 = sim.context().time;
    for (int s = 0; s < 2000; ++s) sim.step();
    const double v2 = sim.particles().velocity[0][0], t2 = sim.context().time;
    const double expected = kG - 4 * kMu * kKn * overlap / m;
    INFO(update << ": acceleration " << (v2 - v1) / (t2 - t1) << ", printed " << expected);
    CHECK((v2 - v1) / (t2 - t1) == Approx(expected).epsilon(1e-3));
    // Each contact's force magnitude is the cap, mu fn.
    const auto& w = sim.wall_contacts();
    REQUIRE(w.size() == 4);
    for (std::size_t c = 0; c < w.size(); ++c)
      CHECK(w.ft[c].norm() == Approx(kMu * w.fn_contact[c]).epsilon(1e-9));
  }
}

namespace {

// Two 1 mm spheres pressed together along z between two frictionless planes (one frictional
// contact each), sliding past each other along x at relative speed u without spin. The sliding
// velocity at the contact point decays as exp(-t gamma_t / mt), mt = [3.5 (1/m1 + 1/m2)]^-1.
std::vector<double> relax_pair(double gamma_t, double dt, int steps, const std::string& integrator = "type: velocity_verlet") {
  const double r = 0.0005, overlap = 1e-6, u = 1e-4;  // gamma_t u <= 1e-4 N, below mu kn overlap
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: {rho}}}}}
particles:
  - add: {{position: [0, 0, {z1:.17g}], radius: {r}, velocity: [{hu}, 0, 0]}}
  - add: {{position: [0, 0, {z2:.17g}], radius: {r}, velocity: [-{hu}, 0, 0]}}
domain: {{box: [[-0.01, -0.01, -0.01], [0.01, 0.01, 0.01]]}}
boundaries:
  - {{type: boundary/plane, point: [0, 0, {zb:.17g}], normal: [0, 0, 1], friction: 0}}
  - {{type: boundary/plane, point: [0, 0, {zt:.17g}], normal: [0, 0, -1], friction: 0}}
integrator: {{{integrator}, dt: {dt}}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: friction/viscous_coulomb, gamma_t: {gt}, mu: {mu}}}
run: {{time: 1}}
)",
                                       fmt::arg("rho", kDensity), fmt::arg("r", r), fmt::arg("hu", u / 2),
                                       fmt::arg("z1", -(r - overlap / 2)), fmt::arg("z2", r - overlap / 2),
                                       fmt::arg("zb", -(2 * r - 1.5 * overlap)), fmt::arg("zt", 2 * r - 1.5 * overlap),
                                       fmt::arg("integrator", integrator), fmt::arg("dt", dt), fmt::arg("kn", kKn),
                                       fmt::arg("gt", gamma_t), fmt::arg("mu", kMu));
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  const auto& p = sim.particles();
  // Sphere 0 below (z < 0), 1 above: the contact point's velocity on each, along x.
  auto sliding = [&] {
    const Index lo = p.position[0][2] < p.position[1][2] ? 0 : 1, hi = 1 - lo;
    return (p.velocity[hi][0] - r * p.angular_velocity[hi][1]) - (p.velocity[lo][0] + r * p.angular_velocity[lo][1]);
  };
  std::vector<double> out{sliding()};
  for (int s = 0; s < steps; ++s) {
    sim.step();
    out.push_back(sliding());
  }
  return out;
}

// The time constant fitted to ln|v| over v[first..] while |v| > floor |v[0]|, and whether |v|
// decreased without reversal over those steps. Below the floor the pair's slow roll apart along
// x (their centres' line tilts, the normal force gets a component along x) shows: it settles
// to a sliding of ~1e-3 of the start.
struct Fit {
  double time_constant;
  bool monotone;
  int points;
};

Fit fit_decay(const std::vector<double>& v, double dt, std::size_t first, double floor) {
  double sum_t = 0, sum_y = 0, sum_tt = 0, sum_ty = 0;
  int n = 0;
  bool monotone = true;
  for (std::size_t k = 1; k < v.size() && std::abs(v[k]) > floor * std::abs(v[0]); ++k) {
    monotone = monotone && v[k] * v[0] > 0 && std::abs(v[k]) <= std::abs(v[k - 1]);
    if (k < first) continue;
    const double t = k * dt, y = std::log(std::abs(v[k]));
    sum_t += t;
    sum_y += y;
    sum_tt += t * t;
    sum_ty += t * y;
    ++n;
  }
  const double slope = (n * sum_ty - sum_t * sum_y) / (n * sum_tt - sum_t * sum_t);
  return {-1.0 / slope, monotone, n};
}

}  // namespace

TEST_CASE("a sliding pair relaxes over mt / gamma_t when dt resolves it, and without reversal when it does not",
          "[laws][friction][printed]") {
  const double m = sphere_mass(0.0005), mt = 1.0 / (3.5 * (2.0 / m));
  SECTION("dt = mt / (100 gamma_t): the time constant within 2 %") {
    // Each step divides the sliding by 1 + gamma_t dt / mt (implicit): 0.5 % slower than
    // exp(-dt gamma_t / mt). Fitted over 2.3 time constants (down to 10 % of the start).
    const double gamma_t = 0.01, tau = mt / gamma_t;  // 2.0e-5 s
    const Fit f = fit_decay(relax_pair(gamma_t, tau / 100, 300), tau / 100, 2, 0.1);
    INFO("fitted " << f.time_constant << " s over " << f.points << " steps, mt/gamma_t " << tau << " s");
    REQUIRE(f.points > 200);
    CHECK(f.time_constant == Approx(tau).epsilon(0.02));
    CHECK(f.monotone);
  }
  SECTION("the paper's gamma_t dt / mt = 5: the sliding decays monotonically, 1 / (1 + 5) a step") {
    const double gamma_t = 1.0, tau = mt / gamma_t;
    REQUIRE(1e-6 / tau > 4.5);
    const std::vector<double> v = relax_pair(gamma_t, 1e-6, 10);
    const Fit f = fit_decay(v, 1e-6, 1, 0.01);
    CHECK(f.monotone);
    // Past the start's half kick; the explicit update would multiply it by 1 - 5 = -4 a step.
    INFO("steps: " << v[0] << " " << v[1] << " " << v[2] << " " << v[3]);
    CHECK(v[2] / v[1] == Approx(1.0 / (1.0 + 1e-6 / tau)).epsilon(0.02));
  }
}
