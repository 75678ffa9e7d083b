// The analysis observers on hand-built packings with chosen forces: every expected value below is
// computed here from the definitions (paper Secs. 3-6, physics.md "Stress and statistics"),
// independently of the plugin's code, and the identities hold to round-off.
#include "test_analysis_support.hpp"

#include <cmath>
#include <numbers>

using namespace granframe;
using testing::CaptureOutput;
using testing::HandContact;
using testing::HandParticle;

namespace {

constexpr double kPi = std::numbers::pi;
double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

const char* kAllObservers = R"(  - {type: bonds}
  - {type: force_pdf, f0: 0.1}
  - {type: connectivity}
  - {type: particle_stress}
  - {type: particle_stress, name: stress_rw, contact_point: radius_weighted}
  - {type: particle_stress, name: stress_free, measurement_box: particles}
  - {type: pressure_pdf, f0: 0.1}
  - {type: partial_pressure, kappa: 0.4}
  - {type: phases}
  - {type: slice, axis: z, position: 0, thickness: 0.001}
)";

// The octahedral cage: a centre sphere (R0) bonded to six spheres on the axes. Along x and y the
// bonds are overlaps carrying compressive forces (+x one also a tangential force on the centre
// along y); along z they are capillary bridges across a gap carrying tensile forces. Opposite
// forces are equal, so the centre is in equilibrium.
struct Cage {
  double R0 = 1.0e-3;
  struct Arm {
    Vec3 n;
    double radius, gap, fn_contact, fn_cohesion;
  };
  std::vector<Arm> arms = {
      {Vec3::UnitX(), 0.8e-3, -2e-5, 0.35, -0.05},   // fn = +0.30 N
      {-Vec3::UnitX(), 1.2e-3, -1e-5, 0.35, -0.05},  // +0.30 N
      {Vec3::UnitY(), 1.0e-3, -3e-5, 0.25, -0.05},   // +0.20 N
      {-Vec3::UnitY(), 0.9e-3, -1e-5, 0.25, -0.05},  // +0.20 N
      {Vec3::UnitZ(), 1.1e-3, 4e-5, 0.0, -0.12},     // -0.12 N
      {-Vec3::UnitZ(), 0.7e-3, 2e-5, 0.0, -0.12},    // -0.12 N
  };
  Vec3 ft_on_centre = Vec3(0, 0.02, 0);  // on the +x contact
  double box_volume = 1e-6;              // domain [-5 mm, 5 mm]^3

  std::unique_ptr<testing::TestSim> build(const std::string& observers = kAllObservers) const {
    std::vector<HandParticle> ps{{Vec3::Zero(), R0}};
    for (auto& a : arms) ps.push_back({(R0 + a.radius + a.gap) * a.n, a.radius});
    auto t = testing::hand_scene(ps, observers, "{box: [[-0.005, -0.005, -0.005], [0.005, 0.005, 0.005]]}");
    std::vector<HandContact> cs;
    for (std::size_t k = 0; k < arms.size(); ++k)
      cs.push_back({0, Index(k + 1), arms[k].fn_contact, arms[k].fn_cohesion, k == 0 ? ft_on_centre : Vec3::Zero()});
    testing::set_contacts(**t, cs);
    return t;
  }
  double nu() const {
    double v = sphere_volume(R0);
    for (auto& a : arms) v += sphere_volume(a.radius);
    return v / box_volume;
  }
  // r^ij length from the centre (midpoint: R0 + gap/2; radius-weighted: d R0/(R0+Rk)).
  double arm_centre(const Arm& a, bool midpoint) const {
    return midpoint ? R0 + 0.5 * a.gap : (R0 + a.radius + a.gap) * R0 / (R0 + a.radius);
  }
  double arm_outer(const Arm& a, bool midpoint) const {
    return midpoint ? a.radius + 0.5 * a.gap : (R0 + a.radius + a.gap) * a.radius / (R0 + a.radius);
  }
  // p = -tr(M)/(3 V_i), M = sum f (x) r; a bond of normal force fn pushes the centre by -fn n
  // with r = +a n, so each bond adds -fn a to tr(M): p_centre = sum fn a / (3 V0).
  double centre_pressure(bool midpoint) const {
    double s = 0;
    for (auto& a : arms) s += (a.fn_contact + a.fn_cohesion) * arm_centre(a, midpoint);
    return s / (3 * sphere_volume(R0) / nu());
  }
  double outer_pressure(std::size_t k, bool midpoint) const {
    const Arm& a = arms[k];
    return (a.fn_contact + a.fn_cohesion) * arm_outer(a, midpoint) / (3 * sphere_volume(a.radius) / nu());
  }
};

}  // namespace

