// boundary/wall_box and boundary/plane: servo statics against a lattice solved by hand, imposed
// wall speeds, a stage's `set:` keeping the walls in place, and a bounce off a plane under gravity.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <numbers>

using namespace granframe;

namespace {

// Wall stress computed here from the kernel's wall forces and the walls' own positions, so that
// the plugin's area and sign conventions are checked, not reused.
struct BoxState {
  Vec3 lo, hi;
  double stress[6];
  double mean_stress() const {
    double s = 0;
    for (double v : stress) s += v / 6;
    return s;
  }
  double volume() const { return (hi - lo).prod(); }
};

BoxState box_state(Simulation& sim) {
  const auto& w = sim.domain().walls;
  REQUIRE(w.size() >= 6);
  BoxState b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = w[2 * a].point[a];
    b.hi[a] = w[2 * a + 1].point[a];
  }
  const Vec3 L = b.hi - b.lo;
  for (int k = 0; k < 6; ++k) {
    const int a = k / 2;
    const double area = L[(a + 1) % 3] * L[(a + 2) % 3];
    // Particles push the walls outward, against the inward normal: compression is positive.
    b.stress[k] = -w[k].force.dot(w[k].normal) / area;
  }
  return b;
}

// n x n x n touching spheres of diameter d on a simple cubic lattice, filling [0, n d]^3 exactly.
std::string lattice_in_box(int n, double d, const std::string& boundary, const std::string& stages) {
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - {{generate: lattice, diameter: {d}, spacing: {d}, material: glass,
      region: {{box: [[0, 0, 0], [{size_region}, {size_region}, {size_region}]]}}}}
domain: {{box: [[0, 0, 0], [{size}, {size}, {size}]]}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
boundaries:
  - {boundary}
stages:
{stages}
)", fmt::arg("d", d), fmt::arg("size", n * d), fmt::arg("size_region", n * d + 0.5 * d), fmt::arg("boundary", boundary),
                     fmt::arg("stages", stages));
}

// Box length of the compressed lattice, solved independently of the code: each of the n^2
// chains along an axis carries the same force F = p L^2 / n^2 through n - 1 particle contacts
// and 2 wall contacts of stiffness kn, so L = n d - (n + 1) F / kn, a quadratic in L.
double lattice_box_length(int n, double d, double p, double kn) {
  const double a = (n + 1) * p / (n * n * kn);  // a L^2 + L - n d = 0
  return (-1 + std::sqrt(1 + 4 * a * n * d)) / (2 * a);
}

}  // namespace

TEST_CASE("wall_box servo compresses a cubic lattice to the box length that balances the target pressure",
          "[walls][servo]") {
  const int n = 4;
  const double d = 1e-3, kn = 1000;
  auto t = testing::make_sim(lattice_in_box(n, d, "{type: boundary/wall_box, pressure: 100}",
                                            "  - {name: press, until: {time: 0.03}}"));
  auto& sim = **t;
  REQUIRE(sim.particles().size() == 64);
  REQUIRE(sim.run_stages() == 0);
  const BoxState b = box_state(sim);
  const double L = lattice_box_length(n, d, 100, kn);
  INFO("expected L = " << L << " m, compression " << n * d - L << " m");
  for (int a = 0; a < 3; ++a) {
    // The compression is 5e-7 m; 0.5 % of it is 2.5e-9 m.
    CHECK(b.hi[a] - b.lo[a] == Approx(L).margin(0.005 * (n * d - L)));
  }
  for (int k = 0; k < 6; ++k) CHECK(b.stress[k] == Approx(100).epsilon(1e-3));
  CHECK(b.mean_stress() == Approx(100).epsilon(1e-4));
}

TEST_CASE("a stage's set: of the wall pressure keeps the walls in place and moves them to the new balance",
          "[walls][servo]") {
  const int n = 4;
  const double d = 1e-3, kn = 1000;
  auto t = testing::make_sim(lattice_in_box(n, d, "{type: boundary/wall_box, pressure: 100}",
                                            "  - {name: low, until: {time: 0.03}}\n"
                                            "  - {name: high, set: {boundaries.0.pressure: 400}, until: {time: 0.03}}"));
  auto& sim = **t;
  std::vector<Vec3> lo_at_end, lo_at_start;
  sim.context().events.subscribe("stage_end", [&](const Event&) { lo_at_end.push_back(box_state(sim).lo); });
  sim.context().events.subscribe("stage_start", [&](const Event&) { lo_at_start.push_back(box_state(sim).lo); });
  REQUIRE(sim.run_stages() == 0);
  REQUIRE(lo_at_end.size() == 2);
  REQUIRE(lo_at_start.size() == 2);
  // Reconfiguring must not put the walls back where they started.
  CHECK((lo_at_start[1] - lo_at_end[0]).norm() == 0.0);
  CHECK(lo_at_end[0][0] > 1e-8);
  const BoxState b = box_state(sim);
  const double L = lattice_box_length(n, d, 400, kn);
  CHECK(b.hi[0] - b.lo[0] == Approx(L).margin(0.005 * (n * d - L)));
  CHECK(b.mean_stress() == Approx(400).epsilon(1e-4));
}

