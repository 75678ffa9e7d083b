// friction/viscous_coulomb: the paper's viscous-regularised Coulomb friction (Richefeu et al.
// 2006, eq. 8), ft = -min(gamma_t |vt|, mu max(0, fe + fd)) vt/|vt|, with a viscous branch that
// stays stable when the paper's gamma_t dt / mt exceeds 2 (docs/laws.md).
#include <granframe/plugin.hpp>
#include <granframe/simd.hpp>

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

// The law at one contact in overlap, for the branch-free loops: the sliding velocity (vx, vy,
// vz), the mobilisation the contract above defines, and the factor that turns the sliding
// velocity into the force on i (0 at rest). inverse_mass is the spheres' shared compliance
// (Limited only); 0 gives a cap of inf or NaN, which simd::min(viscous, cap) ignores, as a branch
// on inverse_mass > 0 would.
struct Sliding {
  double vx, vy, vz, mobilisation, factor;
};

template <bool Limited>
inline Sliding slide(double nx, double ny, double nz, double vx, double vy, double vz, double fn_contact,
                     double inverse_mass, double mu, double gamma_t, double rate_limit, double dt) {
  const double vn = vx * nx + vy * ny + vz * nz;
  Sliding r;
  r.vx = vx - vn * nx;
  r.vy = vy - vn * ny;
  r.vz = vz - vn * nz;
  const double speed = std::sqrt(r.vx * r.vx + r.vy * r.vy + r.vz * r.vz);
  const double coulomb = mu * simd::max(0.0, fn_contact);
  double viscous = gamma_t * speed;
  const bool moving = speed > 0.0;
  const double at_rest_or_sliding = moving ? kNotInCone : 0.0;
  r.mobilisation = coulomb > 0 ? viscous / coulomb : at_rest_or_sliding;
  if constexpr (Limited) viscous = simd::min(viscous, rate_limit * speed / (dt * inverse_mass));
  const double scale = simd::min(viscous, coulomb) / speed;
  r.factor = moving ? scale : 0.0;
  return r;
}

