// elastic/linear: the paper's repulsion fe = -kn·δn in overlap (Richefeu et al. 2007, eq. 2).
#include "laws.hpp"
#include <granframe/lightest_pair.hpp>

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

// min(gap, 0) instead of a branch: adds exactly 0 out of overlap.
void ElasticLinear::rows(const Context&, ContactRows& r) const {
  const double kn = kn_;
  for (std::size_t k = 0; k < r.size; ++k) r.fn_contact[k] -= kn * simd::min(r.gap[k], 0.0);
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