TEST_CASE("octahedral cage: particle pressures and stress tensors match the analytic moment tensor", "[analysis]") {
  const Cage cage;
  auto t = cage.build();
  for (bool midpoint : {true, false}) {
    INFO("contact point " << (midpoint ? "midpoint" : "radius_weighted"));
    const CaptureOutput out = testing::observe(**t, midpoint ? "particle_stress" : "stress_rw");
    CHECK(out.scalar("packing_fraction") == Approx(cage.nu()).epsilon(1e-12));
    const auto& p = out.vec("pressure");
    REQUIRE(p.size() == 7);
    CHECK(p[0] == Approx(cage.centre_pressure(midpoint)).epsilon(1e-12));
    for (std::size_t k = 0; k < 6; ++k) CHECK(p[k + 1] == Approx(cage.outer_pressure(k, midpoint)).epsilon(1e-12));
    // Compressive arms outweigh tensile ones at the centre: positive; bridged particles negative.
    CHECK(p[0] > 0);
    CHECK(p[5] < 0);
    CHECK(p[6] < 0);
    // stress[i][a][b] = sum f_a r_b / V_i: the tangential force on the centre (along y) at the
    // +x contact (r along x) appears in [0][1][0] only.
    const auto& s = out.vec("stress");
    REQUIRE(out.at("stress").dims == std::vector<std::size_t>{7, 3, 3});
    const double v0 = sphere_volume(cage.R0) / cage.nu();
    CHECK(s[0 * 9 + 1 * 3 + 0] == Approx(0.02 * cage.arm_centre(cage.arms[0], midpoint) / v0).epsilon(1e-12));
    CHECK(s[0 * 9 + 0 * 3 + 1] == 0.0);
    // xx of the centre: the two x arms, -fn a each.
    const double sxx = -(0.30 * cage.arm_centre(cage.arms[0], midpoint) + 0.30 * cage.arm_centre(cage.arms[1], midpoint)) / v0;
    CHECK(s[0] == Approx(sxx).epsilon(1e-12));
    CHECK(out.at("pressure").unit == "Pa");
  }
}

TEST_CASE("mean stress: sum of particle moments over V equals the contact virial, whatever the contact point", "[analysis]") {
  // sum_i M_i = sum over contacts of f_i (x) (r_i - r_j) = f_i (x) (centre-to-centre vector):
  // computed here from the positions, not from branch vectors.
  const Cage cage;
  auto t = cage.build();
  const auto& pos = (*t)->particles().position;
  Mat3 virial = Mat3::Zero();
  const auto& tab = (*t)->pairs();
  for (std::size_t c = 0; c < tab.size(); ++c) {
    const Vec3 f = -tab.normal_force(c) * tab.normal[c] + tab.ft[c];
    virial += f * (pos[tab.j[c]] - pos[tab.i[c]]).transpose();
  }
  virial /= cage.box_volume;
  for (const char* name : {"particle_stress", "stress_rw"}) {
    const CaptureOutput out = testing::observe(**t, name);
    const auto& m = out.vec("mean_stress");
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) CHECK(m[3 * a + b] == Approx(virial(a, b)).margin(1e-9 * virial.norm()));
    CHECK(out.scalar("mean_pressure") == Approx(-virial.trace() / 3).epsilon(1e-12));
    // Volume-weighted particle pressures add up to the mean pressure: sum p_i V_i = p V.
    double pv = 0;
    const auto& p = out.vec("pressure");
    for (std::size_t i = 0; i < p.size(); ++i) pv += p[i] * sphere_volume((*t)->particles().radius[i]) / cage.nu();
    CHECK(pv / cage.box_volume == Approx(out.scalar("mean_pressure")).epsilon(1e-12));
  }
}