class ViscousCoulomb final : public Interaction {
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
    d.choice("viscous_update", {"limited", "explicit"})
        .def(std::string("limited"))
        .doc("limited: the viscous force never exceeds the force that stops the sliding within one step "
             "(tangential mass of both spheres, shared among their frictional contacts); explicit: gamma_t |vt| "
             "as printed, unstable (sign flip every step, held only by the Coulomb cap) once gamma_t dt / mt > 2");
  }

  void configure(const Params& p) override {
    gamma_t_ = p.real("gamma_t");
    mu_ = p.real("mu");
    limited_ = p.string("viscous_update") == "limited";
  }

  void setup(Context& ctx) override {
    // The Coulomb threshold reads fn_contact, complete only once every elastic and damping
    // law has added its part: they must all come before this law.
    bool seen_self = false, elastic_before = false;
    for (auto* law : ctx.interactions) {
      if (law == this) {
        seen_self = true;
        continue;
      }
      const bool normal_part = law->normal_stiffness() > 0 || law->type().rfind("elastic/", 0) == 0 ||
                               law->type().rfind("damping/", 0) == 0;
      if (!seen_self && law->normal_stiffness() > 0) elastic_before = true;
      if (seen_self && normal_part)
        throw UsageError(fmt::format("{}: {} comes after it in interactions:, but the friction threshold reads the "
                                     "elastic + damping normal force: list {} before {}",
                                     type(), law->type(), law->type(), type()));
    }
    if (!elastic_before)
      throw UsageError(fmt::format("{} needs an elastic law (e.g. elastic/linear) before it in interactions: (the "
                                   "Coulomb threshold is mu times the elastic + damping normal force)", type()));
    pair_slot_ = ctx.pairs.register_state("friction_mobilisation", 0.0);
    wall_slot_ = ctx.wall_contacts.register_state("friction_mobilisation", 0.0);
  }

  void compute(Context& ctx, ContactBatch& b) override {
    // Counted once per step number, at its first pass over the pair table. The initial force
    // evaluation at build and the first step share step 0, so the first step reuses the count of
    // the initial evaluation (the tests' start-up transients are calibrated on it); the list of
    // overlapping rows is only used in the pass that made it, never a stale one.
    bool listed = false;
    if (limited_ && !b.walls && counted_step_ != ctx.step) {
      listed = count_contacts(ctx);
      counted_step_ = ctx.step;
    }
    ContactTable& t = b.table;
    auto mobilisation_column = t.state(b.walls ? wall_slot_ : pair_slot_);
    const double dt = ctx.dt;
    // The integrator says how fast a viscous force may stop a velocity without reversing it
    // (1 for half-step Verlet: mt |vt| / dt stops it in one step; less for predicted schemes).
    const double rate_limit = ctx.integrator ? ctx.integrator->viscous_rate_limit() : 1.0;
    // A tight loop on raw arrays, parallel over contacts (each writes only its own row, so the
    // result does not depend on the thread count); the arithmetic is that of the law as written.
    const double* __restrict gap = t.gap.data();
    const double* __restrict normal = reinterpret_cast<const double*>(t.normal.data());
    const double* __restrict rel_v = reinterpret_cast<const double*>(t.relative_velocity.data());
    const double* __restrict fn_contact = t.fn_contact.data();
    const Index* __restrict ti = t.i.data();
    const Index* __restrict tj = t.j.data();
    const double* __restrict compliance = shared_compliance_.data();
    double* __restrict ft = reinterpret_cast<double*>(t.ft.data());
    double* __restrict mobilisation = mobilisation_column.data();
    const double mu = mu_, gamma_t = gamma_t_;
    const bool limited = limited_, walls = b.walls;
    const bool every_contact = material_filter.empty() && !walls;
    const std::ptrdiff_t begin = static_cast<std::ptrdiff_t>(b.begin), end = static_cast<std::ptrdiff_t>(b.end);
    if (every_contact) {
      // The same arithmetic branch-free (the kernel fills normal and relative velocity of every
      // candidate), selecting by the gap and the speed: a branch on the third of a dense
      // packing's candidates that are out of contact is one the predictor loses. Rows out of
      // contact or at rest get exactly 0; a sphere with compliance 0 (imposed motion) gives
      // cap = inf or NaN, which simd::min(viscous, cap) ignores, as the branch on inverse_mass > 0
      // did. Per block of rows (simd.hpp): the rows are gathered into local arrays, the law's
      // square root and three divisions run vectorised over the block, the results are stored.
      // `list`: the overlapping rows that count_contacts listed in this pass (one thread; the
      // others' mobilisation is already 0); without it, every row of the table.
      // Over the table's rows each thread takes the kernel's share (ContactTable::thread_rows).
      static const std::vector<std::size_t> list_positions;  // a list is split statically
      auto slide_rows = [&]<bool Limited>(std::size_t first, std::size_t last, const std::uint32_t* list) {
        const auto& shares = list ? list_positions : t.thread_rows;
        simd::for_shares(simd::level(), first, last, 4096, shares, [=](std::size_t b, std::size_t e) {
          constexpr std::size_t B = simd::kBlock;
          double n[3][B], v[3][B], fn[B], inverse_mass[B], f[3][B], mob[B];
          double in_contact[B];  // 1 or 0: a double select vectorises with the doubles
          const std::size_t m = e - b;
          for (std::size_t k = 0; k < m; ++k) {
            const std::size_t c = list ? list[b + k] : b + k;
            for (int a = 0; a < 3; ++a) {
              n[a][k] = normal[3 * c + a];
              v[a][k] = rel_v[3 * c + a];
            }
            fn[k] = fn_contact[c];
            inverse_mass[k] = Limited ? compliance[ti[c]] + compliance[tj[c]] : 0.0;
            in_contact[k] = list || gap[c] < 0.0 ? 1.0 : 0.0;
          }
          for (std::size_t k = 0; k < m; ++k) {
            const Sliding r = slide<Limited>(n[0][k], n[1][k], n[2][k], v[0][k], v[1][k], v[2][k], fn[k],
                                             inverse_mass[k], mu, gamma_t, rate_limit, dt);
            mob[k] = in_contact[k] != 0.0 ? r.mobilisation : 0.0;
            const double applied = in_contact[k] != 0.0 ? r.factor : 0.0;
            f[0][k] = applied * r.vx;
            f[1][k] = applied * r.vy;
            f[2][k] = applied * r.vz;
          }
          for (std::size_t k = 0; k < m; ++k) {
            const std::size_t c = list ? list[b + k] : b + k;
            mobilisation[c] = mob[k];
            for (int a = 0; a < 3; ++a) ft[3 * c + a] += f[a][k];
          }
        });
      };
      if (listed && b.begin == 0 && b.end == t.size()) slide_rows.template operator()<true>(0, n_overlapping_, overlapping_.data());
      else if (limited) slide_rows.template operator()<true>(b.begin, b.end, nullptr);
      else slide_rows.template operator()<false>(b.begin, b.end, nullptr);
      return;
    }
#pragma omp parallel for schedule(static) if (end - begin > 4096)
    for (std::ptrdiff_t c = begin; c < end; ++c) {
      mobilisation[c] = 0.0;
      if (gap[c] >= 0.0 || (!every_contact && !frictional(ctx, b, c))) continue;
      const double* n = normal + 3 * c;
      const double* v = rel_v + 3 * c;
      const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
      // j's surface relative to i's, tangential part
      const double vx = v[0] - vn * n[0], vy = v[1] - vn * n[1], vz = v[2] - vn * n[2];
      const double speed = std::sqrt(vx * vx + vy * vy + vz * vz);
      const double coulomb = mu * std::max(0.0, fn_contact[c]);
      double viscous = gamma_t * speed;
      mobilisation[c] = coulomb > 0 ? viscous / coulomb : (speed > 0 ? kNotInCone : 0.0);
      if (speed == 0.0) continue;
      if (limited) {
        // 1/mt summed over the frictional contacts of both spheres: no mode of the coupled sliding
        // velocities is over-corrected in one step (a Gershgorin bound; one contact: mt |vt| / dt).
        // Per contact alone is not enough in a packing: measured in the 8000-sphere wet packing,
        // 84 % of the contact-steps then reverse a force above mu fn / 2, as with explicit.
        const double inverse_mass = compliance[ti[c]] + (walls ? 0.0 : compliance[tj[c]]);
        if (inverse_mass > 0) viscous = std::min(viscous, rate_limit * speed / (dt * inverse_mass));
      }
      // vt is j's motion relative to i: the friction on i drags it along vt.
      const double scale = std::min(viscous, coulomb) / speed;
      double* f = ft + 3 * c;
      f[0] += scale * vx;
      f[1] += scale * vy;
      f[2] += scale * vz;
    }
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
    if (limited_)
      out.push_back({type(),
                     fmt::format("viscous friction 2 mt/gamma_t, {} (handled: viscous_update: limited stops the sliding "
                                 "within a step instead of relaxing over mt/gamma_t = {:.3g} s)", who, mt / gamma_t_),
                     bound, false});
    else
      out.push_back({type(), fmt::format("explicit viscous friction 2 mt/gamma_t, {}", who), bound, true});
  }

 private:
  bool frictional(const Context& ctx, const ContactBatch& b, std::size_t c) const {
    if (b.walls && ctx.domain.walls[b.table.j[c]].frictionless) return false;
    return applies(ctx, b, c);
  }

  // Per sphere: its number of frictional contacts this step (both tables) times the tangential
  // velocity change of its surface per unit impulse, 1/m + R^2/I (translation + rotation; the
  // branch is taken as R, within |gap|/2R of the mid-overlap point); 0 if its motion is imposed.
  // Returns whether it also listed the overlapping rows of the pair table (one thread only).
  bool count_contacts(Context& ctx) {
    bool listed = false;
    const auto& p = ctx.particles;
    const std::size_t np = p.size();
    if (unit_compliance_.size() != np) {  // 1/m + R^2/I, constant per sphere
      unit_compliance_.resize(np);
      for (std::size_t i = 0; i < np; ++i)
        unit_compliance_[i] = 1.0 / p.mass[i] + p.radius[i] * p.radius[i] / p.inertia[i];
    }
    // Counted in parallel without atomics: each thread counts its share of the contacts into its
    // own array, and the per-sphere sums of those integers do not depend on the thread count.
    const std::size_t pair_count = ctx.pairs.size() + (acts_on_walls ? ctx.wall_contacts.size() : 0);
    const int threads = pair_count > 4096 ? omp_get_max_threads() : 1;
    contacts_.resize(static_cast<std::size_t>(threads) * np);  // zeroed by the threads that fill them
    auto count = [&](ContactTable& t, bool walls, int* n_contacts) {
      if (walls && !acts_on_walls) return;
      ContactBatch b{t, 0, t.size(), walls};
      const double* gap = t.gap.data();
      const Index* ti = t.i.data();
      const Index* tj = t.j.data();
      const bool every_contact = material_filter.empty() && !walls;
      const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(t.size());
      if (every_contact && threads == 1) {
        // One thread: the same count, and the list of the overlapping rows for compute() (the
        // mobilisation of the others is 0), so that it skips the third of a dense packing's
        // candidates that are out of contact without a branch per row.
        if (overlapping_.size() < t.size()) overlapping_.resize(t.size());
        std::uint32_t* list = overlapping_.data();
        double* mobilisation = t.state(pair_slot_).data();
        std::size_t k = 0;
        for (std::ptrdiff_t c = 0; c < n; ++c) {
          const int in_contact = gap[c] < 0.0;
          n_contacts[ti[c]] += in_contact;
          n_contacts[tj[c]] += in_contact;
          mobilisation[c] = 0.0;
          list[k] = static_cast<std::uint32_t>(c);
          k += in_contact;
        }
        n_overlapping_ = k;
        listed = true;
        return;
      }
      if (every_contact) {
        // Branch-free: whether a candidate overlaps is a coin toss the predictor loses ~30 % of
        // the time in a dense packing (measured: this loop was 8 % of the dry step with the branch).
#pragma omp for schedule(static)
        for (std::ptrdiff_t c = 0; c < n; ++c) {
          const int in_contact = gap[c] < 0.0;
          n_contacts[ti[c]] += in_contact;
          n_contacts[tj[c]] += in_contact;
        }
        return;
      }
#pragma omp for schedule(static)
      for (std::ptrdiff_t c = 0; c < n; ++c) {
        if (gap[c] >= 0.0 || !frictional(ctx, b, c)) continue;
        ++n_contacts[ti[c]];
        if (!walls) ++n_contacts[tj[c]];
      }
    };
    shared_compliance_.resize(np);
    const std::ptrdiff_t n_spheres = static_cast<std::ptrdiff_t>(np);
#pragma omp parallel num_threads(threads)
    {
      for (int k = omp_get_thread_num(); k < threads; k += omp_get_num_threads())
        std::fill(contacts_.begin() + static_cast<std::ptrdiff_t>(k * np), contacts_.begin() + static_cast<std::ptrdiff_t>((k + 1) * np), 0);
      int* mine = contacts_.data() + static_cast<std::size_t>(omp_get_thread_num()) * np;
      count(ctx.pairs, false, mine);
      count(ctx.wall_contacts, true, mine);
#pragma omp for schedule(static)
      for (std::ptrdiff_t i = 0; i < n_spheres; ++i) {
        int z = 0;
        for (int k = 0; k < threads; ++k) z += contacts_[static_cast<std::size_t>(k) * np + i];
        shared_compliance_[i] = p.is_fixed(static_cast<Index>(i)) || z == 0 ? 0.0 : z * unit_compliance_[i];
      }
    }
    return listed;
  }

  double gamma_t_ = 0, mu_ = 0;
  bool limited_ = true;
  int pair_slot_ = -1, wall_slot_ = -1;
  std::vector<int> contacts_;
  std::vector<std::uint32_t> overlapping_;  // rows of the pair table in overlap (one thread only)
  std::size_t n_overlapping_ = 0;
  std::int64_t counted_step_ = -1;
  std::vector<double> shared_compliance_;  // z (1/m + R^2/I) per sphere, 1/kg (count_contacts)
  std::vector<double> unit_compliance_;    // 1/m + R^2/I per sphere, 1/kg
};

}  // namespace
}  // namespace granframe

GRANFRAME_PLUGIN("friction", "0.1.0", [](granframe::Registry& r) {
  r.add<granframe::ViscousCoulomb>("friction/viscous_coulomb", granframe::Kind::interaction);
})
