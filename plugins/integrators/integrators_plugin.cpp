// Registers the integrators plugin's schemes, and the stiffest-contact estimate their
// time-step advice shares.
#include "integrators.hpp"

#include <granframe/lightest_pair.hpp>

#include <fmt/format.h>

#include <cmath>

namespace granframe::integrators {

StiffestContact stiffest_contact(const Context& ctx) {
  double kn = 0.0;
  for (const Interaction* law : ctx.interactions) kn += law->normal_stiffness();
  const auto& p = ctx.particles;
  if (kn <= 0.0 || p.owned() == 0) return {};
  const LightestPair lp = lightest_pair(p);
  StiffestContact s;
  s.omega0 = std::sqrt(kn / lp.reduced_mass);
  s.label = fmt::format("{}, kn = {:g} N/m", lp.label, kn);
  return s;
}

void advise_linear_contact(const Context& ctx, const std::string& source, const std::string& scheme, double factor,
                           std::vector<TimestepBound>& out) {
  const StiffestContact s = stiffest_contact(ctx);
  if (s.omega0 <= 0.0) return;
  out.push_back({source, fmt::format("{} on a linear spring-dashpot contact with alpha_n <= 1 ({:.3g}/omega0), {}", scheme,
                                     factor, s.label),
                 factor / s.omega0, true});
}

}  // namespace granframe::integrators

GRANFRAME_PLUGIN("integrators", "0.2.0", [](granframe::Registry& r) {
  granframe::integrators::register_velocity_verlet(r);
  granframe::integrators::register_symplectic_euler(r);
  granframe::integrators::register_beeman(r);
  granframe::integrators::register_gear(r);
})
