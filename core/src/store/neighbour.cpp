// Neighbour search: counting-sorted cell list with a Verlet skin, periodic images by shift.
#include <algorithm>
#include <cmath>
#include <granframe/detail/neighbour.hpp>
#include <granframe/simd.hpp>
#include "forces/simd_rows.hpp"
#include <limits>
#include <omp.h>
#include <sstream>

namespace granframe {

namespace {

// One axis of the cell grid. Cell k covers [lo + k h, lo + (k + 1) h); coordinates outside
// the grid are clamped to the edge cells, which stays correct because clamping is monotone.
struct GridAxis {
  int cells = 1;
  double lo = 0.0;
  double inv_cell_size = 0.0;
  double extent = 0.0;  // lo + extent is the grid's upper end
  double length = 0.0;  // periodic length (0 when not periodic)
  bool periodic = false;

  int cell_of(double x) const {
    const double u = (x - lo) * inv_cell_size;
    if (!(u > 0.0)) return 0;  // also catches NaN, so a bad coordinate cannot index out of range
    return u < cells ? static_cast<int>(u) : cells - 1;
  }
};

// Half of the 26 neighbour cells, as rows along x: every unordered pair of distinct
// (cell, image) combinations is visited from exactly one side. The rows cover the offsets
// (+1,0,0), (-1..1,+1,0) and (-1..1,-1..1,+1).
struct ForwardRow {
  int dy, dz, dx_first, dx_last;
};
constexpr std::array<ForwardRow, 5> kForwardRows{
    {{0, 0, 1, 1}, {1, 0, -1, 1}, {-1, 1, -1, 1}, {0, 1, -1, 1}, {1, 1, -1, 1}}};

// Beyond this many cells per particle the grid is mostly empty cells: looping over them costs
// more than the extra distance tests in coarser cells.
constexpr std::size_t kCellsPerParticle = 2;
constexpr std::size_t kMinCellBudget = 64;
constexpr double kMaxCellsPerAxis = 1 << 20;

std::string describe_axis(int a) { return std::string(1, static_cast<char>('x' + a)); }

}  // namespace

void NeighbourSearch::build(const ParticleStore& particles, const Domain& domain, double range,
                            std::vector<PairCandidate>& pairs,
                            std::vector<PairCandidate>& wall_pairs) {
  pairs.clear();
  wall_pairs.clear();
  const std::size_t n = particles.size();
  const std::vector<Vec3>& x = particles.position;
  const std::vector<double>& radius = particles.radius;
  const double extra = range + skin_;

  double max_radius = 0.0;
  Vec3 bb_lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 bb_hi = -bb_lo;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = x[i];
    if (!std::isfinite(p[0] + p[1] + p[2] + radius[i])) {
      std::ostringstream msg;
      msg << "neighbour search: particle " << particles.id[i] << " has a non-finite position ("
          << p[0] << ", " << p[1] << ", " << p[2] << ") or radius " << radius[i];
      throw NumericalError(msg.str());
    }
    max_radius = std::max(max_radius, radius[i]);
    bb_lo = bb_lo.cwiseMin(p);
    bb_hi = bb_hi.cwiseMax(p);
  }
  const double cutoff = 2.0 * max_radius + extra;

