// The self_stress observer on hand-built packings: the identities any correct load / self split
// obeys (the self part balances on every particle, carries no mean stress, is orthogonal to the
// load part in the norm minimised) and cases solved by hand (a tree has no self-stress, a ring
// closed through the periodic boundary is all self-stress, a lattice under wall stress).
#include "test_analysis_support.hpp"

#include <cmath>
#include <numbers>
#include <random>

using namespace granframe;
using testing::CaptureOutput;
using testing::HandContact;
using testing::HandParticle;

namespace {

constexpr double kPi = std::numbers::pi;

const char* kObservers = R"(  - {type: self_stress, kappa: 0.4}
  - {type: self_stress, name: weighted, weight: reduced_radius, tangential_weight: 0.5, gap_weight: 0.2}
  - {type: particle_stress}
  - {type: partial_pressure, kappa: 0.4}
  - {type: bonds}
)";

struct Part {
  std::vector<Vec3> load, self, force;
  std::vector<Index> i, j;
};

// The observer's per-contact output, with the contact forces of the table matched by id.
Part read_part(Simulation& sim, const CaptureOutput& out) {
  Part r;
  const auto& ci = out.vec("i");
  const auto& cj = out.vec("j");
  const auto& fl = out.vec("force_load");
  const auto& fs = out.vec("force_self");
  const auto& t = sim.pairs();
  for (std::size_t k = 0; k < ci.size(); ++k) {
    r.i.push_back(Index(ci[k]));
    r.j.push_back(Index(cj[k]));
    r.load.emplace_back(fl[3 * k], fl[3 * k + 1], fl[3 * k + 2]);
    r.self.emplace_back(fs[3 * k], fs[3 * k + 1], fs[3 * k + 2]);
    Vec3 f = Vec3::Constant(std::nan(""));
    for (std::size_t c = 0; c < t.size(); ++c)
      if (t.i[c] == r.i.back() && t.j[c] == r.j.back()) f = -t.normal_force(c) * t.normal[c] + t.ft[c];
    r.force.push_back(f);
  }
  return r;
}

// Net force and torque of a set of contact forces on each particle, from the positions: the
// kernel's branch vectors (R + gap/2) n, n and gap from the centres (no periodic contact here).
void net_force_torque(Simulation& sim, const Part& part, const std::vector<Vec3>& f, std::vector<Vec3>& force,
                      std::vector<Vec3>& torque) {
  const auto& p = sim.particles();
  force.assign(p.size(), Vec3::Zero());
  torque.assign(p.size(), Vec3::Zero());
  for (std::size_t k = 0; k < f.size(); ++k) {
    const Index i = part.i[k], j = part.j[k];
    const Vec3 d = p.position[j] - p.position[i];
    const double gap = d.norm() - p.radius[i] - p.radius[j];
    const Vec3 n = d.normalized();
    force[i] += f[k];
    force[j] -= f[k];
    torque[i] += ((p.radius[i] + 0.5 * gap) * n).cross(f[k]);
    torque[j] += (-(p.radius[j] + 0.5 * gap) * n).cross(-f[k]);
  }
}

double rms(const std::vector<Vec3>& v) {
  double s = 0;
  for (auto& x : v) s += x.squaredNorm();
  return std::sqrt(s / static_cast<double>(std::max<std::size_t>(v.size(), 1)));
}

