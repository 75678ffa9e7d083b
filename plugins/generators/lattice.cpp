// generate: lattice — spheres on a simple cubic lattice filling a box, optionally jittered.
#include "generators.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace granframe::generators {

void LatticeGenerator::declare(Declaration& d) {
  d.summary("Equal spheres on a simple cubic lattice filling a box, row by row (x fastest), with optional "
            "random jitter of the positions and random initial velocities.");
  d.real("diameter").unit("m").positive().doc("sphere diameter");
  d.real("spacing").unit("m").optional().positive().doc("lattice spacing (default: 1.05 diameters)");
  d.box("region").unit("m").doc("box filled with the lattice: {box: [[x,y,z],[x,y,z]]}");
  d.string("material").doc("material name (from materials:)");
  d.integer("count").optional().min(1).doc("stop after this many spheres (default: fill the box)");
  d.real("jitter").unit("-").def(0.0).min(0).max(0.5, true).doc("random displacement, fraction of the free gap");
  d.vec3("velocity").unit("m/s").def(Vec3::Zero()).doc("initial velocity of every sphere");
  d.real("random_velocity").unit("m/s").def(0.0).non_negative().doc("amplitude of uniform random velocity components");
}

void LatticeGenerator::generate(Context& ctx) {
  const double dia = params_.real("diameter");
  const double a = params_.has("spacing") ? params_.real("spacing") : 1.05 * dia;
  if (a < dia) throw UsageError(fmt::format("generate: lattice: spacing {:g} m is below the diameter {:g} m: spheres would overlap", a, dia));
  const BoxValue region = params_.box("region");
  const int mat = material_of(ctx, params_.string("material"));
  const double density = ctx.materials[mat].density;
  const Vec3 size = region[1] - region[0];
  // Counted in double first: a huge region over a tiny spacing must be refused, not overflow an int.
  double sites[3];
  for (int k = 0; k < 3; ++k) sites[k] = std::floor((size[k] - dia) / a) + 1;
  if (!(sites[0] >= 1 && sites[1] >= 1 && sites[2] >= 1))
    throw UsageError(fmt::format("generate: lattice: the region is smaller than one sphere of {:g} m", dia));
  if (!(sites[0] * sites[1] * sites[2] <= static_cast<double>(kMaxGeneratedSpheres)) && !params_.has("count"))
    throw UsageError(fmt::format("generate: lattice: the region holds {:.3g} sites, more than {} spheres: give count or a smaller region",
                                 sites[0] * sites[1] * sites[2], kMaxGeneratedSpheres));
  if (params_.has("count") && params_.integer("count") > static_cast<std::int64_t>(kMaxGeneratedSpheres))
    throw UsageError(fmt::format("generate: lattice: count = {} is more than {} spheres", params_.integer("count"), kMaxGeneratedSpheres));
  int n[3];
  for (int k = 0; k < 3; ++k) n[k] = static_cast<int>(std::min(sites[k], static_cast<double>(kMaxGeneratedSpheres)));
  const std::int64_t cap = params_.has("count") ? params_.integer("count") : std::int64_t(n[0]) * n[1] * n[2];
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double jitter = params_.real("jitter") * (a - dia);
  const double vr = params_.real("random_velocity");
  const Vec3 v0 = params_.vec3("velocity");
  std::int64_t made = 0;
  for (int z = 0; z < n[2] && made < cap; ++z)
    for (int y = 0; y < n[1] && made < cap; ++y)
      for (int x = 0; x < n[0] && made < cap; ++x, ++made) {
        Vec3 pos = region[0] + Vec3::Constant(0.5 * dia) + a * Vec3(x, y, z);
        if (jitter > 0) pos += 0.5 * jitter * Vec3(u(ctx.rng), u(ctx.rng), u(ctx.rng));
        Vec3 v = v0;
        if (vr > 0) v += vr * Vec3(u(ctx.rng), u(ctx.rng), u(ctx.rng));
        ctx.particles.add(pos, 0.5 * dia, density, mat, v);
      }
  if (params_.has("count") && made < cap)
    throw UsageError(fmt::format("generate: lattice: only {} of count = {} spheres fit in the region", made, cap));
}

}  // namespace granframe::generators
