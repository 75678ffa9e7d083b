// friction/viscous_coulomb: the paper's viscous-regularised Coulomb friction (Richefeu et al.
// 2006, eq. 8), ft = -min(gamma_t |vt|, mu max(0, fe + fd)) vt/|vt|, with a viscous branch that
// stays stable when the paper's gamma_t dt / mt exceeds 2 (docs/laws.md).
#include <granframe/plugin.hpp>
#include <granframe/simd.hpp>
#include <granframe/detail/simd_rows.hpp>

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

// The pair table's columns the friction pass reads and writes.
struct SlideColumns {
  const double *gap, *normal, *rel_v, *reduced_mass, *compliance;
  const Index *ti, *tj;
  double *fn_contact, *ft, *mobilisation;
  double* history[3];
};
// The block kernel's operations for eight consecutive rows at a time in AVX-512 registers:
// the columns loaded whole (three vectors hold eight rows of a three-component column), the
// law's expressions lane by lane in the scalar order (simd::min(a, b) is _mm512_min_pd(b, a),
// simd::max(0, x) is _mm512_max_pd(x, 0): the same operand returned for NaN and signed zeros),
// the results stored whole; the same bits as the block kernel (tests/unit/test_thread_determinism.cpp
// runs every level). Returns how many rows it took (whole groups of eight).
#if GRANFRAME_SIMD_ROWS
template <bool Relaxed, bool Fused>
__attribute__((target("avx512f,avx512dq,avx512vl"))) std::size_t slide_rows_avx512(
    const SlideColumns& col, std::size_t b, std::size_t m, double mu, double gamma_t, double relax, double kn,
    double dashpot, double trend, bool set_ft, bool write_history) {
  using simd::avx512::deinterleave;
  using simd::avx512::Lanes;
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), trend_v = _mm512_set1_pd(trend),
                one_and_trend = _mm512_set1_pd(1.0 + trend),
                not_in_cone = _mm512_set1_pd(kNotInCone);
  const __m512d mu_v = _mm512_set1_pd(mu), gamma_v = _mm512_set1_pd(gamma_t), relax_v = _mm512_set1_pd(relax),
                kn_v = _mm512_set1_pd(kn), damping_v = _mm512_set1_pd(-dashpot);
  std::size_t k = 0;
  for (; k + 8 <= m; k += 8) {
    const std::size_t c = b + k;
    const Lanes n = deinterleave(_mm512_loadu_pd(col.normal + 3 * c), _mm512_loadu_pd(col.normal + 3 * c + 8),
                                 _mm512_loadu_pd(col.normal + 3 * c + 16));
    const Lanes v = deinterleave(_mm512_loadu_pd(col.rel_v + 3 * c), _mm512_loadu_pd(col.rel_v + 3 * c + 8),
                                 _mm512_loadu_pd(col.rel_v + 3 * c + 16));
    const __m512d g = _mm512_loadu_pd(col.gap + c);
    const __mmask8 in_contact = _mm512_cmp_pd_mask(g, zero, _CMP_LT_OQ);
    __m512d fn;
    if constexpr (Fused) {
      const __m512d elastic = _mm512_sub_pd(zero, _mm512_mul_pd(kn_v, _mm512_min_pd(zero, g)));
      const __m512d gap_rate = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(v.x, n.x), _mm512_mul_pd(v.y, n.y)),
                                             _mm512_mul_pd(v.z, n.z));
      const __m512d fd =
          _mm512_mul_pd(_mm512_mul_pd(damping_v, _mm512_sqrt_pd(_mm512_loadu_pd(col.reduced_mass + c))), gap_rate);
      fn = _mm512_add_pd(elastic, _mm512_mask_blend_pd(in_contact, zero, fd));
    } else {
      fn = _mm512_loadu_pd(col.fn_contact + c);
    }
    // friction_at<Relaxed>, lane by lane
    const __m512d vn = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(v.x, n.x), _mm512_mul_pd(v.y, n.y)), _mm512_mul_pd(v.z, n.z));
    const __m512d sx = _mm512_sub_pd(v.x, _mm512_mul_pd(vn, n.x)), sy = _mm512_sub_pd(v.y, _mm512_mul_pd(vn, n.y)),
                  sz = _mm512_sub_pd(v.z, _mm512_mul_pd(vn, n.z));
    const __m512d speed =
        _mm512_sqrt_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(sx, sx), _mm512_mul_pd(sy, sy)), _mm512_mul_pd(sz, sz)));
    const __m512d coulomb = _mm512_mul_pd(mu_v, _mm512_max_pd(fn, zero));
    const __m512d viscous = _mm512_mul_pd(gamma_v, speed);
    const __mmask8 moving = _mm512_cmp_pd_mask(speed, zero, _CMP_GT_OQ);
    const __m512d at_rest_or_sliding = _mm512_mask_blend_pd(moving, zero, not_in_cone);
    const __mmask8 cone = _mm512_cmp_pd_mask(coulomb, zero, _CMP_GT_OQ);
    const __m512d mobilisation = _mm512_mask_blend_pd(cone, at_rest_or_sliding, _mm512_div_pd(viscous, coulomb));
    Lanes f;
    if constexpr (!Relaxed) {
      const __m512d scale = _mm512_div_pd(_mm512_min_pd(coulomb, viscous), speed);
      const __m512d applied = _mm512_maskz_mov_pd(static_cast<__mmask8>(moving & in_contact), scale);
      f = Lanes{_mm512_mul_pd(applied, sx), _mm512_mul_pd(applied, sy), _mm512_mul_pd(applied, sz)};
    } else {
      const __m512d inverse_mass = _mm512_add_pd(
          _mm512_i32gather_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(col.ti + c)), col.compliance, 8),
          _mm512_i32gather_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(col.tj + c)), col.compliance, 8));
      const __m512d a = _mm512_mul_pd(relax_v, inverse_mass);
      const __m512d w = _mm512_div_pd(one, _mm512_add_pd(one, a));
      const __m512d keep = _mm512_mul_pd(a, w);
      const __m512d qx = _mm512_loadu_pd(col.history[0] + c), qy = _mm512_loadu_pd(col.history[1] + c),
                    qz = _mm512_loadu_pd(col.history[2] + c);
      const __m512d qn = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(qx, n.x), _mm512_mul_pd(qy, n.y)), _mm512_mul_pd(qz, n.z));
      const __m512d px = _mm512_sub_pd(qx, _mm512_mul_pd(qn, n.x)), py = _mm512_sub_pd(qy, _mm512_mul_pd(qn, n.y)),
                    pz = _mm512_sub_pd(qz, _mm512_mul_pd(qn, n.z));
      const __mmask8 first = _mm512_cmp_pd_mask(qx, zero, _CMP_EQ_OQ) & _mm512_cmp_pd_mask(qy, zero, _CMP_EQ_OQ) &
                             _mm512_cmp_pd_mask(qz, zero, _CMP_EQ_OQ);
      const __m512d take = _mm512_mul_pd(_mm512_mask_blend_pd(first, one_and_trend, one), _mm512_mul_pd(w, gamma_v));
      const __m512d tx = _mm512_add_pd(_mm512_mul_pd(take, sx), px), ty = _mm512_add_pd(_mm512_mul_pd(take, sy), py),
                    tz = _mm512_add_pd(_mm512_mul_pd(take, sz), pz);
      const __m512d size2 =
          _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(tx, tx), _mm512_mul_pd(ty, ty)), _mm512_mul_pd(tz, tz));
      const __m512d cap = _mm512_div_pd(coulomb, _mm512_sqrt_pd(size2));
      const __mmask8 over = _mm512_cmp_pd_mask(size2, _mm512_mul_pd(coulomb, coulomb), _CMP_GT_OQ);
      const __m512d scale = _mm512_mask_blend_pd(over, one, cap);
      f = Lanes{_mm512_maskz_mov_pd(in_contact, _mm512_mul_pd(scale, tx)),
                _mm512_maskz_mov_pd(in_contact, _mm512_mul_pd(scale, ty)),
                _mm512_maskz_mov_pd(in_contact, _mm512_mul_pd(scale, tz))};
      const __m512d carry = _mm512_mul_pd(trend_v, _mm512_mul_pd(w, gamma_v));
      if (write_history) _mm512_storeu_pd(col.history[0] + c, _mm512_maskz_mov_pd(in_contact, _mm512_sub_pd(_mm512_mul_pd(keep, f.x), _mm512_mul_pd(carry, sx))));
      if (write_history) _mm512_storeu_pd(col.history[1] + c, _mm512_maskz_mov_pd(in_contact, _mm512_sub_pd(_mm512_mul_pd(keep, f.y), _mm512_mul_pd(carry, sy))));
      if (write_history) _mm512_storeu_pd(col.history[2] + c, _mm512_maskz_mov_pd(in_contact, _mm512_sub_pd(_mm512_mul_pd(keep, f.z), _mm512_mul_pd(carry, sz))));
    }
    _mm512_storeu_pd(col.mobilisation + c, _mm512_maskz_mov_pd(in_contact, mobilisation));
    // ft += f, added in the column's own layout: the same sums element by element (set_ft: to
    // 0.0, the cleared column's value, without reading it).
    double rows[24];
    simd::avx512::store_rows(rows, f);
    for (int q = 0; q < 3; ++q)
      _mm512_storeu_pd(col.ft + 3 * c + 8 * q,
                       _mm512_add_pd(set_ft ? zero : _mm512_loadu_pd(col.ft + 3 * c + 8 * q), _mm512_loadu_pd(rows + 8 * q)));
    if constexpr (Fused) _mm512_storeu_pd(col.fn_contact + c, fn);
  }
  return k;
}
#else
template <bool Relaxed, bool Fused>
std::size_t slide_rows_avx512(const SlideColumns&, std::size_t, std::size_t, double, double, double, double, double,
                              double, bool, bool) {
  return 0;  // no AVX-512 forms in this build: the block kernel takes every row
}
#endif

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
    d.choice("viscous_update", {"relaxed", "explicit"})
        .def(std::string("relaxed"))
        .doc("relaxed: the viscous force gamma_t vt taken at the sliding velocity the step leads to (implicit, "
             "through the spheres' tangential compliance shared among their frictional contacts), stable at any "
             "gamma_t dt / mt; steady sliding and the Coulomb limit are the printed law's; explicit: gamma_t |vt| "
             "as printed, unstable (sign flip every step, held only by the Coulomb cap) once gamma_t dt / mt > 2");
    d.choice("loop", {"auto", "overlapping", "every_row"})
        .def(std::string("auto"))
        .doc("performance only, the same numbers: with one thread, whether the pass visits only the rows in "
             "overlap, through their list (overlapping), or every candidate row (every_row); auto: the list when "
             "fewer than 35 % of the rows are in overlap at AVX-512, 60 % at AVX2, 75 % without vector "
             "instructions, decided at each neighbour rebuild. Several threads always take every row of their share");
    d.boolean("absorb").def(true).doc(
        "compute the linear elastic and damping laws before it (elastic/linear, damping/normal_viscous, with "
        "only capillary laws besides them) in its own pass over the pair table: the same forces, bit for bit, "
        "one pass over the contact columns instead of three; false: each law its own pass");
  }

  void configure(const Params& p) override {
    gamma_t_ = p.real("gamma_t");
    mu_ = p.real("mu");
    relaxed_ = p.string("viscous_update") == "relaxed";
    absorb_ = p.boolean("absorb");
    const std::string loop = p.string("loop");
    loop_ = loop == "overlapping" ? Loop::overlapping : loop == "every_row" ? Loop::every_row : Loop::automatic;
  }

  // The stack before it may be one linear spring followed by one linear dashpot, besides laws
  // that leave fn_contact alone (capillary): then fn_contact is 0 before the spring, and this
  // law computes both in its loop, in their order and with their expressions (normal_form),
  // instead of reading fn_contact after their two passes. Walls: they run as usual.
  std::uint64_t absorb(const Context& ctx, std::span<Interaction* const> earlier) override {
    fused_ = false;
    if (!absorb_ || !material_filter.empty()) return 0;
    int spring = -1, dashpot = -1;
    for (std::size_t k = 0; k < earlier.size(); ++k) {
      const NormalForm f = earlier[k]->normal_form();
      if (f.kind == NormalForm::none) continue;
      if (f.kind == NormalForm::spring && spring < 0 && dashpot < 0) {
        spring = static_cast<int>(k);
        spring_kn_ = f.coefficient;
      } else if (f.kind == NormalForm::dashpot && spring >= 0 && dashpot < 0) {
        dashpot = static_cast<int>(k);
        dashpot_coefficient_ = f.coefficient;
      } else {
        return 0;
      }
    }
    if (spring < 0 || dashpot < 0) return 0;
    fused_ = true;
    return std::uint64_t{1} << spring | std::uint64_t{1} << dashpot;
  }

  // ft, and fn_contact where it computes the spring and the dashpot (absorb).
  unsigned force_columns() const override { return ft_column | (fused_ ? fn_contact_column : 0u); }
  // Its pass over every row sets ft (and fn_contact, fused) on each of them: it takes them from
  // the kernel when it expects that pass this step. A recount that turns to the list of the rows
  // in overlap (which leaves the others alone) clears them itself (compute).
  unsigned take_force_columns(const Context& ctx, unsigned may) override {
    taken_ = 0;
    if (!material_filter.empty() || (lists(ctx) && list_kept_)) return 0;
    taken_ = may & force_columns();
    return taken_;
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
    for (int a = 0; a < 3; ++a) {
      pair_history_[a] = ctx.pairs.register_state(kHistoryColumns[a], 0.0);
      wall_history_[a] = ctx.wall_contacts.register_state(kHistoryColumns[a], 0.0);
    }
  }

  void compute(Context& ctx, ContactBatch& b) override {
    // Counted once per step number, at its first pass over the pair table. The initial force
    // evaluation at build and the first step share step 0, so the first step reuses the count of
    // the initial evaluation (the tests' start-up transients are calibrated on it); the list of
    // overlapping rows is only used in the pass that brought it up to date, never a stale one.
    // Without the relaxed update the counts serve only the list: once a recount decided against
    // it, they are taken again only when the table changes (which decides again).
    bool listed = false;
    const bool count_for_list = lists(ctx) && (list_kept_ || !pairs_.current(ctx.pairs) || !may_list_kept_);
    if (!b.walls && counted_step_ != ctx.step && (relaxed_ || count_for_list)) {
      listed = count_contacts(ctx);
      counted_step_ = ctx.step;
    }
    ContactTable& t = b.table;
    auto mobilisation_column = t.state(b.walls ? wall_slot_ : pair_slot_);
    double* __restrict history[3];
    for (int a = 0; a < 3; ++a) history[a] = t.state(b.walls ? wall_history_[a] : pair_history_[a]).data();
    const double dt = ctx.dt;
    // The integrator says how fast a viscous force may stop a velocity without reversing it
    // (1 for half-step Verlet: mt |vt| / dt stops it in one step; less for predicted schemes):
    // the relaxed update counts its steps as that much stiffer.
    const double rate_limit = ctx.integrator ? ctx.integrator->viscous_rate_limit() : 1.0;
    const double relax = gamma_t_ * dt / rate_limit;
    // Schemes that hand the forces predicted velocities (rate limit < 1) extrapolate already.
    const double trend = rate_limit >= 1.0 ? 1.0 : 0.0;
    // The set-up's force evaluation (Context::initial_forces) is not a step of the history.
    const bool write_history = relaxed_ && !ctx.initial_forces;
    // A tight loop on raw arrays, parallel over contacts (each writes only its own row, so the
    // result does not depend on the thread count); the arithmetic is that of the law as written.
    const double* __restrict gap = t.gap.data();
    const double* __restrict normal = reinterpret_cast<const double*>(t.normal.data());
    const double* __restrict rel_v = reinterpret_cast<const double*>(t.relative_velocity.data());
    double* __restrict fn_contact = t.fn_contact.data();
    const double* __restrict reduced_mass = t.reduced_mass.data();
    const Index* __restrict ti = t.i.data();
    const Index* __restrict tj = t.j.data();
    const double* __restrict compliance = shared_compliance_.data();
    double* __restrict ft = reinterpret_cast<double*>(t.ft.data());
    double* __restrict mobilisation = mobilisation_column.data();
    const double mu = mu_, gamma_t = gamma_t_, kn = spring_kn_, dashpot = dashpot_coefficient_;
    const bool relaxed = relaxed_, walls = b.walls;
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
      // `list`: the rows in overlap that count_contacts keeps (one thread; the others'
      // mobilisation is already 0), and those that left overlap since the list was last
      // compacted (they get 0 like any row out of contact); without it, every row of the table.
      // Over the table's rows each thread takes the kernel's share (ContactTable::thread_rows).
      static const std::vector<std::size_t> list_positions;  // a list is split statically
      // `Fused`: the spring and the dashpot this law absorbed (absorb) computed here first, in
      // their expressions and order, from fn_contact = 0: fn = 0 - kn min(gap, 0), then
      // fn += gap < 0 ? (-c sqrt(m)) (v . n) : 0; the rows it does not visit (not listed: out
      // of overlap) keep the 0 the kernel wrote, which is also what the two laws leave there.
      const unsigned taken = walls ? 0u : taken_;
      auto slide_rows = [&]<bool Relaxed, bool Fused>(std::size_t first, std::size_t last, const std::uint32_t* list) {
        const auto& shares = list ? list_positions : t.thread_rows;
        const bool set_ft = !list && (taken & ft_column);
        const bool wide = simd::level() == simd::Level::avx512;  // normal and rel_v by simd_rows.hpp
        const SlideColumns columns{gap,        normal, rel_v, reduced_mass, compliance,  ti,         tj,
                                   fn_contact, ft,     mobilisation, {history[0], history[1], history[2]}};
        simd::for_shares(simd::level(), first, last, 4096, shares, [=](std::size_t b, std::size_t e) {
          constexpr std::size_t B = simd::kBlock;
          double n[3][B], v[3][B], fn[B], inverse_mass[B], f[3][B], mob[B], g[B], mass[B], q[3][B], h[3][B];
          double in_contact[B];  // 1 or 0: a double select vectorises with the doubles
          // Consecutive rows at AVX-512: whole groups of eight in registers; the rest below.
          if (wide && !list) {
            const std::size_t done =
                slide_rows_avx512<Relaxed, Fused>(columns, b, e - b, mu, gamma_t, relax, kn, dashpot, trend, set_ft,
                                                  write_history);
            b += done;
            if (b == e) return;
          }
          const std::size_t m = e - b;
          if (wide) {
            simd::gather_rows3_avx512(normal, list, b, m, n);
            simd::gather_rows3_avx512(rel_v, list, b, m, v);
          } else {  // both columns in one loop, which beats two gather_rows3 passes at AVX2
            for (std::size_t k = 0; k < m; ++k) {
              const std::size_t c = list ? list[b + k] : b + k;
              for (int a = 0; a < 3; ++a) {
                n[a][k] = normal[3 * c + a];
                v[a][k] = rel_v[3 * c + a];
              }
            }
          }
          for (std::size_t k = 0; k < m; ++k) {
            const std::size_t c = list ? list[b + k] : b + k;
            if constexpr (Fused) {
              g[k] = gap[c];
              mass[k] = reduced_mass[c];
            } else {
              fn[k] = fn_contact[c];
            }
            inverse_mass[k] = Relaxed ? compliance[ti[c]] + compliance[tj[c]] : 0.0;
            for (int a = 0; a < 3; ++a) q[a][k] = Relaxed ? history[a][c] : 0.0;
            in_contact[k] = gap[c] < 0.0 ? 1.0 : 0.0;  // a listed row may have left overlap
          }
          if constexpr (Fused)
            for (std::size_t k = 0; k < m; ++k) {
              const double elastic = 0.0 - kn * simd::min(g[k], 0.0);
              const double gap_rate = v[0][k] * n[0][k] + v[1][k] * n[1][k] + v[2][k] * n[2][k];
              const double fd = -dashpot * std::sqrt(mass[k]) * gap_rate;
              fn[k] = elastic + (g[k] < 0.0 ? fd : 0.0);
            }
          for (std::size_t k = 0; k < m; ++k) {
            const Friction r = friction_at<Relaxed>(n[0][k], n[1][k], n[2][k], v[0][k], v[1][k], v[2][k], fn[k],
                                                    inverse_mass[k], q[0][k], q[1][k], q[2][k], mu, gamma_t, relax,
                                                    trend);
            const bool touching = in_contact[k] != 0.0;
            mob[k] = touching ? r.mobilisation : 0.0;
            f[0][k] = touching ? r.fx : 0.0;
            f[1][k] = touching ? r.fy : 0.0;
            f[2][k] = touching ? r.fz : 0.0;
            h[0][k] = touching ? r.hx : 0.0;
            h[1][k] = touching ? r.hy : 0.0;
            h[2][k] = touching ? r.hz : 0.0;
          }
          for (std::size_t k = 0; k < m; ++k) {
            const std::size_t c = list ? list[b + k] : b + k;
            mobilisation[c] = mob[k];
            if (set_ft)
              for (int a = 0; a < 3; ++a) ft[3 * c + a] = 0.0 + f[a][k];
            else
              for (int a = 0; a < 3; ++a) ft[3 * c + a] += f[a][k];
            if (Relaxed && write_history)
              for (int a = 0; a < 3; ++a) history[a][c] = h[a][k];
            if constexpr (Fused) fn_contact[c] = fn[k];
          }
        });
      };
      const bool whole = listed && b.begin == 0 && b.end == t.size();
      const std::uint32_t* list = whole ? listed_.data() : nullptr;
      // Columns taken from the kernel (take_force_columns) are set on every row, or, when the
      // pass runs over the list after all, cleared here first as the kernel would have.
      if (list && (taken & fn_contact_column)) std::fill(t.fn_contact.begin(), t.fn_contact.end(), 0.0);
      if (list && (taken & ft_column)) std::fill(t.ft.begin(), t.ft.end(), Vec3::Zero());
      const std::size_t first = whole ? 0 : b.begin, last = whole ? listed_.size() : b.end;
      const bool fused = fused_ && !walls;
      if (relaxed && fused) slide_rows.template operator()<true, true>(first, last, list);
      else if (relaxed) slide_rows.template operator()<true, false>(first, last, list);
      else if (fused) slide_rows.template operator()<false, true>(first, last, list);
      else slide_rows.template operator()<false, false>(first, last, list);
      return;
    }