TEST_CASE("wall_box velocity mode moves each wall at the imposed speed, fixed walls stay", "[walls][velocity]") {
  // One sphere in the middle of a 10 mm box: no wall ever touches it, so the motion is kinematic.
  const std::string yaml = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0.005, 0.005, 0.005], radius: 0.0005, material: glass}
domain: {box: [[0, 0, 0], [0.01, 0.01, 0.01]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
boundaries:
  - {type: boundary/wall_box, modes: [velocity, velocity, velocity, velocity, fixed, velocity], speed: 0.02}
run: {steps: 50000}
)";
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  REQUIRE(sim.run_stages() == 0);
  const double moved = 0.02 * 50000 * 1e-6;  // 1 mm inward
  const BoxState b = box_state(sim);
  CHECK(b.lo[0] == Approx(moved).epsilon(1e-9));
  CHECK(b.hi[0] == Approx(0.01 - moved).epsilon(1e-9));
  CHECK(b.lo[1] == Approx(moved).epsilon(1e-9));
  CHECK(b.hi[1] == Approx(0.01 - moved).epsilon(1e-9));
  CHECK(b.lo[2] == 0.0);  // fixed
  CHECK(b.hi[2] == Approx(0.01 - moved).epsilon(1e-9));
  const auto& w = sim.domain().walls;
  CHECK(w[0].velocity[0] == Approx(0.02));
  CHECK(w[1].velocity[0] == Approx(-0.02));
  CHECK(w[4].velocity.norm() == 0.0);
  // The walls' area follows the others: the xmin wall spans y and z.
  CHECK(w[0].area == Approx((0.01 - 2 * moved) * (0.01 - moved)).epsilon(1e-9));
  CHECK(b.volume() == Approx((0.01 - 2 * moved) * (0.01 - 2 * moved) * (0.01 - moved)).epsilon(1e-9));
}

TEST_CASE("wall_box rejects a periodic domain and a bad modes list", "[walls][errors]") {
  const std::string base = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0.005, 0.005, 0.005], radius: 0.0005, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
run: {steps: 1}
)";
  CHECK_THROWS_AS(testing::make_sim(base + "domain: {box: [[0, 0, 0], [0.01, 0.01, 0.01]], periodic: [true, false, false]}\n"
                                           "boundaries: [{type: boundary/wall_box}]\n"),
                  UsageError);
  const auto errors = testing::scene_errors(base + "boundaries: [{type: boundary/wall_box, modes: [servo, fixed]}]\n");
  REQUIRE(errors.size() == 1);
  CHECK_THAT(errors[0], Catch::Contains("modes needs 6 entries"));
}

namespace {

// A sphere dropped from rest at gap h onto a plane, with gravity g during the contact too. With
// overlap x, m x'' = m g - k x - c x', c = 2 alpha sqrt(m k) (the wall's reduced mass is m).
// y = x - m g / k obeys the free damped oscillator with y(0) = -m g / k, y'(0) = v0 = sqrt(2 g h):
// y = e^{-a w0 t} (A cos wd t + B sin wd t), A = y(0), B = (v0 + a w0 A) / wd. The sphere leaves
// when x returns to 0; the rebound speed is -x' there, and the apex gap is v_out^2 / (2 g).
double analytic_rebound_speed(double m, double k, double alpha, double g, double h) {
  const double w0 = std::sqrt(k / m), wd = w0 * std::sqrt(1 - alpha * alpha);
  const double xe = m * g / k, v0 = std::sqrt(2 * g * h);
  const double A = -xe, B = (v0 + alpha * w0 * A) / wd;
  auto x = [&](double t) { return xe + std::exp(-alpha * w0 * t) * (A * std::cos(wd * t) + B * std::sin(wd * t)); };
  auto xdot = [&](double t) {
    return std::exp(-alpha * w0 * t) *
           ((-alpha * w0 * A + wd * B) * std::cos(wd * t) + (-alpha * w0 * B - wd * A) * std::sin(wd * t));
  };
  // First return of x to zero: scan, then bisect.
  const double step = std::numbers::pi / wd / 1e4;
  double t0 = step;
  while (x(t0 + step) > 0) t0 += step;
  double lo = t0, hi = t0 + step;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (x(mid) > 0 ? lo : hi) = mid;
  }
  return -xdot(0.5 * (lo + hi));
}

// The drop is started 1 um above the plane with the speed of a fall from h, so that only the
// contact is simulated. Outside the contact the motion is ballistic, so v^2 + 2 g gap is the
// squared contact exit speed at any step after the sphere has left.
double measured_restitution(double alpha, double dt) {
  const double R = 0.0005, h = 0.0005, g = 9.81, gap0 = 1e-6;
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
gravity: [0, 0, -{g}]
particles:
  - add: {{position: [0, 0, {z}], radius: {R}, velocity: [0, 0, -{v}], material: glass}}
integrator: {{type: velocity_verlet, dt: {dt}}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: {alpha}}}
boundaries:
  - {{type: boundary/plane, point: [0, 0, 0], normal: [0, 0, 2]}}