// A cluster of 13 equal spheres, the centre and its 12 fcc neighbours (a cuboctahedron whose
// edges are contacts too: 36 contacts, 108 force components against 78 - 6 equations, so it has
// states of self-stress), polydisperse on request (some contacts are then bridges across a gap),
// with forces of any sign and direction.
struct FccCluster {
  double R = 1e-3, overlap = 2e-5;
  bool polydisperse = false;
  std::vector<HandParticle> particles() const {
    std::vector<HandParticle> ps{{Vec3::Zero(), R}};
    const double d = (2 * R - overlap) / std::sqrt(2.0);
    for (int a = 0; a < 3; ++a)
      for (int s1 : {-1, 1})
        for (int s2 : {-1, 1}) {
          Vec3 x = Vec3::Zero();
          x[(a + 1) % 3] = s1 * d;
          x[(a + 2) % 3] = s2 * d;
          ps.push_back({x, R});
        }
    if (polydisperse)
      for (std::size_t k = 1; k < ps.size(); ++k) ps[k].radius = R * (0.9 + 0.2 * (k % 3) / 2.0);
    return ps;
  }
  std::unique_ptr<testing::TestSim> build(const std::vector<HandParticle>& extra = {},
                                          const std::vector<HandContact>& extra_contacts = {}) const {
    auto ps = particles();
    const std::size_t n_cluster = ps.size();
    ps.insert(ps.end(), extra.begin(), extra.end());
    auto t = testing::hand_scene(ps, kObservers, "{box: [[-0.01, -0.01, -0.01], [0.01, 0.01, 0.01]]}");
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<HandContact> cs;
    for (Index i = 0; i < Index(n_cluster); ++i)
      for (Index j = i + 1; j < Index(n_cluster); ++j) {
        const Vec3 dx = ps[j].position - ps[i].position;
        if (dx.norm() >= ps[i].radius + ps[j].radius + 0.25 * R) continue;  // overlaps and bridges
        const Vec3 n = dx.normalized();
        Vec3 ft(u(rng), u(rng), u(rng));
        ft = 0.05 * (ft - ft.dot(n) * n);
        cs.push_back({i, j, 0.1 + 0.2 * u(rng), -0.05, ft});
      }
    REQUIRE(cs.size() == 36);
    cs.insert(cs.end(), extra_contacts.begin(), extra_contacts.end());
    testing::set_contacts(**t, cs);
    return t;
  }
};

}  // namespace

TEST_CASE("self_stress: the self part exerts no net force or torque on any particle and no mean stress",
          "[analysis][self_stress]") {
  for (bool poly : {false, true}) {
    INFO((poly ? "polydisperse" : "monodisperse") << " fcc cluster");
    FccCluster cluster;
    cluster.polydisperse = poly;
    auto t = cluster.build();
    for (const char* name : {"self_stress", "weighted"}) {
      INFO("observer " << name);
      const CaptureOutput out = testing::observe(**t, name);
      const Part part = read_part(**t, out);
      REQUIRE(part.self.size() == 36);
      // The parts add up to the contact force.
      for (std::size_t k = 0; k < part.self.size(); ++k)
        CHECK((part.load[k] + part.self[k] - part.force[k]).norm() <= 1e-14 * rms(part.force));
      std::vector<Vec3> fs, ts, fl, tl, ff, tf;
      net_force_torque(**t, part, part.self, fs, ts);
      net_force_torque(**t, part, part.load, fl, tl);
      net_force_torque(**t, part, part.force, ff, tf);
      // The self part is not zero here (the cluster is hyperstatic), yet balances everywhere:
      const double scale = rms(part.force);
      CHECK(rms(part.self) > 0.1 * scale);
      for (std::size_t i = 0; i < fs.size(); ++i) {
        CHECK(fs[i].norm() <= 1e-8 * scale);
        CHECK(ts[i].norm() <= 1e-8 * scale * cluster.R);
        // ... and the load part carries exactly the contacts' net force and torque.
        CHECK((fl[i] - ff[i]).norm() <= 1e-8 * scale);
        CHECK((tl[i] - tf[i]).norm() <= 1e-8 * scale * cluster.R);
      }
      CHECK(out.scalar("residual") < 1e-9);
      CHECK(out.scalar("self_residual") < 1e-8);
      CHECK(out.scalar("converged") == 1);
      // sum_i V_i p_self_i = 0: tr(sum_c f_self (x) l_c) = -sum_i x_i . (net f_self on i) = 0.
      const auto& ps = out.vec("pressure_self");
      const auto& pl = out.vec("pressure_load");
      const CaptureOutput stress = testing::observe(**t, "particle_stress");
      const double nu = stress.scalar("packing_fraction");
      double vp_self = 0, vp_load = 0, vp_scale = 0;
      const auto& rad = (*t)->particles().radius;
      for (std::size_t i = 0; i < ps.size(); ++i) {
        const double vi = 4.0 / 3.0 * kPi * std::pow(rad[i], 3) / nu;
        vp_self += vi * ps[i];
        vp_load += vi * pl[i];
        vp_scale += vi * std::abs(ps[i]);
        // Each particle's pressure is split: load + self = the particle_stress pressure.
        CHECK(pl[i] + ps[i] == Approx(stress.vec("pressure")[i]).margin(1e-12 * std::abs(stress.vec("pressure")[i]) + 1e-9));
      }
      CHECK(std::abs(vp_self) <= 1e-9 * vp_scale);
      CHECK(vp_load / stress.scalar("volume") == Approx(stress.scalar("mean_pressure")).epsilon(1e-9));
      CHECK(std::abs(out.scalar("mean_pressure_self")) <= 1e-9 * vp_scale / stress.scalar("volume"));
    }
  }
}

