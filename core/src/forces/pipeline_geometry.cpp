// The pair pipeline's geometry: every candidate row's gap, normal, relative velocity and
// `active`, by blocks of rows at the CPU's vector level, over the thread shares of the plan.
#include "forces/pair_pipeline.hpp"
#include "forces/pair_geometry.hpp"
#include "forces/prefetch.hpp"

#include <granframe/simd.hpp>
#include <granframe/snapshot.hpp>

#include <omp.h>

#include <algorithm>

namespace granframe {

using pair_geometry::GhostCursor;
using pair_geometry::row_geometry;
using pair_geometry::RowOutputs;
using pair_geometry::store_row_geometry;
using pair_pipeline::kVectorPrefetchRows;
using pair_pipeline::prefetch_rows;

// Every candidate pair gets its gap, normal and relative velocity, also beyond the laws' range
// (docs/step.md, contacts.hpp): a branch on the gap was mispredicted for a third
// of the candidates of a dense packing, which cost more than the arithmetic it skipped, and with
// every row defined the laws can run branch-free too (docs/performance.md, "The pair
// pipeline"). The pairs' reduced masses are constant and filled at the rebuild
// (PairPipeline::plan). The loop works on raw
// arrays (Vec3 is three contiguous doubles) so that the compiler keeps every base pointer in a
// register instead of reloading it after each store.
void PairPipeline::geometry(const ParticleStore& particles, const Domain& domain, ContactTable& t,
                            unsigned clear_columns) {
  const auto& p = particles;
  const std::size_t n = t.size();
  const Vec3 L = domain.box.length();
  const double* __restrict x = reinterpret_cast<const double*>(p.position.data());
  const double* __restrict v = reinterpret_cast<const double*>(p.velocity.data());
  const double* __restrict w = reinterpret_cast<const double*>(p.angular_velocity.data());
  const double* __restrict radius = p.radius.data();
  const Index* __restrict ti = t.i.data();
  const Index* __restrict tj = t.j.data();
  const std::array<std::int8_t, 3>* __restrict shift = t.shift.data();
  const RowOutputs out{t.gap.data(),
                       t.active.data(),
                       reinterpret_cast<double*>(t.normal.data()),
                       reinterpret_cast<double*>(t.relative_velocity.data()),
                       clear_columns & Interaction::fn_contact_column ? t.fn_contact.data() : nullptr,
                       clear_columns & Interaction::fn_cohesion_column ? t.fn_cohesion.data() : nullptr,
                       clear_columns & Interaction::ft_column ? reinterpret_cast<double*>(t.ft.data()) : nullptr};
  const double Lx = L[0], Ly = L[1], Lz = L[2];
  const pair_geometry::RowInputs in{x, v, w, radius, ti, tj, shift, Lx, Ly, Lz};
  const simd::Level level = simd::level();
  if (level == simd::Level::baseline) {
    // Without AVX2 the staging of the block kernel costs more than two-wide vectors save.
#pragma omp parallel for schedule(static) if (n > 4096)
    for (std::size_t c = 0; c < n; ++c) {
      pair_geometry::one_row(in, out, c, nullptr);
      pair_geometry::clear_forces(out, c, c + 1);
    }
    return;
  }
  // Per block: j's rows (read at random) gathered into local arrays, scalar; then the block's
  // arithmetic at once, vectorised by simd.hpp (the square root and division bound the per-row
  // loop). `ghost`: where a row names another share's sphere j (several threads), j's position,
  // velocity and spin come from the packed copy its owner made (its ghost record,
  // PairPipeline::plan), taken in row order through the cursor.
  // Rows ahead whose sphere j is prefetched: position, velocity, spin, radius (80 B a sphere).
  const std::size_t ahead = prefetch_rows(options_.prefetch, p.size(), 80);
  // [own_begin, own_end): the spheres of the block's share, the only ones prefetched (another
  // share's sphere comes from its ghost record; touching its lines would pull them over).
  // A template parameter: a test in the staging loop, even never taken, slows it.
  auto block = [=]<bool Prefetch>(std::size_t b, std::size_t e, GhostCursor* ghost, std::size_t own_begin,
                                  std::size_t own_end) {
    constexpr std::size_t B = simd::kBlock;
    // d = x_j - x_i (+ image shift), dv = v_j - v_i, and both spheres' radii and spins
    double d[3][B], dv[3][B], wi[3][B], wj[3][B], ri[B], rj[B];
    const std::size_t m = e - b;
    const pair_geometry::RowInputs rows = in;  // kept in registers, not read through the closure
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t c = b + k, i = ti[c], j = tj[c];
      if (Prefetch && c + ahead < n) {
        const std::size_t later = tj[c + ahead];
        if (later - own_begin < own_end - own_begin) {
          __builtin_prefetch(x + 3 * later);
          __builtin_prefetch(v + 3 * later);
          __builtin_prefetch(w + 3 * later);
          __builtin_prefetch(radius + later);
        }
      }
      const double *xj = x + 3 * j, *vj = v + 3 * j, *wsj = w + 3 * j;
      if (ghost && ghost->at < ghost->end && ghost->row[ghost->at] == c) {
        xj = ghost->copy + 9 * ghost->ghost[ghost->at++];
        vj = xj + 3;
        wsj = xj + 6;
      }
      pair_geometry::separation(rows, c, xj, d[0][k], d[1][k], d[2][k]);
      for (int a = 0; a < 3; ++a) {
        dv[a][k] = vj[a] - v[3 * i + a];
        wi[a][k] = w[3 * i + a];
        wj[a][k] = wsj[a];
      }
      ri[k] = radius[i];
      rj[k] = radius[j];
    }
    // A local copy of the closure's pointers: stored through directly, they would be reloaded
    // from the closure after every store, which keeps the loop scalar.
    const RowOutputs o = out;
    for (std::size_t k = 0; k < m; ++k)
      store_row_geometry(b + k,
                         row_geometry(d[0][k], d[1][k], d[2][k], ri[k], rj[k], dv[0][k], dv[1][k], dv[2][k], wi[0][k],
                                      wi[1][k], wi[2][k], wj[0][k], wj[1][k], wj[2][k]),
                         o);
    // The rows' force slots cleared for the laws to fill: ContactTable::begin_step's work for
    // the pair table, in this pass instead of one more over 41 bytes a row.
    pair_geometry::clear_forces(o, b, e);
  };
  // At AVX-512, the rows eight at a time in registers (pair_geometry_avx512.cpp), without the
  // staging through memory: taken at every N, prefetching or not.
  const bool vector_rows = level == simd::Level::avx512;
  // It takes a row in fewer cycles than the staging loop, so a line asked for arrives in
  // fewer rows: it prefetches fewer rows ahead.
  const std::size_t vector_ahead = ahead ? kVectorPrefetchRows : 0;
  const int shares = static_cast<int>(share_sphere_.size()) - 1;
  if (shares <= 1 || planned_generation_ != t.generation()) {
    const std::size_t spheres = p.size();
    simd::for_blocks(level, 0, n, 4096, [=](std::size_t b, std::size_t e) {
      if (vector_rows) pair_geometry::rows_avx512(in, out, b, e, nullptr, {vector_ahead, n, 0, spheres});
      else if (ahead) block.template operator()<true>(b, e, nullptr, 0, spheres);
      else block.template operator()<false>(b, e, nullptr, 0, spheres);
    });
    return;
  }
  // Several shares: each thread first copies the position, velocity and spin of its spheres
  // that other shares' rows name into one packed record each (a ghost); then computes its own
  // share's rows (those of the force assembly), reading other shares' spheres only from
  // those copies: a few contiguous lines move between the cores instead of each sphere's
  // lines, which the owner would then have to take back before moving the sphere.
  ghost_copy_.resize(9 * ghost_sphere_.size());
  double* copy = ghost_copy_.data();
  const std::uint32_t* ghost_sphere = ghost_sphere_.data();
#pragma omp parallel num_threads(shares)
  {
    const int nt = omp_get_num_threads();
    for (int k = omp_get_thread_num(); k < shares; k += nt)
      for (std::uint32_t g = ghost_start_[k]; g < ghost_start_[k + 1]; ++g) {
        const std::size_t i = ghost_sphere[g];
        for (int a = 0; a < 3; ++a) {
          copy[9 * g + a] = x[3 * i + a];
          copy[9 * g + 3 + a] = v[3 * i + a];
          copy[9 * g + 6 + a] = w[3 * i + a];
        }
      }
#pragma omp barrier
    for (int k = omp_get_thread_num(); k < shares; k += nt) {
      GhostCursor cursor{handover_row_.data(), ghost_of_handover_.data(), handover_start_[k], handover_start_[k + 1], copy};
      for (std::size_t b = share_row_[k]; b < share_row_[k + 1]; b += simd::kBlock) {
        const std::size_t e = std::min(share_row_[k + 1], b + simd::kBlock);
        const std::size_t own_begin = share_sphere_[k], own_end = share_sphere_[k + 1];
        if (vector_rows) {
          pair_geometry::rows_avx512(in, out, b, e, &cursor, {vector_ahead, share_row_[k + 1], own_begin, own_end});
          continue;
        }
        simd::run(level, [&] {
          if (ahead) block.template operator()<true>(b, e, &cursor, own_begin, own_end);
          else block.template operator()<false>(b, e, &cursor, own_begin, own_end);
        });
      }
    }
  }
}

void PairPipeline::wall_geometry(const ParticleStore& particles, const Domain& domain, ContactTable& t) {
  const auto& p = particles;
  const std::size_t n = t.size();
  for (std::size_t c = 0; c < n; ++c) {
    const Index i = t.i[c];
    const Wall& w = domain.walls[t.j[c]];
    const Vec3 n_ij = -w.normal;
    const double gap = (p.position[i] - w.point).dot(w.normal) - p.radius[i];
    t.gap[c] = gap;
    t.normal[c] = n_ij;
    t.relative_velocity[c] = w.velocity - p.velocity[i] - p.angular_velocity[i].cross(branch_i(p.radius[i], gap, n_ij));
    t.reduced_mass[c] = p.mass[i];
    t.active[c] = gap < 0;
  }
}

}  // namespace granframe