#pragma omp parallel for schedule(static) if (end - begin > 4096)
    for (std::ptrdiff_t c = begin; c < end; ++c) {
      mobilisation[c] = 0.0;
      const double q[3] = {history[0][c], history[1][c], history[2][c]};
      if (gap[c] >= 0.0 || (!every_contact && !frictional(ctx, b, c))) {
        if (write_history)
          for (int a = 0; a < 3; ++a) history[a][c] = 0.0;
        continue;
      }
      const double* n = normal + 3 * c;
      const double* v = rel_v + 3 * c;
      const double inverse_mass = relaxed ? compliance[ti[c]] + (walls ? 0.0 : compliance[tj[c]]) : 0.0;
      const Friction r = relaxed ? friction_at<true>(n[0], n[1], n[2], v[0], v[1], v[2], fn_contact[c], inverse_mass,
                                                      q[0], q[1], q[2], mu, gamma_t, relax, trend)
                                 : friction_at<false>(n[0], n[1], n[2], v[0], v[1], v[2], fn_contact[c], 0.0, 0.0,
                                                       0.0, 0.0, mu, gamma_t, relax, 0.0);
      mobilisation[c] = r.mobilisation;
      // vt is j's motion relative to i: the friction on i drags it along vt.
      double* f = ft + 3 * c;
      f[0] += r.fx;
      f[1] += r.fy;
      f[2] += r.fz;
      if (write_history) {
        history[0][c] = r.hx;
        history[1][c] = r.hy;
        history[2][c] = r.hz;
      }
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

  // Whether the friction loop may run over a list of the rows in overlap: one thread and no
  // material filter (several threads follow the kernel's row shares over every row instead).
  // Whether it does is decided at each recount (listing_pays).
  bool lists(const Context& ctx) const {
    return material_filter.empty() && (ctx.pairs.size() <= 4096 || omp_get_max_threads() == 1);
  }

  // The list saves the rows out of overlap but reads the others through it, one at a time; over
  // every row the block kernel loads whole rows (simd_rows.hpp) and stores them contiguously,
  // at AVX-512 eight rows at a time in registers (slide_rows_avx512). A listed row costs more
  // than a row of the whole-table loop, the more so the wider the vectors, so the list pays
  // only below a share of rows in overlap that falls with the level: the break-evens below
  // (docs/performance.md, "The fused force pass").
  bool listing_pays(std::size_t overlapping, std::size_t rows) const {
    if (loop_ != Loop::automatic) return loop_ == Loop::overlapping;
    const simd::Level level = simd::level();
    const double break_even = level == simd::Level::avx512 ? 0.35 : level == simd::Level::avx2 ? 0.6 : 0.75;
    return double(overlapping) < break_even * double(rows);
  }

  // Per table and row: in frictional overlap at the last count; in the pair table's list.
  static constexpr std::uint8_t kOverlap = 1, kListed = 2;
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
  // Returns whether the friction loop runs over the list of the pair table's rows in overlap,
  // brought up to date here (lists(), listing_pays()).
  bool count_contacts(Context& ctx) {
    const auto& p = ctx.particles;
    const std::size_t np = p.size();
    if (unit_compliance_.size() != np) {  // 1/m + R^2/I, constant per sphere
      unit_compliance_.resize(np);
      for (std::size_t i = 0; i < np; ++i)
        unit_compliance_[i] = 1.0 / p.mass[i] + p.radius[i] * p.radius[i] / p.inertia[i];
    }
    const bool walls = acts_on_walls;
    const bool may_list = lists(ctx);
    // The compliances follow the counts: recomputed for every sphere after a recount or when a
    // sphere's motion was imposed or freed (its flags), else only for the spheres whose count
    // changed (update), which keeps a pass over the spheres, and on several threads a parallel
    // region, out of most steps.
    const bool flags_changed = !std::equal(p.flags.begin(), p.flags.end(), flags_seen_.begin(), flags_seen_.end());
    if (flags_changed) flags_seen_.assign(p.flags.begin(), p.flags.end());
    bool every_sphere = flags_changed || shared_compliance_.size() != np;
    if (z_.size() != np || !pairs_.current(ctx.pairs) || (walls && !walls_.current(ctx.wall_contacts)) || may_list != may_list_kept_) {
      recount(ctx, may_list);
      every_sphere = true;
    } else {
      update(ctx, list_kept_, relaxed_ && !every_sphere);
    }
    if (relaxed_ && every_sphere) {
      shared_compliance_.resize(np);
      const int* __restrict z = z_.data();
      const std::uint8_t* __restrict flags = p.flags.data();
      const double* __restrict unit = unit_compliance_.data();
      double* __restrict compliance = shared_compliance_.data();
      const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(np);
#pragma omp parallel for schedule(static) if (!may_list && n > 4096)
      for (std::ptrdiff_t i = 0; i < n; ++i)
        compliance[i] = (flags[i] & kFixed) || z[i] == 0 ? 0.0 : z[i] * unit[i];
    }
    return list_kept_;
  }

  // Every row counted again: at the first step and whenever a table's rows changed; and whether
  // the loop runs over the list until the next recount (may_list: lists()).
  void recount(Context& ctx, bool may_list) {
    z_.assign(ctx.particles.size(), 0);
    auto count = [&](ContactTable& t, bool walls, Overlaps& o) {
      ContactBatch b{t, 0, t.size(), walls};
      o.in.resize(t.size());
      std::size_t overlapping = 0;
      for (std::size_t c = 0; c < t.size(); ++c) {
        const bool in = frictional_overlap(ctx, b, c);
        o.in[c] = in ? kOverlap : 0;
        z_[t.i[c]] += in;
        if (!walls) z_[t.j[c]] += in;
        overlapping += in;
      }
      o.generation = t.generation();
      o.rows = t.size();
      o.valid = true;
      return overlapping;
    };
    const std::size_t overlapping = count(ctx.pairs, false, pairs_);
    if (acts_on_walls) count(ctx.wall_contacts, true, walls_);
    may_list_kept_ = may_list;
    const bool was_listed = list_kept_;
    list_kept_ = may_list && listing_pays(overlapping, ctx.pairs.size());
    if (may_list && (list_kept_ != was_listed || !loop_logged_)) {
      ctx.log.debug("{}: one thread, {} of {} pair rows in overlap: its pass takes {}", type(), overlapping,
                   ctx.pairs.size(), list_kept_ ? "the list of those in overlap" : "every row");
      loop_logged_ = true;
    }
    if (list_kept_) {
      // Rows out of overlap are not visited by the listed loop: their mobilisation is set here,
      // and again for each row when its overlap ends.
      auto mobilisation = ctx.pairs.state(pair_slot_);
      std::fill(mobilisation.begin(), mobilisation.end(), 0.0);
      // Rows not listed keep no history: a row that left overlap since the last step is not
      // visited again, and must enter overlap anew as a row without a past.
      for (int a = 0; a < 3; ++a) {
        auto history = ctx.pairs.state(pair_history_[a]);
        for (std::size_t c = 0; c < history.size(); ++c)
          if (!(pairs_.in[c] & kOverlap)) history[c] = 0.0;
      }
      compact_list();
    }
  }

  void compact_list() {
    std::uint8_t* in = pairs_.in.data();
    listed_.resize(pairs_.in.size());
    std::size_t k = 0;
    for (std::size_t c = 0; c < pairs_.in.size(); ++c) {
      const std::uint8_t overlap = in[c] & kOverlap;
      in[c] = overlap ? kOverlap | kListed : 0;
      listed_[k] = static_cast<std::uint32_t>(c);
      k += overlap;
    }
    listed_.resize(k);
    left_listed_ = 0;
  }

  // The rows whose overlap began or ended since the last count: found by blocks of rows (a
  // block without a change costs a vectorised comparison), applied to the counts in row order;
  // `compliances`: the changed spheres' compliances too.
  void update(Context& ctx, bool list, bool compliances) {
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
    simd::for_ranges(0, t.size(), list ? t.size() : 4096, t.thread_rows,
                     [&](std::size_t first, std::size_t last) { scan(t, false, pairs_, first, last); });
    auto mobilisation = t.state(pair_slot_);
    // The threads' lists hold ascending parts of the table, in thread order.
    for (const auto& changed : changed_)
      for (const std::uint32_t c : changed) {
        std::uint8_t& in = pairs_.in[c];
        const int d = in & kOverlap ? 1 : -1;
        z_[t.i[c]] += d;
        z_[t.j[c]] += d;
        if (compliances) {
          refresh_compliance(ctx.particles, t.i[c]);
          refresh_compliance(ctx.particles, t.j[c]);
        }
        if (!list) continue;
        if (d < 0) {  // stays listed, computed as out of contact, until the list is compacted
          mobilisation[c] = 0.0;
          ++left_listed_;
        } else if (in & kListed) {  // back in overlap before the list was compacted
          --left_listed_;
        } else {
          in |= kListed;
          listed_.push_back(c);
        }
      }
    if (list && left_listed_ > listed_.size() / 16 + 64) compact_list();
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
  bool absorb_ = true, fused_ = false;                     // absorb: this step's decision
  unsigned taken_ = 0;  // this step's force columns taken from the kernel (take_force_columns)
  double spring_kn_ = 0, dashpot_coefficient_ = 0;        // the absorbed laws' normal_form()
  int pair_slot_ = -1, wall_slot_ = -1;
  int pair_history_[3] = {-1, -1, -1}, wall_history_[3] = {-1, -1, -1};
  std::int64_t counted_step_ = -1;
  Overlaps pairs_, walls_;
  std::vector<int> z_;  // frictional contacts per sphere, both tables
  std::vector<std::uint8_t> flags_seen_;  // the spheres' flags when the compliances were computed
  std::vector<std::vector<std::uint32_t>> changed_;  // per thread: rows whose overlap began or ended
  // The pair table's rows in overlap (lists()): those that left it stay until the list is
  // compacted, computed as any row out of contact.
  std::vector<std::uint32_t> listed_;
  std::size_t left_listed_ = 0;
  bool list_kept_ = false, may_list_kept_ = false;  // at the last recount: listed; lists()
  enum class Loop { automatic, overlapping, every_row } loop_ = Loop::automatic;
  bool loop_logged_ = false;
  std::vector<double> shared_compliance_;  // z (1/m + R^2/I) per sphere, 1/kg (count_contacts)
  std::vector<double> unit_compliance_;    // 1/m + R^2/I per sphere, 1/kg
};

}  // namespace
}  // namespace granframe

GRANFRAME_PLUGIN("friction", "0.1.0", [](granframe::Registry& r) {
  r.add<granframe::ViscousCoulomb>("friction/viscous_coulomb", granframe::Kind::interaction);
})