TEST_CASE("self_stress: the parts are orthogonal in the norm minimised (plain with uniform weights)",
          "[analysis][self_stress]") {
  FccCluster cluster;
  cluster.polydisperse = true;
  auto t = cluster.build();
  const auto& p = (*t)->particles();
  // Uniform weights: sum f_load . f_self = 0, and |f|^2 = |f_load|^2 + |f_self|^2.
  {
    const CaptureOutput out = testing::observe(**t, "self_stress");
    const Part part = read_part(**t, out);
    double dot = 0, l2 = 0, s2 = 0, f2 = 0;
    for (std::size_t k = 0; k < part.self.size(); ++k) {
      dot += part.load[k].dot(part.self[k]);
      l2 += part.load[k].squaredNorm();
      s2 += part.self[k].squaredNorm();
      f2 += part.force[k].squaredNorm();
    }
    CHECK(std::abs(dot) <= 1e-10 * f2);
    CHECK(l2 + s2 == Approx(f2).epsilon(1e-10));
    CHECK(out.scalar("self_share") == Approx(std::sqrt(s2 / f2)).epsilon(1e-12));
  }
  // Weights W_c = R*_c g_c (n n^T + 0.5 (I - n n^T)), g_c = 0.2 for a bridge across a gap:
  // orthogonal in sum f_load . W^-1 f_self, not plainly.
  {
    const CaptureOutput out = testing::observe(**t, "weighted");
    const Part part = read_part(**t, out);
    double wdot = 0, dot = 0, f2 = 0;
    for (std::size_t k = 0; k < part.self.size(); ++k) {
      const Index i = part.i[k], j = part.j[k];
      const Vec3 n = (p.position[j] - p.position[i]).normalized();
      const double gap = (p.position[j] - p.position[i]).norm() - p.radius[i] - p.radius[j];
      const double rstar = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]) * (gap > 0 ? 0.2 : 1.0);
      const Mat3 winv = (n * n.transpose() + (Mat3::Identity() - n * n.transpose()) / 0.5) / rstar;
      wdot += part.load[k].dot(winv * part.self[k]);
      dot += part.load[k].dot(part.self[k]);
      f2 += part.force[k].squaredNorm();
    }
    CHECK(std::abs(wdot) <= 1e-10 * f2 / cluster.R);
    CHECK(std::abs(dot) > 1e-4 * f2);  // the weights change the split
  }
}

TEST_CASE("self_stress: a statically determinate tree of contacts has no self part", "[analysis][self_stress]") {
  // A chain of four spheres along x with a branch of two along y from the second: a tree, so the
  // only solution of B f = r is f itself, whatever the forces (not even balanced here).
  const double R = 5e-4, a = 2 * R - 1e-5;
  std::vector<HandParticle> ps;
  for (int k = 0; k < 4; ++k) ps.push_back({Vec3(k * a, 0, 0), R});
  for (int k = 1; k <= 2; ++k) ps.push_back({Vec3(a, k * a, 0), R});
  auto t = testing::hand_scene(ps, kObservers, "{box: [[-0.01, -0.01, -0.01], [0.01, 0.01, 0.01]]}");
  testing::set_contacts(**t, {{0, 1, 0.3, 0, Vec3(0, 0.02, -0.01)},
                              {1, 2, 0.1, -0.2, Vec3(0, 0, 0.03)},
                              {2, 3, 0.2, 0},
                              {1, 4, 0.05, -0.01, Vec3(0.01, 0, 0)},
                              {4, 5, 0.4, 0}});
  for (const char* name : {"self_stress", "weighted"}) {
    const CaptureOutput out = testing::observe(**t, name);
    const Part part = read_part(**t, out);
    REQUIRE(part.self.size() == 5);
    for (std::size_t k = 0; k < 5; ++k) {
      CHECK(part.self[k].norm() <= 1e-9 * part.force[k].norm());
      CHECK((part.load[k] - part.force[k]).norm() <= 1e-9 * part.force[k].norm());
    }
    CHECK(out.scalar("self_share") < 1e-9);
    CHECK(out.scalar("n_rattlers") == 0);
    CHECK(out.scalar("n_equations") == 36);
  }
}