TEST_CASE("measurement box: the particles' bounding box on request, the domain box otherwise", "[analysis]") {
  const Cage cage;
  auto t = cage.build();
  const auto& p = (*t)->particles();
  Vec3 lo = Vec3::Constant(1.0), hi = -lo;
  double solid = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    lo = lo.cwiseMin(p.position[i] - Vec3::Constant(p.radius[i]));
    hi = hi.cwiseMax(p.position[i] + Vec3::Constant(p.radius[i]));
    solid += sphere_volume(p.radius[i]);
  }
  const CaptureOutput free = testing::observe(**t, "stress_free");
  const auto& box = free.vec("box");
  for (int a = 0; a < 3; ++a) {
    CHECK(box[a] == Approx(lo[a]));
    CHECK(box[3 + a] == Approx(hi[a]));
  }
  CHECK(free.scalar("packing_fraction") == Approx(solid / (hi - lo).prod()));
  CHECK(testing::observe(**t, "particle_stress").scalar("volume") == Approx(cage.box_volume));
}

TEST_CASE("octahedral cage: z, z+, z- count each bond once for each particle it touches", "[analysis]") {
  auto t = Cage().build();
  const CaptureOutput out = testing::observe(**t, "bonds");
  // 4 compressive and 2 tensile bonds, each touching 2 of the 7 particles.
  CHECK(out.scalar("n_compressive") == 4);
  CHECK(out.scalar("n_tensile") == 2);
  CHECK(out.scalar("n_zero") == 0);
  CHECK(out.scalar("z_plus") == Approx(8.0 / 7.0));
  CHECK(out.scalar("z_minus") == Approx(4.0 / 7.0));
  CHECK(out.scalar("z") == Approx(out.scalar("z_plus") + out.scalar("z_minus")).epsilon(1e-15));
  CHECK(out.scalar("z") == Approx(2.0 * 6 / 7));
}

TEST_CASE("octahedral cage: rho(k+, k-) has the centre at (4, 2), the arms at (1, 0) and (0, 1), and sums to 1", "[analysis]") {
  auto t = Cage().build();
  const CaptureOutput out = testing::observe(**t, "connectivity");
  const auto& rho = out.vec("rho");
  REQUIRE(out.at("rho").dims == std::vector<std::size_t>{5, 5});  // kmax = 4
  CHECK(rho[4 * 5 + 2] == Approx(1.0 / 7));
  CHECK(rho[1 * 5 + 0] == Approx(4.0 / 7));
  CHECK(rho[0 * 5 + 1] == Approx(2.0 / 7));
  CHECK(testing::sum(rho) == Approx(1.0).epsilon(1e-15));
  const auto& rp = out.vec("rho_plus");
  const auto& rm = out.vec("rho_minus");
  CHECK(rp == std::vector<double>{2.0 / 7, 4.0 / 7, 0, 0, 1.0 / 7});
  CHECK(rm[0] == Approx(4.0 / 7));
  CHECK(rm[1] == Approx(2.0 / 7));
  CHECK(rm[2] == Approx(1.0 / 7));
  CHECK(testing::sum(rp) == Approx(1.0));
  CHECK(testing::sum(rm) == Approx(1.0));
}