  std::array<GridAxis, 3> axis;
  if (n > 0) {
    for (int a = 0; a < 3; ++a) {
      GridAxis& g = axis[a];
      const double lo = domain.box.lo[a], hi = domain.box.hi[a];
      // Slack for rounding in coordinates far from the origin; a cell at least cutoff + 4 slack
      // wide guarantees that a pair within the cut-off never lies two cells apart.
      const double slack = 1e-9 * (std::abs(lo) + std::abs(hi)) + 1e-12 * cutoff;
      const double min_cell = cutoff + 4.0 * slack;
      if (domain.periodic[a]) {
        const double length = hi - lo;
        if (!(length >= 2.0 * cutoff) || !(length > 0.0)) {
          std::ostringstream msg;
          msg << "periodic box length along " << describe_axis(a) << " is " << length
              << " but must be at least twice the neighbour cut-off 2*max_radius + range + skin = "
              << cutoff << " (max_radius " << max_radius << ", range " << range << ", skin "
              << skin_ << "), so that a pair meets at most one periodic image";
          throw UsageError(msg.str());
        }
        if (bb_lo[a] < lo - slack || bb_hi[a] > hi + slack) {
          std::ostringstream msg;
          msg << "neighbour search: particles span [" << bb_lo[a] << ", " << bb_hi[a]
              << "] along periodic " << describe_axis(a) << ", outside the box [" << lo << ", "
              << hi << "); positions must be wrapped before the build";
          throw std::logic_error(msg.str());
        }
        g.periodic = true;
        g.length = length;
        g.lo = lo;
        g.extent = length;
      } else {
        g.lo = std::min(lo, bb_lo[a]);
        g.extent = std::max(hi, bb_hi[a]) - g.lo;
      }
      const double fit = min_cell > 0.0 ? std::floor(g.extent / min_cell) : 1.0;
      g.cells = static_cast<int>(std::clamp(fit, 1.0, kMaxCellsPerAxis));
    }
    const std::size_t budget = kCellsPerParticle * n + kMinCellBudget;
    auto total = [&] {
      return static_cast<std::size_t>(axis[0].cells) * static_cast<std::size_t>(axis[1].cells) *
             static_cast<std::size_t>(axis[2].cells);
    };
    // Coarsening keeps every cell at least one cut-off wide, so correctness is untouched.
    while (total() > budget) {
      GridAxis& widest =
          *std::max_element(axis.begin(), axis.end(),
                            [](const GridAxis& p, const GridAxis& q) { return p.cells < q.cells; });
      widest.cells -= std::max(1, widest.cells / 8);
    }
    for (GridAxis& g : axis) g.inv_cell_size = g.extent > 0.0 ? g.cells / g.extent : 0.0;
  }
  const int nx = axis[0].cells, ny = axis[1].cells, nz = axis[2].cells;
  const std::size_t cell_count = n > 0 ? static_cast<std::size_t>(nx) * ny * nz : 0;

