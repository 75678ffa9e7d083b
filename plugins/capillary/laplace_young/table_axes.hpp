// The nodes of the Laplace-Young table, shared by its generator and its interpolation: uniform
// axes, index order ratio, volume, angle, gap (the gap fastest).
#pragma once

#include <cmath>

namespace granframe::laplace_young::axes {

struct Axis {
  int nodes;
  double first, last;
  constexpr double step() const { return (last - first) / (nodes - 1); }
  constexpr double at(int k) const { return first + k * step(); }
};

// rho = sqrt(log2(R_large / R_small)), 0 ... 1 for size ratios 1 ... 2: the rupture gap turns
// from flat (equal spheres, where asymmetric bridges branch off) to falling within a few percent
// of size ratio, which nodes uniform in the ratio miss (0.8 % of error at 1.1).
inline constexpr Axis ratio{9, 0.0, 1.0};
inline constexpr Axis log_volume{17, -3.2, 0.0};     // log10 of V / (R1 R2)^(3/2)
inline constexpr Axis angle{8, 0.0, 0.7};            // contact angle, rad (0.7: 40.1 degrees)
inline constexpr Axis gap{17, 0.0, 1.0};             // xi: D = D_rupture sin^2(pi xi / 2)

inline constexpr int force_size = ratio.nodes * log_volume.nodes * angle.nodes * gap.nodes;
inline constexpr int rupture_size = ratio.nodes * log_volume.nodes * angle.nodes;

inline double ratio_coordinate(double size_ratio) { return std::sqrt(std::log2(size_ratio)); }
inline double size_ratio_at(int k) { return std::exp2(ratio.at(k) * ratio.at(k)); }
inline constexpr double largest_size_ratio = 2.0;

}  // namespace granframe::laplace_young::axes