TEST_CASE("octahedral cage: partial pressures sum to the mean particle pressure, z+-(p) to the bond counts", "[analysis]") {
  const Cage cage;
  auto t = cage.build();
  const CaptureOutput out = testing::observe(**t, "partial_pressure");
  const auto& p = out.vec("p");
  REQUIRE(out.at("p").dims == std::vector<std::size_t>{5, 5});
  double mean = cage.centre_pressure(true);
  for (std::size_t k = 0; k < 6; ++k) mean += cage.outer_pressure(k, true);
  mean /= 7;
  CHECK(testing::sum(p) == Approx(mean).epsilon(1e-12));
  CHECK(out.scalar("mean_particle_pressure") == Approx(mean).epsilon(1e-12));
  CHECK(p[4 * 5 + 2] == Approx(cage.centre_pressure(true) / 7).epsilon(1e-12));
  CHECK(p[0 * 5 + 1] == Approx((cage.outer_pressure(4, true) + cage.outer_pressure(5, true)) / 7).epsilon(1e-12));
  // p0 = kappa Rmax / <d>^2.
  double rsum = cage.R0;
  for (auto& a : cage.arms) rsum += a.radius;
  const double mean_d = 2 * rsum / 7;
  CHECK(out.attr("p0") == Approx(0.4 * 1.2e-3 / (mean_d * mean_d)));
  CHECK(out.attr("f0") == Approx(0.4 * 1.2e-3));
  // Summed over the pressure bins, n(p) z+(p) gives back every particle's compressive bonds.
  const auto& n = out.vec("n_of_p");
  const auto& zp = out.vec("z_plus_of_p");
  const auto& zm = out.vec("z_minus_of_p");
  double kp = 0, km = 0;
  for (std::size_t b = 0; b < n.size(); ++b)
    if (n[b] > 0) {
      kp += n[b] * zp[b];
      km += n[b] * zm[b];
    }
  CHECK(testing::sum(n) == 7);
  CHECK(kp == Approx(8));
  CHECK(km == Approx(4));
}

TEST_CASE("slice keeps the particles of the slab and the bonds touching them, with centre-to-centre end points", "[analysis]") {
  const Cage cage;
  auto t = cage.build();
  const CaptureOutput out = testing::observe(**t, "slice");  // |z| <= 0.5 mm: the centre and the 4 xy arms
  CHECK(out.vec("id") == std::vector<double>{0, 1, 2, 3, 4});
  REQUIRE(out.vec("bond_force").size() == 6);  // all bonds touch the centre
  CHECK(testing::sum(out.vec("bond_both_inside")) == 4);
  const auto& end = out.vec("bond_end");
  const auto& pos = (*t)->particles().position;
  const auto& bj = out.vec("bond_j");
  for (std::size_t b = 0; b < 6; ++b)
    for (int a = 0; a < 3; ++a) CHECK(end[3 * b + a] == Approx(pos[std::size_t(bj[b])][a]).margin(1e-15));
  CHECK(out.vec("pressure_sign") == std::vector<double>{1, 1, 1, 1, 1});
}

TEST_CASE("f0 and kappa cannot both be given", "[analysis]") {
  const auto errors = testing::scene_errors(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
observers:
  - {type: force_pdf, f0: 0.1, kappa: 0.4}
)");
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].find("give f0 or kappa, not both") != std::string::npos);
}

