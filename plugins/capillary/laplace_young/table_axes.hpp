// The nodes of the Laplace-Young table, shared by its generator and its interpolation: uniform
// axes, index order ratio, volume, angle, gap (the gap fastest).
#pragma once

namespace granframe::laplace_young::axes {

struct Axis {
  int nodes;
  double first, last;
  constexpr double step() const { return (last - first) / (nodes - 1); }
  constexpr double at(int k) const { return first + k * step(); }
};

inline constexpr Axis ratio{5, 1.0, 2.0};            // R_large / R_small
inline constexpr Axis log_volume{17, -3.2, 0.0};     // log10 of V / (R1 R2)^(3/2)
inline constexpr Axis angle{8, 0.0, 0.7};            // contact angle, rad (0.7: 40.1 degrees)
inline constexpr Axis gap{17, 0.0, 1.0};             // xi: D = D_rupture sin^2(pi xi / 2)

inline constexpr int force_size = ratio.nodes * log_volume.nodes * angle.nodes * gap.nodes;
inline constexpr int rupture_size = ratio.nodes * log_volume.nodes * angle.nodes;

}  // namespace granframe::laplace_young::axes