TEST_CASE("self_stress: a pre-stressed ring closed through the periodic boundary, without load, is all self part",
          "[analysis][self_stress]") {
  // Four spheres along x, period 4a, each contact compressed by F: every sphere is balanced, so
  // f_load = 0 and self_share = 1. Across the periodic boundary a state of self-stress may carry
  // a mean stress: here p_self = 4 F a / (3 V) (docs/analysis.md), the whole of the ring's.
  const double R = 5e-4, a = 2 * R - 1e-5, F = 0.25, L = 4 * a;
  std::vector<HandParticle> ps;
  for (int k = 0; k < 4; ++k) ps.push_back({Vec3((k + 0.5) * a, 0.002, 0.002), R});
  auto t = testing::hand_scene(
      ps, kObservers, fmt::format("{{box: [[0, 0, 0], [{:.17g}, 0.004, 0.004]], periodic: [true, false, false]}}", L));
  std::vector<HandContact> cs;
  for (Index k = 0; k < 3; ++k) cs.push_back({k, Index(k + 1), F + 0.05, -0.05});
  HandContact closing{0, 3, F};
  closing.shift = {-1, 0, 0};
  cs.push_back(closing);
  testing::set_contacts(**t, cs);
  const CaptureOutput out = testing::observe(**t, "self_stress");
  REQUIRE(out.vec("i").size() == 4);
  for (double v : out.vec("force_load")) CHECK(std::abs(v) <= 1e-15);
  CHECK(out.scalar("self_share") == Approx(1.0).epsilon(1e-15));
  CHECK(out.scalar("residual") == 0.0);
  CHECK(out.scalar("iterations") == 0);
  for (double v : out.vec("normal_force_self")) CHECK(v == Approx(F).epsilon(1e-12));
  const double volume = L * 0.004 * 0.004;
  CHECK(out.scalar("mean_pressure_self") == Approx(4 * F * a / (3 * volume)).epsilon(1e-9));
  CHECK(out.scalar("mean_pressure_load") == 0.0);
  CHECK(out.scalar("z_plus_self") == Approx(2.0));
  CHECK(out.scalar("z_plus_load") == 0.0);
}

TEST_CASE("self_stress: a closed ring of four spheres, pressed edges held by tensile diagonals, is all self part",
          "[analysis][self_stress]") {
  // A square of four wet spheres, no walls, no periodicity: each edge contact pushes with F, each
  // diagonal bridge pulls with sqrt(2) F, which balances every sphere (the two edge forces sum to
  // sqrt(2) F along the diagonal, outward). Central forces: no torque. So f = f_self exactly.
  const double R = 5e-4, a = 2 * R - 1e-5, F = 0.1;
  std::vector<HandParticle> ps;
  for (int k = 0; k < 4; ++k) ps.push_back({Vec3(0.002 + (k % 2) * a, 0.002 + (k / 2) * a, 0.002), R});
  auto t = testing::hand_scene(ps, kObservers, "{box: [[0, 0, 0], [0.004, 0.004, 0.004]]}");
  // Contacts: the four edges (0-1, 2-3, 0-2, 1-3) pressed, the diagonals (0-3, 1-2) bridged.
  const std::vector<HandContact> cs{{0, 1, F + 0.05, -0.05}, {2, 3, F + 0.05, -0.05}, {0, 2, F + 0.05, -0.05},
                                    {1, 3, F + 0.05, -0.05}, {0, 3, 0.0, -std::sqrt(2.0) * F},
                                    {1, 2, 0.0, -std::sqrt(2.0) * F}};
  testing::set_contacts(**t, cs);
  const CaptureOutput out = testing::observe(**t, "self_stress");
  REQUIRE(out.vec("i").size() == 6);
  for (double v : out.vec("force_load")) CHECK(std::abs(v) <= 1e-12 * F);
  CHECK(out.scalar("self_share") == Approx(1.0).epsilon(1e-12));
  CHECK(out.scalar("z_plus_self") == Approx(2.0));   // 4 pressed contacts over 4 spheres
  CHECK(out.scalar("z_minus_self") == Approx(1.0));  // 2 pulling bridges
  CHECK(out.scalar("z_plus_load") + out.scalar("z_minus_load") == 0.0);
  // Unbalanced on purpose: one diagonal pulls harder. The excess is load; the split still sums to f.
  auto unbalanced = cs;
  unbalanced[4].fn_cohesion *= 1.5;
  testing::set_contacts(**t, unbalanced);
  const CaptureOutput out2 = testing::observe(**t, "self_stress");
  CHECK(out2.scalar("self_share") < 1.0);
  CHECK(out2.scalar("self_share") > 0.5);
}