run: {{time: 1}}
)", fmt::arg("g", g), fmt::arg("z", R + gap0), fmt::arg("R", R), fmt::arg("v", std::sqrt(2 * g * (h - gap0))),
                                       fmt::arg("dt", dt), fmt::arg("alpha", alpha));
  auto t = testing::make_sim(yaml);
  auto& sim = **t;
  auto& p = sim.particles();
  bool touched = false;
  for (int s = 0; s < 1000000; ++s) {
    sim.step();
    const bool touching = sim.wall_contacts().size() && sim.wall_contacts().active[0];
    if (touching) touched = true;
    if (touched && !touching) {
      const double gap = p.position[0][2] - R, vz = p.velocity[0][2];
      REQUIRE(vz > 0);
      return std::sqrt(vz * vz + 2 * g * gap) / std::sqrt(2 * g * h);
    }
  }
  FAIL("the sphere never left the plane");
  return 0;
}

}  // namespace

TEST_CASE("a sphere dropped on a plane rebounds with the spring-dashpot restitution (wall reduced mass = m)",
          "[walls][plane]") {
  const double m = 2700 * 4.0 / 3.0 * std::numbers::pi * std::pow(0.0005, 3), g = 9.81, h = 0.0005;
  const double v0 = std::sqrt(2 * g * h);
  for (double alpha : {0.3, 0.8}) {
    const double expected = analytic_rebound_speed(m, 1000, alpha, g, h) / v0;
    // Without gravity in the contact: exp(-pi a / sqrt(1 - a^2)); gravity matters at a = 0.8,
    // where the rebound speed (1.5 mm/s) is comparable to g times the contact duration.
    INFO("alpha_n = " << alpha << ", analytic e = " << expected << " (no-gravity formula "
                      << std::exp(-std::numbers::pi * alpha / std::sqrt(1 - alpha * alpha)) << ")");
    // dt = contact duration / 15000: the first-order error of the half-step velocity seen by the
    // damping is then 0.2 % of e at alpha_n = 0.8 (measured: 6.4 % at 3e-7 s, 2.2 % at 1e-7 s).
    const double e = measured_restitution(alpha, 1e-8);
    CHECK(e == Approx(expected).epsilon(alpha < 0.5 ? 1e-3 : 5e-3));
  }
}

namespace {

// 64 spheres in a gas pressed by the servo: mid-compaction the walls are moving with contacts
// coming and going, so any servo state a checkpoint forgot shows in the walls' positions.
const char* kServoGas = R"(
granframe: 1
seed: 3
materials: {glass: {density: 2700}}
particles:
  - {generate: random, count: 64, diameters: [1.0e-3], material: glass,
     region: {box: [[0, 0, 0], [0.007, 0.007, 0.007]]}}
domain: {box: [[0, 0, 0], [0.007, 0.007, 0.007]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
boundaries:
  - {type: boundary/wall_box, pressure: 100}
stages:
  - {name: press, until: {steps: 30000}}
)";

struct ServoRun {
  int status;
  std::int64_t step;
  std::vector<double> walls;  // per wall: position and velocity along its normal
};

ServoRun servo_run(const std::filesystem::path& dir, std::int64_t stop_at, const std::string& resume) {
  RunOptions o;
  o.output_dir = dir.string();
  o.stop_at_step = stop_at;
  o.resume = resume;
  auto t = testing::make_sim(kServoGas, {}, o);
  ServoRun r{(*t)->run(), (*t)->context().step, {}};
  for (auto& w : (*t)->domain().walls) {
    r.walls.push_back(w.point.dot(w.normal));
    r.walls.push_back(w.velocity.dot(w.normal));
  }
  return r;
}

}  // namespace

TEST_CASE("a servo compaction stopped and resumed from its checkpoint ends with the same walls", "[walls][servo][checkpoint]") {
  namespace fs = std::filesystem;
  const fs::path a = fs::temp_directory_path() / "granframe_walls_ckpt_a", b = fs::temp_directory_path() / "granframe_walls_ckpt_b";
  fs::remove_all(a);
  fs::remove_all(b);
  const auto reference = servo_run(a, -1, "");
  REQUIRE(reference.status == kExitOk);
  REQUIRE(reference.step == 30000);
  // Walls in motion, several of them touching the packing; the run must really stop there.
  const auto stopped = servo_run(b, 12000, "");
  REQUIRE(stopped.status == kExitInterrupted);
  REQUIRE(stopped.step == 12000);
  REQUIRE(fs::exists(b / "checkpoint.h5"));
  CHECK(stopped.walls != reference.walls);  // mid-compaction, not at its end
  const auto resumed = servo_run(b, -1, (b / "checkpoint.h5").string());
  CHECK(resumed.status == kExitOk);
  CHECK(resumed.step == reference.step);
  REQUIRE(resumed.walls.size() == 12);
  // Bit for bit on one thread: the contact counts that set the servo's damping are saved too.
  for (std::size_t k = 0; k < reference.walls.size(); ++k) CHECK(resumed.walls[k] == reference.walls[k]);
  fs::remove_all(a);
  fs::remove_all(b);
}
