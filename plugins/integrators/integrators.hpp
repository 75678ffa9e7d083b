// The integrators plugin's shared pieces (private to this plugin): registration of each scheme
// and the stiffest linear contact present, from which the schemes state their stability bounds.
#pragma once
#include <granframe/plugin.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace granframe::integrators {

void register_velocity_verlet(Registry& r);
void register_symplectic_euler(Registry& r);
void register_beeman(Registry& r);
void register_gear(Registry& r);

// The fastest linear contact oscillation: omega0 = sqrt(kn / m) with kn the sum of the linear
// stiffnesses of the scene's laws (an upper bound when laws are limited to some materials) and
// m the reduced mass of the two lightest spheres (the sphere's mass when there is only one).
struct StiffestContact {
  double omega0 = 0.0;  // rad/s; 0 when no law has a linear stiffness
  std::string label;    // "1 mm - 1 mm pair, kn = 1000 N/m"
};
StiffestContact stiffest_contact(const Context& ctx);

// Adds the bound dt <= factor / omega0 of a scheme on the linear spring-dashpot contact, as a
// stability bound. `factor` is the largest stable omega0·dt over damping ratios 0 <= alpha_n <= 1
// (docs/numerics.md tabulates it; the integrator cannot see alpha_n, so it takes the worst case).
void advise_linear_contact(const Context& ctx, const std::string& source, const std::string& scheme, double factor,
                           std::vector<TimestepBound>& out);

// A scheme's stability limit omega0·dt on the linear spring-dashpot, tabulated at damping
// ratios 0, 0.1, ..., 1 by tools/integrator_limits.py (growth under 1 % per step), linear in
// between; beyond alpha_n = 1 it falls as velocity Verlet's 2 / (sqrt(1 + alpha^2) + alpha), where the
// damping rate 2 alpha_n omega0 sets the limit.
using DampedLimits = std::array<double, 11>;
inline double damped_limit(const DampedLimits& table, double damping_ratio) {
  if (damping_ratio >= 1.0)
    return table[10] * (std::sqrt(2.0) + 1.0) / (std::sqrt(1.0 + damping_ratio * damping_ratio) + damping_ratio);
  const double at = 10.0 * std::max(0.0, damping_ratio);
  const int k = std::min(9, static_cast<int>(at));
  return table[k] + (at - k) * (table[k + 1] - table[k]);
}

}  // namespace granframe::integrators