TEST_CASE("self_stress: a lattice under wall stress carries the hand solution as load, a row prestress as self",
          "[analysis][self_stress]") {
  // 3 x 2 x 2 equal spheres, one contact per axis and neighbour, periodic along x (rows of three
  // closed through the boundary), four walls in y and z pushing each sphere with Fy, Fz. Hand
  // solution of the load: every y contact carries Fy, every z contact Fz, x contacts nothing. On
  // top, each x row is pre-stressed with its own P: the self part, orthogonal to the load's.
  const double R = 5e-4, delta = 1e-5, a = 2 * R - delta, Fy = 0.3, Fz = 0.12;
  const std::array<double, 4> P{0.2, -0.05, 0.1, 0.0};  // per row (y, z)
  std::vector<HandParticle> ps;
  auto index = [](int x, int y, int z) { return Index(x + 3 * (y + 2 * z)); };
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) ps.push_back({Vec3((x + 0.5) * a, R + y * a, R + z * a), R});
  const double Ly = 2 * R + a, Lz = Ly;
  auto t = testing::hand_scene(
      ps, kObservers,
      fmt::format("{{box: [[0, 0, 0], [{:.17g}, {:.17g}, {:.17g}]], periodic: [true, false, false]}}", 3 * a, Ly, Lz));
  auto& sim = **t;
  std::vector<HandContact> cs;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y) {
      const double p = P[y + 2 * z];
      cs.push_back({index(0, y, z), index(1, y, z), p});
      cs.push_back({index(1, y, z), index(2, y, z), p});
      HandContact closing{index(0, y, z), index(2, y, z), p};
      closing.shift = {-1, 0, 0};
      cs.push_back(closing);
      for (int x = 0; x < 3; ++x) {
        if (y == 0) cs.push_back({index(x, 0, z), index(x, 1, z), Fy});
        if (z == 0) cs.push_back({index(x, y, 0), index(x, y, 1), Fz});
      }
    }
  testing::set_contacts(sim, cs);
  // Walls at R - delta/2 from the outer centres: each pushes its sphere with Fy or Fz.
  std::vector<Wall> walls(4);
  walls[0].point = Vec3(0, delta / 2, 0), walls[0].normal = Vec3::UnitY();
  walls[1].point = Vec3(0, Ly - delta / 2, 0), walls[1].normal = -Vec3::UnitY();
  walls[2].point = Vec3(0, 0, delta / 2), walls[2].normal = Vec3::UnitZ();
  walls[3].point = Vec3(0, 0, Lz - delta / 2), walls[3].normal = -Vec3::UnitZ();
  sim.domain().walls = walls;
  std::vector<testing::HandWallContact> wc;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) {
        wc.push_back({index(x, y, z), Index(y == 0 ? 0 : 1), Fy});
        wc.push_back({index(x, y, z), Index(z == 0 ? 2 : 3), Fz});
      }
  testing::set_wall_contacts(sim, wc);

  const CaptureOutput out = testing::observe(sim, "self_stress");
  const auto& fl = out.vec("normal_force_load");
  const auto& fs = out.vec("normal_force_self");
  const auto& ci = out.vec("i");
  const auto& cj = out.vec("j");
  const auto& force_load = out.vec("force_load");
  REQUIRE(fl.size() == 24);
  for (std::size_t k = 0; k < fl.size(); ++k) {
    const Index i = Index(ci[k]), j = Index(cj[k]);
    const int axis = (j - i) % 3 != 0 ? 0 : (j - i) == 3 ? 1 : 2;
    INFO("contact " << i << "-" << j << " along axis " << axis);
    const double load = axis == 0 ? 0.0 : axis == 1 ? Fy : Fz;
    const double self = axis == 0 ? P[i / 3] : 0.0;
    CHECK(fl[k] == Approx(load).margin(1e-9));
    CHECK(fs[k] == Approx(self).margin(1e-9));
    // No tangential component in either part.
    Vec3 f(force_load[3 * k], force_load[3 * k + 1], force_load[3 * k + 2]);
    CHECK(std::abs(std::abs(f[axis]) - f.norm()) <= 1e-9);
  }
  // The walls balance the load: nothing is left over for inertia.
  CHECK(out.scalar("unbalanced_norm") <= 1e-12 * out.scalar("external_norm"));
  CHECK(out.scalar("external_norm") == Approx(out.scalar("rhs_norm")).epsilon(1e-12));
}