TEST_CASE("a particle squeezed between two walls: wall forces in its stress, the wall box as volume", "[analysis]") {
  // One sphere (R) between walls at x = -(R - delta) and +(R - delta), each pushing with F.
  // Radius-weighted contact points lie on the wall planes, so sum M = -2 F (R - delta) e_x e_x and
  // M/V = -F/(Ly Lz): exactly the wall stress. Midpoint points are delta/2 inside the walls.
  const double R = 1e-3, delta = 1e-5, F = 0.5;
  auto t = testing::hand_scene({{Vec3::Zero(), R}},
                               "  - {type: particle_stress}\n  - {type: particle_stress, name: rw, contact_point: radius_weighted}\n",
                               "{box: [[-0.002, -0.003, -0.004], [0.002, 0.003, 0.004]]}");
  auto& sim = **t;
  Wall lo, hi;
  lo.point = Vec3(-(R - delta), 0, 0);
  lo.normal = Vec3::UnitX();
  hi.point = Vec3(R - delta, 0, 0);
  hi.normal = -Vec3::UnitX();
  sim.domain().walls = {lo, hi};
  testing::set_contacts(sim, {});
  testing::set_wall_contacts(sim, {{0, 0, F}, {0, 1, F}});
  const double area = 0.006 * 0.008, volume = 2 * (R - delta) * area;
  const CaptureOutput rw = testing::observe(sim, "rw");
  CHECK(rw.scalar("volume") == Approx(volume));
  CHECK(rw.scalar("packing_fraction") == Approx(sphere_volume(R) / volume));
  CHECK(rw.vec("wall_normal_stress")[0] == Approx(F / area));
  CHECK(std::isnan(rw.vec("wall_normal_stress")[1]));
  CHECK(-rw.vec("mean_stress")[0] == Approx(F / area).epsilon(1e-12));
  CHECK(rw.vec("pressure")[0] == Approx(2 * F * (R - delta) / (3 * volume)).epsilon(1e-12));
  const CaptureOutput mid = testing::observe(sim, "particle_stress");
  CHECK(mid.vec("pressure")[0] == Approx(2 * F * (R - 0.5 * delta) / (3 * volume)).epsilon(1e-12));
}

TEST_CASE("force pdf: integrates to 1, leaves zero and inactive bonds out, recovers exponential decay rates",
          "[analysis]") {
  // 100 particles, 4950 pairs: 2000 compressive forces at the quantiles of exp(-4 x), 2000 tensile
  // at those of exp(-6 x) (x = |fn|/f0), 5 exactly zero, the rest inactive with a force that must
  // be ignored. Deterministic quantiles carry no sampling noise, so the fits land within 3 %.
  std::vector<HandParticle> ps;
  for (int k = 0; k < 100; ++k) ps.push_back({Vec3(1e-3 * (k % 10), 1e-3 * (k / 10), 0), 2e-4});
  const std::string obs = R"(  - {type: bonds}
  - {type: force_pdf, f0: 0.5, bin_width: 0.05}
  - {type: force_pdf, name: ml, f0: 0.5, bin_width: 0.05, fit: maximum_likelihood}
  - {type: force_pdf, name: from_half, f0: 0.5, bin_width: 0.05, fit_from: 0.5}
)";
  auto t = testing::hand_scene(ps, obs, "{box: [[-0.001, -0.001, -0.001], [0.01, 0.01, 0.001]]}");
  std::vector<HandContact> cs;
  const double f0 = 0.5;
  int made = 0;
  double largest_c = 0, largest_t = 0;
  for (Index i = 0; i < 100; ++i)
    for (Index j = i + 1; j < 100; ++j, ++made) {
      HandContact c{i, j};
      if (made < 2000) {
        const double x = -std::log(1 - (made + 0.5) / 2000.0) / 4.0;
        c.fn_contact = f0 * x;
        largest_c = std::max(largest_c, x);
      } else if (made < 4000) {
        const double x = -std::log(1 - (made - 2000 + 0.5) / 2000.0) / 6.0;
        c.fn_cohesion = -f0 * x;
        largest_t = std::max(largest_t, x);
      } else if (made < 4005) {
        c.fn_contact = 0.2;  // exactly zero in total
        c.fn_cohesion = -0.2;
      } else {
        c.fn_contact = 1.0;
        c.active = false;
      }
      cs.push_back(c);
    }
  testing::set_contacts(**t, cs);

  const CaptureOutput bonds = testing::observe(**t, "bonds");
  CHECK(bonds.scalar("n_compressive") == 2000);
  CHECK(bonds.scalar("n_tensile") == 2000);
  CHECK(bonds.scalar("n_zero") == 5);
  CHECK(bonds.scalar("z") == Approx(2.0 * 4000 / 100));

  const CaptureOutput ls = testing::observe(**t, "force_pdf");
  const auto& density = ls.vec("density");
  const auto& centers = ls.vec("bin_centers");
  const double w = ls.attr("bin_width");
  CHECK(w == 0.05);
  CHECK(testing::sum(density) * w == Approx(1.0).epsilon(1e-12));
  CHECK(testing::sum(ls.vec("counts")) == 4000);
  CHECK(ls.scalar("n_zero") == 5);
  // An edge at 0: no bin straddles it.
  for (double c : centers) CHECK(std::abs(std::fmod(std::abs(c), w) - 0.5 * w) < 1e-9 * w);
  CHECK(ls.scalar("decay_rate_compressive") == Approx(4.0).epsilon(0.03));
  CHECK(ls.scalar("decay_rate_tensile") == Approx(6.0).epsilon(0.03));
  CHECK(ls.scalar("decay_rate_compressive_error") > 0);
  CHECK(ls.scalar("decay_rate_compressive_error") < 0.4);
  CHECK(ls.scalar("largest_compressive") == Approx(largest_c));
  CHECK(ls.scalar("largest_tensile") == Approx(-largest_t));
  CHECK(ls.attr("f0") == 0.5);

  const CaptureOutput ml = testing::observe(**t, "ml");
  CHECK(ml.scalar("decay_rate_compressive") == Approx(4.0).epsilon(0.03));
  CHECK(ml.scalar("decay_rate_tensile") == Approx(6.0).epsilon(0.03));
  CHECK(ml.scalar("fit_used_compressive") == 2000);
  // For 2000 samples, sigma(alpha)/alpha ~ 1/sqrt(2000) = 2.2 %.
  CHECK(ml.scalar("decay_rate_compressive_error") == Approx(4.0 / std::sqrt(2000.0)).epsilon(0.1));

  const CaptureOutput half = testing::observe(**t, "from_half");  // the exponential is memoryless
  CHECK(half.scalar("decay_rate_compressive") == Approx(4.0).epsilon(0.05));
  CHECK(half.scalar("fit_used_compressive") < ls.scalar("fit_used_compressive"));
}

