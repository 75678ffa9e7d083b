// generate: random — non-overlapping random sequential placement of a polydisperse mix.
#include "generators.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <unordered_map>

namespace granframe::generators {

void RandomGenerator::declare(Declaration& d) {
  d.summary("Random sequential placement without overlap of `count` spheres in a box (a gas to be compacted); "
            "exact class counts from number_fractions, largest spheres placed first.");
  d.integer("count").min(1).doc("number of spheres");
  d.reals("diameters").unit("m").positive().doc("diameter of each size class");
  d.reals("number_fractions").unit("-").non_negative().def(std::vector<double>{}).doc(
      "relative number of spheres in each class (default: equal numbers)");
  d.string("material").doc("material name (from materials:)");
  d.box("region").unit("m").doc("box the sphere centres and surfaces stay inside: {box: [[x,y,z],[x,y,z]]}");
  d.vec3("velocity").unit("m/s").def(Vec3::Zero()).doc("initial velocity of every sphere");
  d.integer("max_attempts").min(1).def(std::int64_t(2000)).doc("placement attempts per sphere before giving up");
  d.validate = [](const Params& p) {
    std::vector<std::string> e;
    if (!p.reals("number_fractions").empty() && p.reals("number_fractions").size() != p.reals("diameters").size())
      e.push_back("number_fractions must have one entry per diameter");
    return e;
  };
}

void RandomGenerator::generate(Context& ctx) {
  const auto count = static_cast<std::size_t>(params_.integer("count"));
  const auto& diameters = params_.reals("diameters");
  std::vector<double> frac = params_.reals("number_fractions");
  if (frac.empty()) frac.assign(diameters.size(), 1.0);
  const double total = std::accumulate(frac.begin(), frac.end(), 0.0);
  if (!(total > 0)) throw UsageError("generate: random: number_fractions sum to zero");
  // Refused before anything is allocated: a hostile count must not exhaust memory. Random
  // placement jams near a solid fraction of 0.3, so more than 0.64 (random close packing) of
  // the region filled by the smallest spheres alone can never be placed.
  {
    const BoxValue region = params_.box("region");
    const double volume = (region[1] - region[0]).prod();
    const double dmin = *std::min_element(diameters.begin(), diameters.end());
    const double solid = static_cast<double>(count) * std::numbers::pi / 6.0 * dmin * dmin * dmin;
    if (count > kMaxGeneratedSpheres || !(solid <= 0.64 * volume))
      throw UsageError(fmt::format("generate: random: count = {} spheres cannot be placed: {} (at most {} spheres, "
                                   "solid fraction 0.64)", count,
                                   count > kMaxGeneratedSpheres ? "too many" : fmt::format("even the smallest fill {:.3g} of the region", solid / volume),
                                   kMaxGeneratedSpheres));
  }
  // Exact counts per class, remainders to the first classes (8000 in thirds: 2667, 2667, 2666).
  std::vector<std::size_t> n_class(diameters.size());
  std::size_t assigned = 0;
  for (std::size_t k = 0; k < diameters.size(); ++k) assigned += n_class[k] = static_cast<std::size_t>(std::floor(count * frac[k] / total));
  for (std::size_t k = 0; assigned < count; k = (k + 1) % diameters.size())
    if (frac[k] > 0) {
      ++n_class[k];
      ++assigned;
    }
  std::vector<double> radii;
  for (std::size_t k = 0; k < diameters.size(); ++k) radii.insert(radii.end(), n_class[k], 0.5 * diameters[k]);
  std::sort(radii.begin(), radii.end(), std::greater<>());

  const BoxValue region = params_.box("region");
  const int mat = material_of(ctx, params_.string("material"));
  const double density = ctx.materials[mat].density;
  const double rmax = radii.front();
  const Vec3 size = region[1] - region[0];
  if ((size.array() < 2 * rmax).any())
    throw UsageError(fmt::format("generate: random: the region is smaller than the largest sphere ({:g} m)", 2 * rmax));

  // Hash grid of cell 2*rmax: a new sphere can only overlap spheres in the 27 cells around it.
  const double cell = 2 * rmax;
  auto key = [&](const Vec3& x) {
    const Vec3 q = ((x - region[0]) / cell).array().floor();
    return (static_cast<std::int64_t>(q[0]) * 73856093) ^ (static_cast<std::int64_t>(q[1]) * 19349663) ^
           (static_cast<std::int64_t>(q[2]) * 83492791);
  };
  std::unordered_map<std::int64_t, std::vector<Index>> grid;
  auto& p = ctx.particles;
  for (std::size_t i = 0; i < p.size(); ++i) grid[key(p.position[i])].push_back(static_cast<Index>(i));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto max_attempts = params_.integer("max_attempts");
  const Vec3 v0 = params_.vec3("velocity");
  double placed_volume = 0;
  for (std::size_t k = 0; k < radii.size(); ++k) {
    const double r = radii[k];
    bool placed = false;
    for (std::int64_t attempt = 0; attempt < max_attempts && !placed; ++attempt) {
      Vec3 x;
      for (int a = 0; a < 3; ++a) x[a] = region[0][a] + r + u(ctx.rng) * (size[a] - 2 * r);
      bool free = true;
      const Vec3 q = ((x - region[0]) / cell).array().floor();
      for (int dx = -1; dx <= 1 && free; ++dx)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dz = -1; dz <= 1 && free; ++dz) {
            const Vec3 c = region[0] + cell * (q + Vec3(dx + 0.5, dy + 0.5, dz + 0.5));
            auto it = grid.find(key(c));
            if (it == grid.end()) continue;
            for (Index j : it->second)
              if ((p.position[j] - x).squaredNorm() < (p.radius[j] + r) * (p.radius[j] + r)) {
                free = false;
                break;
              }
          }
      if (!free) continue;
      const Index i = p.add(x, r, density, mat, v0);
      grid[key(x)].push_back(i);
      placed = true;
      placed_volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    }
    if (!placed)
      throw UsageError(fmt::format(
          "generate: random: could not place sphere {} of {} after {} attempts (solid fraction reached {:.3f}); "
          "random placement jams near 0.3: enlarge the region or lower count",
          k + 1, radii.size(), max_attempts, placed_volume / size.prod()));
  }
  ctx.log.info("generate: random placed {} spheres, solid fraction {:.3f} of the region", radii.size(), placed_volume / size.prod());
}

}  // namespace granframe::generators