  // Counting sort by cell; filling in descending order keeps ascending indices within a cell.
  cell_start_.assign(cell_count + 1, 0);
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = x[i];
    const Index c = static_cast<Index>(
        (static_cast<std::size_t>(axis[2].cell_of(p[2])) * ny + axis[1].cell_of(p[1])) * nx +
        axis[0].cell_of(p[0]));
    cell_of_[i] = c;
    ++cell_start_[c];
  }
  for (std::size_t c = 1; c < cell_count; ++c) cell_start_[c] += cell_start_[c - 1];
  if (cell_count > 0) cell_start_[cell_count] = static_cast<Index>(n);
  sorted_index_.resize(n);
  sorted_.resize(n);
  for (std::size_t i = n; i-- > 0;) {
    const Index slot = --cell_start_[cell_of_[i]];
    sorted_index_[slot] = static_cast<Index>(i);
    sorted_[slot] = {x[i][0], x[i][1], x[i][2], radius[i]};
  }

  auto emit = [&](Index k, Index l, std::int8_t sx, std::int8_t sy, std::int8_t sz) {
    const Index a = sorted_index_[k], b = sorted_index_[l];
    if (a < b)
      pairs.push_back({a, b, {sx, sy, sz}});
    else
      pairs.push_back({b,
                       a,
                       {static_cast<std::int8_t>(-sx), static_cast<std::int8_t>(-sy),
                        static_cast<std::int8_t>(-sz)}});
  };

  const SortedParticle* sp = sorted_.data();
  for (int cz = 0; cz < nz; ++cz)
    for (int cy = 0; cy < ny; ++cy)
      for (int cx = 0; cx < nx; ++cx) {
        const std::size_t c = (static_cast<std::size_t>(cz) * ny + cy) * nx + cx;
        const Index begin = cell_start_[c], end = cell_start_[c + 1];
        if (begin == end) continue;

        for (Index k = begin; k < end; ++k) {
          const SortedParticle& pk = sp[k];
          const double reach = pk.radius + extra;
          for (Index l = k + 1; l < end; ++l) {
            const double dx = sp[l].x - pk.x, dy = sp[l].y - pk.y, dz = sp[l].z - pk.z;
            const double cut = reach + sp[l].radius;
            if (dx * dx + dy * dy + dz * dz < cut * cut) emit(k, l, 0, 0, 0);
          }
        }

        for (const ForwardRow& row : kForwardRows) {
          int ty = cy + row.dy, tz = cz + row.dz;
          std::int8_t iy = 0, iz = 0;
          if (ty < 0 || ty >= ny) {
            if (!axis[1].periodic) continue;
            iy = ty < 0 ? -1 : 1;
            ty -= iy * ny;
          }
          if (tz < 0 || tz >= nz) {
            if (!axis[2].periodic) continue;
            iz = tz < 0 ? -1 : 1;
            tz -= iz * nz;
          }
          const std::size_t row_base = (static_cast<std::size_t>(tz) * ny + ty) * nx;
          const int first = cx + row.dx_first, last = cx + row.dx_last;
          // Cells of one row that share an x image are adjacent, hence one run of sorted slots.
          for (std::int8_t ix = -1; ix <= 1; ++ix) {
            if (ix != 0 && !axis[0].periodic) continue;
            const int lo = ix < 0 ? first : (ix == 0 ? std::max(first, 0) : std::max(first, nx));
            const int hi = ix < 0 ? std::min(last, -1) : (ix == 0 ? std::min(last, nx - 1) : last);
            if (lo > hi) continue;
            const Index begin2 = cell_start_[row_base + (lo - ix * nx)];
            const Index end2 = cell_start_[row_base + (hi - ix * nx) + 1];
            if (begin2 == end2) continue;
            const double sx = ix * axis[0].length, sy = iy * axis[1].length,
                         sz = iz * axis[2].length;
            for (Index k = begin; k < end; ++k) {
              // Comparing against x_k - shift is the same test as x_l + shift against x_k.
              const double qx = sp[k].x - sx, qy = sp[k].y - sy, qz = sp[k].z - sz;
              const double reach = sp[k].radius + extra;
              for (Index l = begin2; l < end2; ++l) {
                const double dx = sp[l].x - qx, dy = sp[l].y - qy, dz = sp[l].z - qz;
                const double cut = reach + sp[l].radius;
                if (dx * dx + dy * dy + dz * dz < cut * cut) emit(k, l, ix, iy, iz);
              }
            }
          }
        }
      }

  const std::size_t wall_count = domain.walls.size();
  for (std::size_t w = 0; w < wall_count; ++w) {
    const Vec3 point = domain.walls[w].point;
    const Vec3 normal = domain.walls[w].normal;
    for (std::size_t i = 0; i < n; ++i)
      if ((x[i] - point).dot(normal) < radius[i] + extra)
        wall_pairs.push_back({static_cast<Index>(i), static_cast<Index>(w), {0, 0, 0}});
  }

  position_at_build_ = x;
  wall_point_at_build_.resize(wall_count);
  for (std::size_t w = 0; w < wall_count; ++w) wall_point_at_build_[w] = domain.walls[w].point;
  range_at_build_ = range;
  box_length_at_build_ = domain.box.length();
  ++stats_.builds;
  stats_.candidate_pairs = pairs.size();
  stats_.candidate_wall_pairs = wall_pairs.size();
  stats_.cells = n > 0 ? std::array<int, 3>{nx, ny, nz} : std::array<int, 3>{0, 0, 0};
}

