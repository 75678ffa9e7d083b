// elastic/linear: the paper's repulsion fe = -kn·δn in overlap (Richefeu et al. 2007, eq. 2).
#include "laws.hpp"
#include <granframe/lightest_pair.hpp>
#include <granframe/simd.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace granframe::contact {

void ElasticLinear::declare(Declaration& d) {
  d.summary("Linear elastic normal repulsion fe = -kn * gap while the spheres overlap.")
      .reference("Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006), eq. (2)");
  d.real("kn").unit("N/m").positive().doc("normal stiffness");
}

void ElasticLinear::configure(const Params& p) { kn_ = p.real("kn"); }

// The first law to write fn_contact sets every row when no material filter leaves rows out.
unsigned ElasticLinear::take_force_columns(const Context&, unsigned may) {
  takes_fn_ = material_filter.empty() && (may & fn_contact_column);
  return takes_fn_ ? fn_contact_column : 0u;
}

void ElasticLinear::compute(Context& ctx, ContactBatch& b) {
  auto& t = b.table;
  const double* __restrict gap = t.gap.data();
  double* __restrict fn = t.fn_contact.data();
  const double kn = kn_;
  const std::ptrdiff_t begin = static_cast<std::ptrdiff_t>(b.begin), end = static_cast<std::ptrdiff_t>(b.end);
  if (material_filter.empty()) {
    // min(gap, 0) instead of a branch: the loop vectorises, and adds exactly 0 out of overlap.
    // Each thread on the kernel's share of the rows (ContactTable::thread_rows). Taken from the
    // kernel (take_force_columns), the column is set as 0.0 - ...: the bits of the sum.
    const bool set = takes_fn_ && !b.walls;
    simd::for_ranges(b.begin, b.end, 4096, t.thread_rows, [=](std::size_t first, std::size_t last) {
      const double* __restrict g = gap;
      double* __restrict f = fn;
      if (set)
        for (std::size_t c = first; c < last; ++c) f[c] = 0.0 - kn * simd::min(g[c], 0.0);
      else
        for (std::size_t c = first; c < last; ++c) f[c] -= kn * simd::min(g[c], 0.0);
    });
    return;
  }
  for (std::ptrdiff_t c = begin; c < end; ++c) {
    if (gap[c] >= 0.0 || !applies(ctx, b, c)) continue;
    fn[c] -= kn * gap[c];
  }
}

// compute() on every pair without a material filter, as a law that absorbs it must reproduce.
Interaction::NormalForm ElasticLinear::normal_form() const {
  return material_filter.empty() ? NormalForm{NormalForm::spring, kn_} : NormalForm{};
}

void ElasticLinear::advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const {
  const auto lp = lightest_pair(ctx.particles);
  if (lp.reduced_mass <= 0) return;
  const double omega0 = std::sqrt(kn_ / lp.reduced_mass);
  out.push_back({"elastic/linear", "undamped contact oscillation, " + lp.label, 2.0 / omega0, true});
  // Resolving a collision needs ~20 steps per contact duration pi/omega0 (docs/laws.md).
  out.push_back({"elastic/linear", "20 steps per contact duration, " + lp.label, std::numbers::pi / omega0 / 20.0, false});
}

}  // namespace granframe::contact