TEST_CASE("pressure pdf integrates to 1 and leaves particles without force out", "[analysis]") {
  // The cage plus one free particle far away (zero pressure).
  const Cage cage;
  std::vector<HandParticle> ps{{Vec3::Zero(), cage.R0}};
  for (auto& a : cage.arms) ps.push_back({(cage.R0 + a.radius + a.gap) * a.n, a.radius});
  ps.push_back({Vec3(0.004, 0.004, 0.004), 5e-4});
  auto t = testing::hand_scene(ps, "  - {type: pressure_pdf, f0: 0.48e-3, bin_width: 0.5}\n",
                               "{box: [[-0.005, -0.005, -0.005], [0.005, 0.005, 0.005]]}");
  std::vector<HandContact> cs;
  for (std::size_t k = 0; k < cage.arms.size(); ++k)
    cs.push_back({0, Index(k + 1), cage.arms[k].fn_contact, cage.arms[k].fn_cohesion});
  testing::set_contacts(**t, cs);
  const CaptureOutput out = testing::observe(**t, "pressure_pdf");
  CHECK(out.scalar("n_zero") == 1);
  CHECK(out.scalar("n_samples") == 7);
  CHECK(testing::sum(out.vec("density")) * out.attr("bin_width") == Approx(1.0).epsilon(1e-12));
  CHECK(out.vec("counts").size() == out.vec("bin_centers").size());
}