namespace {
// Whether sphere i moved past the limit since the build: its plain displacement, and only if
// that is long (rare: a sphere wrapped since the build) its nearest image, never longer.
inline bool moved_past(const Vec3& x, const Vec3& x0, double limit_sq, const Domain& domain, bool periodic) {
  const Vec3 d = x - x0;
  return d.squaredNorm() > limit_sq && (!periodic || domain.minimum_image(d).squaredNorm() > limit_sq);
}

#if GRANFRAME_SIMD_ROWS
// Spheres [b, e) eight at a time in registers: the plain displacements' squared norms, in the
// order of Vec3::squaredNorm ((dx dx + dy dy) + dz dz: the same bits), and the few past the
// limit tested one by one as above. The check runs every step, and the scalar loop over three
// components a sphere does not vectorise.
__attribute__((target("avx512f,avx512dq,avx512vl"))) std::size_t count_moved_avx512(
    const double* x, const double* x0, std::size_t b, std::size_t e, double limit_sq, const Domain& domain,
    bool periodic) {
  using simd::avx512::deinterleave;
  using simd::avx512::Lanes;
  const __m512d limit = _mm512_set1_pd(limit_sq);
  std::size_t moved = 0, i = b;
  for (; i + 8 <= e; i += 8) {
    const double* p = x + 3 * i;
    const double* q = x0 + 3 * i;
    const Lanes d = deinterleave(_mm512_sub_pd(_mm512_loadu_pd(p), _mm512_loadu_pd(q)),
                                 _mm512_sub_pd(_mm512_loadu_pd(p + 8), _mm512_loadu_pd(q + 8)),
                                 _mm512_sub_pd(_mm512_loadu_pd(p + 16), _mm512_loadu_pd(q + 16)));
    const __m512d sq = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(d.x, d.x), _mm512_mul_pd(d.y, d.y)), _mm512_mul_pd(d.z, d.z));
    unsigned long long far = _mm512_cmp_pd_mask(sq, limit, _CMP_GT_OQ);
    if (!far) continue;
    for (; far; far &= far - 1) {
      const std::size_t k = i + static_cast<std::size_t>(__builtin_ctzll(far));
      moved += moved_past(Vec3::Map(x + 3 * k), Vec3::Map(x0 + 3 * k), limit_sq, domain, periodic);
    }
  }
  for (; i < e; ++i) moved += moved_past(Vec3::Map(x + 3 * i), Vec3::Map(x0 + 3 * i), limit_sq, domain, periodic);
  return moved;
}
#endif
}  // namespace

bool NeighbourSearch::needs_rebuild(const ParticleStore& particles, const Domain& domain,
                                    double range) const {
  if (stats_.builds == 0 || skin_ <= 0.0) return true;
  const std::size_t n = particles.size();
  if (n != position_at_build_.size() || domain.walls.size() != wall_point_at_build_.size())
    return true;

  // What is left of the skin once range growth, wall motion and periodic box changes took
  // their share; each particle may then use half of it (two particles approach each other).
  double budget = skin_ - (range - range_at_build_);
  const Vec3 box_length = domain.box.length();
  Vec3 box_change = Vec3::Zero();
  for (int a = 0; a < 3; ++a)
    if (domain.periodic[a]) box_change[a] = box_length[a] - box_length_at_build_[a];
  budget -= box_change.norm();
  double max_wall_move = 0.0;
  for (std::size_t w = 0; w < domain.walls.size(); ++w)
    max_wall_move =
        std::max(max_wall_move, (domain.walls[w].point - wall_point_at_build_[w]).norm());
  budget -= max_wall_move;
  if (!(budget >= 0.0)) return true;

  const double limit_sq = 0.25 * budget * budget;
  const std::vector<Vec3>& x = particles.position;
  const bool periodic = domain.any_periodic();
  // Every step, so in parallel (a count of the particles past the limit: the answer does not
  // depend on the thread count).
  std::size_t moved_too_far = 0;
#if GRANFRAME_SIMD_ROWS
  if (simd::level() == simd::Level::avx512) {
    const double* xs = reinterpret_cast<const double*>(x.data());
    const double* x0 = reinterpret_cast<const double*>(position_at_build_.data());
    // Each thread a contiguous share, as the static schedule below splits the spheres.
#pragma omp parallel reduction(+ : moved_too_far) if (n > 4096)
    {
      const std::size_t t = static_cast<std::size_t>(omp_get_thread_num()), nt = static_cast<std::size_t>(omp_get_num_threads());
      moved_too_far += count_moved_avx512(xs, x0, n * t / nt, n * (t + 1) / nt, limit_sq, domain, periodic);
    }
    return moved_too_far > 0;
  }
#endif
  const std::ptrdiff_t count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) reduction(+ : moved_too_far) if (n > 4096)
  for (std::ptrdiff_t i = 0; i < count; ++i) moved_too_far += moved_past(x[i], position_at_build_[i], limit_sq, domain, periodic);
  return moved_too_far > 0;
}

}  // namespace granframe
