// damping/normal_viscous: fd = -2·αn·sqrt(m·kn)·δ̇n in overlap, with the dissipative sign
// (the paper prints +, which would inject energy; physics.md).
#include "laws.hpp"
#include <granframe/lightest_pair.hpp>
#include <granframe/simd.hpp>

#include <cmath>

namespace granframe::contact {

void NormalViscous::declare(Declaration& d) {
  d.summary("Viscous normal damping fd = -2 alpha_n sqrt(m kn) d(gap)/dt in overlap; kn from the "
            "elastic laws before it in the stack, m the reduced mass.")
      .reference("Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006), eq. (3); Schafer, Dippel, Wolf, J. Phys. I 6 (1996)");
  d.real("alpha_n").unit("-").non_negative().doc("damping rate (fraction of critical damping); >= 1 is overdamped");
  d.boolean("clip").def(false).doc(
      "forbid the elastic+damping force from becoming attractive (at alpha_n = 0.8 the restitution "
      "coefficient goes from 0.015 to 0.18)");
}

void NormalViscous::configure(const Params& p) {
  alpha_ = p.real("alpha_n");
  clip_ = p.boolean("clip");
}

void NormalViscous::setup(Context& ctx) {
  kn_ = 0;
  for (auto* law : ctx.interactions) {
    if (law == this) break;
    kn_ += law->normal_stiffness();
  }
  if (kn_ <= 0)
    throw UsageError("damping/normal_viscous needs an elastic law with a linear stiffness (e.g. elastic/linear) "
                     "before it in interactions:");
  if (alpha_ >= 1.0)
    ctx.log.warn("damping/normal_viscous: alpha_n = {} >= 1 is overdamped: colliding spheres do not bounce "
                 "and separate only as the spring relaxes", alpha_);
}

void NormalViscous::compute(Context& ctx, ContactBatch& b) {
  auto& t = b.table;
  const double coef = 2.0 * alpha_ * std::sqrt(kn_);
  const double* __restrict gap = t.gap.data();
  const double* __restrict normal = reinterpret_cast<const double*>(t.normal.data());
  const double* __restrict rel_v = reinterpret_cast<const double*>(t.relative_velocity.data());
  const double* __restrict reduced_mass = t.reduced_mass.data();
  double* __restrict fn = t.fn_contact.data();
  const bool clip = clip_, every_contact = material_filter.empty();
  const std::ptrdiff_t begin = static_cast<std::ptrdiff_t>(b.begin), end = static_cast<std::ptrdiff_t>(b.end);
  if (every_contact && !clip) {
    // Branch-free: the kernel fills normal and relative velocity of every candidate, and a
    // select (not a branch the predictor loses for a third of a dense packing's candidates)
    // keeps the pairs out of contact at exactly their force.
    // Each thread on the kernel's share of the rows (ContactTable::thread_rows).
    simd::for_ranges(b.begin, b.end, 4096, t.thread_rows, [=](std::size_t first, std::size_t last) {
      const double* __restrict g = gap;
      const double* __restrict nrm = normal;
      const double* __restrict rv = rel_v;
      const double* __restrict mass = reduced_mass;
      double* __restrict f = fn;
      for (std::size_t c = first; c < last; ++c) {
        const double* n = nrm + 3 * c;
        const double* v = rv + 3 * c;
        const double gap_rate = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        const double fd = -coef * std::sqrt(mass[c]) * gap_rate;
        f[c] += g[c] < 0.0 ? fd : 0.0;
      }
    });
    return;
  }
#pragma omp parallel for schedule(static) if (end - begin > 4096)
  for (std::ptrdiff_t c = begin; c < end; ++c) {
    if (gap[c] >= 0.0 || (!every_contact && !applies(ctx, b, c))) continue;
    const double* n = normal + 3 * c;
    const double* v = rel_v + 3 * c;
    const double gap_rate = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    double fd = -coef * std::sqrt(reduced_mass[c]) * gap_rate;
    if (clip && fn[c] + fd < 0.0) fd = -fn[c];
    fn[c] += fd;
  }
}

// compute()'s branch-free loop (no clip, no material filter), as a law that absorbs it must
// reproduce: fd = (-coefficient sqrt(m)) (v . n).
Interaction::NormalForm NormalViscous::normal_form() const {
  if (clip_ || !material_filter.empty()) return {};
  return {NormalForm::dashpot, 2.0 * alpha_ * std::sqrt(kn_)};
}

void NormalViscous::advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const {
  const auto lp = lightest_pair(ctx.particles);
  if (lp.reduced_mass <= 0 || kn_ <= 0) return;
  // Explicit spring-dashpot stability limit: dt < 2/omega0 (sqrt(1 + alpha^2) - alpha).
  const double omega0 = std::sqrt(kn_ / lp.reduced_mass);
  out.push_back({"damping/normal_viscous",
                 fmt::format("damped contact (alpha_n = {:g}), {}", alpha_, lp.label),
                 2.0 / omega0 * (std::sqrt(1.0 + alpha_ * alpha_) - alpha_), true});
}

}  // namespace granframe::contact
