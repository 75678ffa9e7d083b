// friction/viscous_coulomb: the paper's viscous-regularised Coulomb friction (Richefeu et al.
// 2006, eq. 8), ft = -min(gamma_t |vt|, mu max(0, fe + fd)) vt/|vt|, with a viscous branch that
// stays stable when the paper's gamma_t dt / mt exceeds 2 (docs/laws.md).
#include <granframe/contact_model.hpp>
#include <granframe/plugin.hpp>

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace granframe {
namespace {

// Cross-plugin contract (docs/laws.md): the contact column `friction_mobilisation` holds
// gamma_t |vt| / (mu fn_contact) for overlapping frictional contacts with fn_contact > 0
// (< 1 strictly inside the Coulomb cone), kNotInCone when fn_contact <= 0 while sliding,
// and 0 for contacts not in overlap (or on a frictionless wall). The equilibrium condition
// reads it.
constexpr double kNotInCone = 1e30;

// The relaxed update's memory of a row, carried to its next step (docs/laws.md):
// h = keep ft - w gamma_t vt, 0 out of overlap.
constexpr const char* kHistoryColumns[3] = {"friction_history_x", "friction_history_y", "friction_history_z"};

// The law at one contact in overlap, for the branch-free loops: the force on i (fx, fy, fz),
// the mobilisation the contract above defines and, relaxed, the row's history h for its next
// step. Explicit: the printed law. Relaxed: the viscous force is implicit in the sliding
// velocity, ft = gamma_t vt(next step), with vt(next) predicted from this step's vt, its change
// over the last step and the change of this force, through the spheres' shared compliance
// inverse_mass (a Gershgorin bound on how a unit force moves every coupled contact); then the
// Coulomb cap. A constant vt is a fixed point at the printed force whatever the compliance.
// relax = gamma_t dt / (the integrator's viscous rate limit); inverse_mass 0 (imposed motion)
// keeps nothing and gives the printed law. trend: 1 to extrapolate vt by its last change, 0
// where the integrator's velocities are predictions already (Integrator::viscous_rate_limit < 1).
struct Friction {
  double fx, fy, fz, mobilisation, hx, hy, hz;
};

template <bool Relaxed>
inline Friction friction_at(double nx, double ny, double nz, double vx, double vy, double vz, double fn_contact,
                            double inverse_mass, double qx, double qy, double qz, double mu, double gamma_t,
                            double relax, double trend) {
  const double vn = vx * nx + vy * ny + vz * nz;
  const double sx = vx - vn * nx, sy = vy - vn * ny, sz = vz - vn * nz;
  const double speed = std::sqrt(sx * sx + sy * sy + sz * sz);
  const double coulomb = mu * simd::max(0.0, fn_contact);
  const double viscous = gamma_t * speed;
  const bool moving = speed > 0.0;
  const double at_rest_or_sliding = moving ? kNotInCone : 0.0;
  Friction r;
  r.mobilisation = coulomb > 0 ? viscous / coulomb : at_rest_or_sliding;
  if constexpr (!Relaxed) {
    const double scale = simd::min(viscous, coulomb) / speed;
    const double factor = moving ? scale : 0.0;
    r.fx = factor * sx;
    r.fy = factor * sy;
    r.fz = factor * sz;
    r.hx = r.hy = r.hz = 0.0;
  } else {
    const double a = relax * inverse_mass;  // gamma_t dt / mt of the stiffest coupled mode, bounded
    const double w = 1.0 / (1.0 + a);
    const double keep = a * w;
    // The carried part, turned into this step's tangent plane. trend 1: vt(next) extrapolated
    // from the last step's change of vt (in the history); a row with no history (new in
    // overlap) has none, and its vt counts once.
    const double qn = qx * nx + qy * ny + qz * nz;
    const double px = qx - qn * nx, py = qy - qn * ny, pz = qz - qn * nz;
    const bool first = qx == 0.0 && qy == 0.0 && qz == 0.0;
    const double take = (first ? 1.0 : 1.0 + trend) * (w * gamma_t);
    const double tx = take * sx + px, ty = take * sy + py, tz = take * sz + pz;
    const double size2 = tx * tx + ty * ty + tz * tz;
    const double cap = coulomb / std::sqrt(size2);
    const double scale = size2 > coulomb * coulomb ? cap : 1.0;
    r.fx = scale * tx;
    r.fy = scale * ty;
    r.fz = scale * tz;
    const double carry = trend * (w * gamma_t);
    r.hx = keep * r.fx - carry * sx;
    r.hy = keep * r.fy - carry * sy;
    r.hz = keep * r.fz - carry * sz;
  }
  return r;
}

class ViscousCoulomb final : public ContactLawOf<ViscousCoulomb> {
 public:
  static void declare(Declaration& d) {
    d.summary("Viscous-regularised Coulomb friction in overlap: ft = -min(gamma_t |vt|, mu max(0, fn_contact)) "
              "vt/|vt|, vt the sliding velocity at the contact point including rotation, fn_contact the "
              "elastic + damping normal force (capillary excluded). No tangential spring; nothing across a gap; "
              "frictionless walls are skipped. Fills the contact column friction_mobilisation.")
        .reference("Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006) 359, eq. (8); Schafer, Dippel, "
                   "Wolf, J. Phys. I 6 (1996) 5");
    d.real("gamma_t").unit("N*s/m").non_negative().doc("tangential viscosity");
    d.real("mu").unit("-").non_negative().doc("Coulomb friction coefficient");
    d.choice("viscous_update", {"relaxed", "explicit"})
        .def(std::string("relaxed"))
        .doc("relaxed: the viscous force gamma_t vt taken at the sliding velocity the step leads to (implicit, "
             "through the spheres' tangential compliance shared among their frictional contacts), stable at any "
             "gamma_t dt / mt; steady sliding and the Coulomb limit are the printed law's; explicit: gamma_t |vt| "
             "as printed, unstable (sign flip every step, held only by the Coulomb cap) once gamma_t dt / mt > 2");
  }

  void configure(const Params& p) override {
    gamma_t_ = p.real("gamma_t");
    mu_ = p.real("mu");
    relaxed_ = p.string("viscous_update") == "relaxed";
  }

  unsigned writes() const override { return ft_column; }

  void setup(Context& ctx) override {
    // The Coulomb threshold reads fn_contact, complete only once every elastic and damping
    // law has added its part: they must all come before this law.
    // A normal part: a law of the contact model that writes fn_contact, or any law with a
    // normal stiffness.
    auto normal_part = [](const Interaction* law) {
      const auto* model = dynamic_cast<const ContactLaw*>(law);
      return law->normal_stiffness() > 0 || (model && (model->writes() & fn_contact_column));
    };
    bool seen_self = false, elastic_before = false;
    for (auto* law : ctx.interactions) {
      if (law == this) {
        seen_self = true;
        continue;
      }
      if (!seen_self && normal_part(law)) elastic_before = true;
      if (seen_self && normal_part(law))
        throw UsageError(fmt::format("{}: {} comes after it in interactions:, but the friction threshold reads the "
                                     "elastic + damping normal force: list {} before {}",
                                     type(), law->type(), law->type(), type()));
    }
    if (!elastic_before)
      throw UsageError(fmt::format("{} needs an elastic law (e.g. elastic/linear) before it in interactions: (the "
                                   "Coulomb threshold is mu times the elastic + damping normal force)", type()));
    pair_slot_ = ctx.pairs.register_state("friction_mobilisation", 0.0);
    wall_slot_ = ctx.wall_contacts.register_state("friction_mobilisation", 0.0);
    for (int a = 0; a < 3; ++a) {
      pair_history_[a] = ctx.pairs.register_state(kHistoryColumns[a], 0.0);
      wall_history_[a] = ctx.wall_contacts.register_state(kHistoryColumns[a], 0.0);
    }
  }

  // The per-sphere compliances of the relaxed update, counted once per step number: the initial
  // force evaluation at build and the first step share step 0, so the first step reuses the
  // count of the initial evaluation (the tests' start-up transients are calibrated on it).
  void prepare(Context& ctx) override {
    if (relaxed_ && counted_step_ != ctx.step) {
      count_contacts(ctx);
      counted_step_ = ctx.step;
    }
    // The integrator says how fast a viscous force may stop a velocity without reversing it
    // (1 for half-step Verlet: mt |vt| / dt stops it in one step; less for predicted schemes):
    // the relaxed update counts its steps as that much stiffer.
    const double rate_limit = ctx.integrator ? ctx.integrator->viscous_rate_limit() : 1.0;
    relax_ = gamma_t_ * ctx.dt / rate_limit;
    // Schemes that hand the forces predicted velocities (rate limit < 1) extrapolate already.
    trend_ = rate_limit >= 1.0 ? 1.0 : 0.0;
    // The set-up's force evaluation (Context::initial_forces) is not a step of the history.
    write_history_ = relaxed_ && !ctx.initial_forces;
  }

  void rows(const Context& ctx, ContactRows& r) const {
    const bool masked = r.walls || r.applies;
    if (relaxed_) masked ? slide<true, true>(ctx, r) : slide<true, false>(ctx, r);
    else masked ? slide<false, true>(ctx, r) : slide<false, false>(ctx, r);
  }

  // Branch-free over the block: rows out of contact (and, Masked, on a frictionless wall or
  // outside the law's materials) get exactly 0 (force, mobilisation, history); a sphere with
  // compliance 0 (imposed motion) gives cap = inf or NaN, which the Coulomb cap's select ignores.
  // The reads at random (the spheres' compliances, the walls) first, into local arrays: a loop
  // with them would stay scalar; the law's loop over the arrays vectorises.
  template <bool Relaxed, bool Masked>
  void slide(const Context& ctx, ContactRows& r) const {
    constexpr std::size_t B = ContactRows::kRows;
    const std::size_t m = r.size;
    const double mu = mu_, gamma_t = gamma_t_, relax = relax_, trend = trend_;
    const bool walls = r.walls, write_history = write_history_;
    double* __restrict mobilisation = r.state(walls ? wall_slot_ : pair_slot_);
    double* __restrict history[3];
    for (int a = 0; a < 3; ++a) history[a] = r.state(walls ? wall_history_[a] : pair_history_[a]);
    alignas(64) double inverse_mass[B], keep[B];
    if constexpr (Relaxed) {
      const double* compliance = shared_compliance_.data();
      if (walls)
        for (std::size_t k = 0; k < m; ++k) inverse_mass[k] = compliance[r.i[k]] + 0.0;
      else
        for (std::size_t k = 0; k < m; ++k) inverse_mass[k] = compliance[r.i[k]] + compliance[r.j[k]];
    }
    if constexpr (Masked)
      for (std::size_t k = 0; k < m; ++k) {
        const bool on = (!walls || !ctx.domain.walls[r.j[k]].frictionless) && (!r.applies || r.applies[k]);
        keep[k] = on ? 1.0 : 0.0;
      }
    alignas(64) double q[3][B], h[3][B], mob[B], in_contact[B];
    for (int a = 0; a < 3; ++a)
      for (std::size_t k = 0; k < m; ++k) q[a][k] = Relaxed ? history[a][k] : 0.0;
    for (std::size_t k = 0; k < m; ++k) in_contact[k] = r.gap[k] < 0.0 && (!Masked || keep[k] != 0.0) ? 1.0 : 0.0;
    for (std::size_t k = 0; k < m; ++k) {
      const bool touching = in_contact[k] != 0.0;
      const Friction f = friction_at<Relaxed>(
          r.normal[0][k], r.normal[1][k], r.normal[2][k], r.velocity[0][k], r.velocity[1][k], r.velocity[2][k],
          r.fn_contact[k], Relaxed ? inverse_mass[k] : 0.0, q[0][k], q[1][k], q[2][k], mu, gamma_t, relax, trend);
      mob[k] = touching ? f.mobilisation : 0.0;
      // vt is j's motion relative to i: the friction on i drags it along vt.
      r.ft[0][k] += touching ? f.fx : 0.0;
      r.ft[1][k] += touching ? f.fy : 0.0;
      r.ft[2][k] += touching ? f.fz : 0.0;
      h[0][k] = touching ? f.hx : 0.0;
      h[1][k] = touching ? f.hy : 0.0;
      h[2][k] = touching ? f.hz : 0.0;
    }
    for (std::size_t k = 0; k < m; ++k) mobilisation[k] = mob[k];
    if (Relaxed && write_history)
      for (int a = 0; a < 3; ++a)
        for (std::size_t k = 0; k < m; ++k) history[a][k] = h[a][k];
  }

  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override {
    if (gamma_t_ <= 0) return;
    const auto& p = ctx.particles;
    // The two lightest spheres give the smallest tangential mass mt = [3.5 (1/mi + 1/mj)]^-1.
    double m1 = std::numeric_limits<double>::infinity(), m2 = m1, r1 = 0, r2 = 0;
    for (std::size_t i = 0; i < p.owned(); ++i) {
      if (p.is_fixed(static_cast<Index>(i))) continue;
      if (p.mass[i] < m1) {
        m2 = m1;
        r2 = r1;
        m1 = p.mass[i];
        r1 = p.radius[i];
      } else if (p.mass[i] < m2) {
        m2 = p.mass[i];
        r2 = p.radius[i];
      }
    }
    if (!std::isfinite(m1)) return;
    const bool pair = std::isfinite(m2);
    const double mt = 1.0 / (3.5 * (1.0 / m1 + (pair ? 1.0 / m2 : 0.0)));
    const std::string who = pair ? fmt::format("{:.3g} mm - {:.3g} mm pair", 2e3 * r1, 2e3 * r2)
                                 : fmt::format("{:.3g} mm sphere - fixed partner", 2e3 * r1);
    const double bound = 2.0 * mt / gamma_t_;
    if (relaxed_)
      out.push_back({type(),
                     fmt::format("viscous friction 2 mt/gamma_t, {} (handled: viscous_update: relaxed is implicit in the "
                                 "sliding velocity; it resolves the relaxation over mt/gamma_t = {:.3g} s only when dt is "
                                 "well below it)", who, mt / gamma_t_),
                     bound, false});
    else
      out.push_back({type(), fmt::format("explicit viscous friction 2 mt/gamma_t, {}", who), bound, true});
  }

 private:
  bool frictional(const Context& ctx, const ContactBatch& b, std::size_t c) const {
    if (b.walls && ctx.domain.walls[b.table.j[c]].frictionless) return false;
    return applies(ctx, b, c);
  }

  // Per table and row: in frictional overlap at the last count.
  static constexpr std::uint8_t kOverlap = 1;
  struct Overlaps {
    std::uint64_t generation = 0;
    std::size_t rows = 0;
    bool valid = false;
    std::vector<std::uint8_t> in;
    bool current(const ContactTable& t) const { return valid && generation == t.generation() && rows == t.size(); }
  };

  bool frictional_overlap(const Context& ctx, const ContactBatch& b, std::size_t c) const {
    return b.table.gap[c] < 0.0 && frictional(ctx, b, c);
  }

  // Per sphere: its number of frictional contacts this step (both tables) times the tangential
  // velocity change of its surface per unit impulse, 1/m + R^2/I (translation + rotation; the
  // branch is taken as R, within |gap|/2R of the mid-overlap point); 0 if its motion is imposed.
  // The counts are kept from step to step: between neighbour builds only the rows whose overlap
  // began or ended change them, a few per step in a dense packing, where counting every row
  // again would be a pass of random increments over the table.
  // Integer counts: the same compliances as a recount, for any thread count.
  void count_contacts(Context& ctx) {
    const auto& p = ctx.particles;
    const std::size_t np = p.size();
    if (unit_compliance_.size() != np) {  // 1/m + R^2/I, constant per sphere
      unit_compliance_.resize(np);
      for (std::size_t i = 0; i < np; ++i)
        unit_compliance_[i] = 1.0 / p.mass[i] + p.radius[i] * p.radius[i] / p.inertia[i];
    }
    const bool walls = acts_on_walls;
    // The compliances follow the counts: recomputed for every sphere after a recount or when a
    // sphere's motion was imposed or freed (its flags), else only for the spheres whose count
    // changed (update), which keeps a pass over the spheres, and on several threads a parallel
    // region, out of most steps.
    const bool flags_changed = !std::equal(p.flags.begin(), p.flags.end(), flags_seen_.begin(), flags_seen_.end());
    if (flags_changed) flags_seen_.assign(p.flags.begin(), p.flags.end());
    bool every_sphere = flags_changed || shared_compliance_.size() != np;
    if (z_.size() != np || !pairs_.current(ctx.pairs) || (walls && !walls_.current(ctx.wall_contacts))) {
      recount(ctx);
      every_sphere = true;
    } else {
      update(ctx, !every_sphere);
    }
    if (every_sphere) {
      shared_compliance_.resize(np);
      const int* __restrict z = z_.data();
      const std::uint8_t* __restrict flags = p.flags.data();
      const double* __restrict unit = unit_compliance_.data();
      double* __restrict compliance = shared_compliance_.data();
      const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(np);
#pragma omp parallel for schedule(static) if (n > 4096)
      for (std::ptrdiff_t i = 0; i < n; ++i)
        compliance[i] = (flags[i] & kFixed) || z[i] == 0 ? 0.0 : z[i] * unit[i];
    }
  }

  // Every row counted again: at the first step and whenever a table's rows changed.
  void recount(Context& ctx) {
    z_.assign(ctx.particles.size(), 0);
    auto count = [&](ContactTable& t, bool walls, Overlaps& o) {
      ContactBatch b{t, 0, t.size(), walls};
      o.in.resize(t.size());
      for (std::size_t c = 0; c < t.size(); ++c) {
        const bool in = frictional_overlap(ctx, b, c);
        o.in[c] = in ? kOverlap : 0;
        z_[t.i[c]] += in;
        if (!walls) z_[t.j[c]] += in;
      }
      o.generation = t.generation();
      o.rows = t.size();
      o.valid = true;
    };
    count(ctx.pairs, false, pairs_);
    if (acts_on_walls) count(ctx.wall_contacts, true, walls_);
  }

  // The rows whose overlap began or ended since the last count: found by blocks of rows (a
  // block without a change costs a vectorised comparison), applied to the counts in row order;
  // `compliances`: the changed spheres' compliances too.
  void update(Context& ctx, bool compliances) {
    // One list per thread of the scan: as many as the row shares if they are more (a test may
    // split the rows into more shares than there are threads, RunOptions::thread_split).
    const std::size_t threads = std::max<std::size_t>(omp_get_max_threads(), ctx.pairs.thread_rows.size());
    if (changed_.size() < threads) changed_.resize(threads);
    for (auto& c : changed_) c.clear();
    auto scan = [&](ContactTable& t, bool walls, Overlaps& o, std::size_t first, std::size_t last) {
      std::vector<std::uint32_t>& changed = changed_[omp_get_thread_num()];
      std::uint8_t* __restrict in = o.in.data();
      const double* __restrict gap = t.gap.data();
      if (walls || !material_filter.empty()) {
        ContactBatch b{t, 0, t.size(), walls};
        for (std::size_t c = first; c < last; ++c)
          if (frictional_overlap(ctx, b, c) != bool(in[c] & kOverlap)) {
            in[c] ^= kOverlap;
            changed.push_back(static_cast<std::uint32_t>(c));
          }
        return;
      }
      // At the widest vector level: compiled as the plugin is (x86-64 baseline), the comparison
      // of doubles into bytes stays scalar.
      simd::run(simd::level(), [&] {
        constexpr std::size_t kScan = 256;
        for (std::size_t b = first; b < last; b += kScan) {
          const std::size_t e = std::min(last, b + kScan);
          unsigned differ = 0;
          for (std::size_t c = b; c < e; ++c) differ |= unsigned(gap[c] < 0.0) ^ (in[c] & kOverlap);
          if (!differ) continue;
          for (std::size_t c = b; c < e; ++c)
            if (unsigned(gap[c] < 0.0) != (in[c] & kOverlap)) {
              in[c] ^= kOverlap;
              changed.push_back(static_cast<std::uint32_t>(c));
            }
        }
      });
    };
    ContactTable& t = ctx.pairs;
    simd::for_ranges(0, t.size(), 4096, t.thread_rows,
                     [&](std::size_t first, std::size_t last) { scan(t, false, pairs_, first, last); });
    // The threads' lists hold ascending parts of the table, in thread order.
    for (const auto& changed : changed_)
      for (const std::uint32_t c : changed) {
        const int d = pairs_.in[c] & kOverlap ? 1 : -1;
        z_[t.i[c]] += d;
        z_[t.j[c]] += d;
        if (compliances) {
          refresh_compliance(ctx.particles, t.i[c]);
          refresh_compliance(ctx.particles, t.j[c]);
        }
      }
    if (!acts_on_walls) return;
    auto& w = ctx.wall_contacts;
    changed_[0].clear();  // the serial scan writes thread 0's list
    scan(w, true, walls_, 0, w.size());
    for (const std::uint32_t c : changed_[0]) {
      z_[w.i[c]] += walls_.in[c] & kOverlap ? 1 : -1;
      if (compliances) refresh_compliance(ctx.particles, w.i[c]);
    }
  }

  // The same expression as count_contacts' loop over every sphere: the same bits.
  void refresh_compliance(const ParticleStore& p, Index i) {
    shared_compliance_[i] = (p.flags[i] & kFixed) || z_[i] == 0 ? 0.0 : z_[i] * unit_compliance_[i];
  }

  double gamma_t_ = 0, mu_ = 0;
  bool relaxed_ = true;
  // This force evaluation's constants (prepare).
  double relax_ = 0, trend_ = 1;
  bool write_history_ = false;
  int pair_slot_ = -1, wall_slot_ = -1;
  int pair_history_[3] = {-1, -1, -1}, wall_history_[3] = {-1, -1, -1};
  std::int64_t counted_step_ = -1;
  Overlaps pairs_, walls_;
  std::vector<int> z_;  // frictional contacts per sphere, both tables
  std::vector<std::uint8_t> flags_seen_;  // the spheres' flags when the compliances were computed
  std::vector<std::vector<std::uint32_t>> changed_;  // per thread: rows whose overlap began or ended
  std::vector<double> shared_compliance_;  // z (1/m + R^2/I) per sphere, 1/kg (count_contacts)
  std::vector<double> unit_compliance_;    // 1/m + R^2/I per sphere, 1/kg
};

}  // namespace
}  // namespace granframe

GRANFRAME_PLUGIN("friction", "0.1.0", [](granframe::Registry& r) {
  r.add<granframe::ViscousCoulomb>("friction/viscous_coulomb", granframe::Kind::interaction);
})