TEST_CASE("self_stress: rattlers and an isolated pair are split without a singular solve", "[analysis][self_stress]") {
  // The fcc cluster, a free sphere far away (a rattler: no row) and an isolated pushed pair (a
  // cluster of its own, with rotations about its axis that no contact resists).
  FccCluster cluster;
  const double R = 5e-4, a = 2 * R - 1e-5;
  auto t = cluster.build({{Vec3(0.008, 0.008, 0.008), R}, {Vec3(-0.008, 0, 0), R}, {Vec3(-0.008 + a, 0, 0), R}},
                         {{14, 15, 0.2, 0, Vec3(0, 0.01, 0)}});
  const CaptureOutput out = testing::observe(**t, "self_stress");
  CHECK(out.scalar("n_rattlers") == 1);
  CHECK(out.scalar("n_equations") == 6 * 15);
  CHECK(out.scalar("converged") == 1);
  CHECK(out.scalar("residual") < 1e-9);
  const Part part = read_part(**t, out);
  bool seen = false;
  for (std::size_t k = 0; k < part.self.size(); ++k) {
    CHECK(std::isfinite(part.load[k].norm()));
    if (part.i[k] == 14) {
      seen = true;
      CHECK((part.load[k] - part.force[k]).norm() <= 1e-9 * part.force[k].norm());  // a pair is a tree
    }
  }
  CHECK(seen);
  // The rattler has no pressure of either part.
  CHECK(out.vec("pressure_load")[13] == 0.0);
  CHECK(out.vec("pressure_self")[13] == 0.0);
}

TEST_CASE("self_stress: statistics of each part add up to those of the snapshot", "[analysis][self_stress]") {
  FccCluster cluster;
  cluster.polydisperse = true;
  auto t = cluster.build();
  const CaptureOutput out = testing::observe(**t, "self_stress");
  const CaptureOutput pp = testing::observe(**t, "partial_pressure");
  const auto& p = pp.vec("p");
  const auto& pl = out.vec("partial_pressure_load");
  const auto& ps = out.vec("partial_pressure_self");
  REQUIRE(pl.size() == p.size());
  for (std::size_t k = 0; k < p.size(); ++k) CHECK(pl[k] + ps[k] == Approx(p[k]).margin(1e-9 * std::abs(p[k]) + 1e-9));
  // Each pdf integrates to 1 over its n samples.
  for (const char* part : {"fn_load", "fn_self", "pressure_load", "pressure_self"}) {
    INFO(part);
    const auto& centres = out.vec(std::string(part) + "_bin_centers");
    REQUIRE(centres.size() >= 2);
    const double w = centres[1] - centres[0];
    CHECK(testing::sum(out.vec(std::string(part) + "_density")) * w == Approx(1.0).epsilon(1e-12));
  }
  CHECK(testing::sum(out.vec("fn_load_counts")) == 36);
  CHECK(testing::sum(out.vec("pressure_self_counts")) == 13);
  // z+- of each network: its bonds by that part's sign, each counted twice, over N.
  for (const char* part : {"load", "self"}) {
    double np = 0, nm = 0;
    for (double f : out.vec(std::string("normal_force_") + part)) {
      np += f > 0;
      nm += f < 0;
    }
    CHECK(out.scalar(std::string("z_plus_") + part) == Approx(2 * np / 13));
    CHECK(out.scalar(std::string("z_minus_") + part) == Approx(2 * nm / 13));
  }
  // The parts' normal forces add up to the snapshot's.
  const auto& fn = out.vec("normal_force");
  for (std::size_t k = 0; k < fn.size(); ++k)
    CHECK(out.vec("normal_force_load")[k] + out.vec("normal_force_self")[k] == Approx(fn[k]).margin(1e-14));
}