TEST_CASE("phases: same-sign clusters, their sizes, and spanning between walls and across periodic boundaries",
          "[analysis]") {
  // A row of 10 spheres along x from face to face, pushing each other (positive pressures), and
  // a row of 3 pulling each other (negative) in a box 10 diameters long; a lone pushed pair.
  const double R = 5e-4, a = 2 * R - 1e-6;  // slight overlap
  std::vector<HandParticle> ps;
  for (int k = 0; k < 10; ++k) ps.push_back({Vec3(R + k * a, 0.001, 0.001), R});
  for (int k = 0; k < 3; ++k) ps.push_back({Vec3(R + k * (2 * R + 1e-5), 0.003, 0.001), R});
  ps.push_back({Vec3(0.003, 0.003, 0.003), R});
  ps.push_back({Vec3(0.003 + a, 0.003, 0.003), R});
  const double L = R + 9 * a + R;
  const std::string box = fmt::format("{{box: [[0, 0, 0], [{:.17g}, 0.004, 0.004]]", L);
  SECTION("walls: the long row touches both x faces") {
    auto t = testing::hand_scene(ps, "  - {type: phases}\n", box + "}");
    std::vector<HandContact> cs;
    for (Index k = 0; k < 9; ++k) cs.push_back({k, Index(k + 1), 0.1});
    cs.push_back({10, 11, 0, -0.05});
    cs.push_back({11, 12, 0, -0.05});
    cs.push_back({13, 14, 0.1});
    testing::set_contacts(**t, cs);
    const CaptureOutput out = testing::observe(**t, "phases");
    CHECK(out.vec("positive_cluster_sizes") == std::vector<double>{10, 2});
    CHECK(out.vec("negative_cluster_sizes") == std::vector<double>{3});
    CHECK(out.vec("positive_cluster_spans") == std::vector<double>{1, 0, 0, 0, 0, 0});
    CHECK(out.vec("negative_cluster_spans") == std::vector<double>{0, 0, 0});
    CHECK(out.vec("positive_percolates") == std::vector<double>{1, 0, 0});
    CHECK(out.vec("positive_size_values") == std::vector<double>{2, 10});
    CHECK(out.vec("positive_size_counts") == std::vector<double>{1, 1});
    CHECK(out.scalar("positive_largest_cluster_fraction") == Approx(10.0 / 12));
    const auto& cl = out.vec("cluster");
    CHECK(cl[0] == 0);
    CHECK(cl[13] == 1);
    CHECK(cl[10] == 0);  // the largest (only) negative cluster
  }
  SECTION("periodic: a ring closing through the boundary wraps; an open row as long does not") {
    // Periodic in x with period 10 a: the row of 10 closes on itself through the boundary.
    std::vector<HandParticle> ring;
    for (int k = 0; k < 10; ++k) ring.push_back({Vec3(0.5 * a + k * a, 0.001, 0.001), R});
    for (int k = 0; k < 9; ++k) ring.push_back({Vec3(0.5 * a + k * a, 0.003, 0.001), R});
    auto t = testing::hand_scene(
        ring, "  - {type: phases}\n",
        fmt::format("{{box: [[0, 0, 0], [{:.17g}, 0.004, 0.004]], periodic: [true, false, false]}}", 10 * a));
    std::vector<HandContact> cs;
    for (Index k = 0; k < 9; ++k) cs.push_back({k, Index(k + 1), 0.1});
    HandContact closing{0, 9, 0.1};
    closing.shift = {-1, 0, 0};  // particle 9's image at x - L touches particle 0
    cs.push_back(closing);
    for (Index k = 10; k < 18; ++k) cs.push_back({k, Index(k + 1), 0, -0.1});
    testing::set_contacts(**t, cs);
    const CaptureOutput out = testing::observe(**t, "phases");
    CHECK(out.vec("positive_cluster_sizes") == std::vector<double>{10});
    CHECK(out.vec("positive_cluster_spans") == std::vector<double>{1, 0, 0});
    CHECK(out.vec("negative_cluster_sizes") == std::vector<double>{9});
    CHECK(out.vec("negative_cluster_spans") == std::vector<double>{0, 0, 0});
  }
}
