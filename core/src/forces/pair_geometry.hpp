// A pair row's geometry (gap, unit normal, relative velocity at the contact point), shared by
// the kernel's per-row loop, its staged block kernel and its AVX-512 kernel, which must agree bit
// for bit (tests/unit/test_thread_determinism.cpp runs every level).
#pragma once
#include <granframe/types.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace granframe::pair_geometry {

// One pair row's geometry from the separation d = x_j - x_i (image shift included), the radii,
// dv = v_j - v_i and both spins: the gap, the unit normal n = d/|d| and the relative velocity
// of j's surface at the contact point, v_j + w_j x b_j - v_i - w_i x b_i with
// b_i = (ri + gap/2) n, b_j = -(rj + gap/2) n, i.e. dv - s x n with s = (rj + gap/2) w_j +
// (ri + gap/2) w_i. One definition for the per-row loop and the block kernel, which must agree.
struct RowGeometry {
  double gap, nx, ny, nz, rx, ry, rz;
};
inline RowGeometry row_geometry(double dx, double dy, double dz, double ri, double rj, double dvx, double dvy, double dvz,
                                double wix, double wiy, double wiz, double wjx, double wjy, double wjz) {
  RowGeometry r;
  const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
  r.gap = dist - ri - rj;
  const double inv_dist = 1.0 / dist;
  r.nx = dx * inv_dist;
  r.ny = dy * inv_dist;
  r.nz = dz * inv_dist;
  const double bi = ri + 0.5 * r.gap, bj = rj + 0.5 * r.gap;
  const double sx = bj * wjx + bi * wix, sy = bj * wjy + bi * wiy, sz = bj * wjz + bi * wiz;
  r.rx = dvx - (sy * r.nz - sz * r.ny);
  r.ry = dvy - (sz * r.nx - sx * r.nz);
  r.rz = dvz - (sx * r.ny - sy * r.nx);
  return r;
}
// The force columns are null where this step's geometry leaves them alone
// (Simulation::plan_force_columns).
struct RowOutputs {
  double* gap;
  std::uint8_t* active;
  double *normal, *rel_v, *fn_contact, *fn_cohesion, *ft;
};
inline void clear_forces(const RowOutputs& out, std::size_t b, std::size_t e) {
  if (out.fn_contact) std::fill(out.fn_contact + b, out.fn_contact + e, 0.0);
  if (out.fn_cohesion) std::fill(out.fn_cohesion + b, out.fn_cohesion + e, 0.0);
  if (out.ft) std::fill(out.ft + 3 * b, out.ft + 3 * e, 0.0);
}
inline void store_row_geometry(std::size_t c, const RowGeometry& r, const RowOutputs& out) {
  double* __restrict gap = out.gap;
  std::uint8_t* __restrict active = out.active;
  double* __restrict normal = out.normal;
  double* __restrict rel_v = out.rel_v;
  gap[c] = r.gap;
  active[c] = r.gap < 0;
  normal[3 * c] = r.nx;
  normal[3 * c + 1] = r.ny;
  normal[3 * c + 2] = r.nz;
  rel_v[3 * c] = r.rx;
  rel_v[3 * c + 1] = r.ry;
  rel_v[3 * c + 2] = r.rz;
}
// Where a row names another thread share's sphere j, its position, velocity and spin come from
// the packed copy its owner made (its ghost record), taken in row order through this cursor.
struct GhostCursor {
  const std::uint32_t *row, *ghost;  // per outgoing row of the share: row, ghost record
  std::uint32_t at, end;
  const double* copy;  // 9 per ghost record: x, v, w
};

// What the geometry reads: the spheres' arrays (three doubles per sphere for x, v, w), the
// table's rows and the periodic box lengths.
struct RowInputs {
  const double *x, *v, *w, *radius;
  const Index *ti, *tj;
  const std::array<std::int8_t, 3>* shift;
  double Lx, Ly, Lz;
};

// d = x_j - x_i (xj: sphere j's position, from the store or its ghost record) plus the row's
// image shift s L. Only pairs across a periodic face have one; they come in runs (spatial
// order), so the branch is well predicted, and it saves three int-to-double conversions.
inline void separation(const RowInputs& in, std::size_t c, const double* xj, double& dx, double& dy, double& dz) {
  const double* xi = in.x + 3 * in.ti[c];
  dx = xj[0] - xi[0];
  dy = xj[1] - xi[1];
  dz = xj[2] - xi[2];
  const std::array<std::int8_t, 3> s = in.shift[c];
  if (s[0] | s[1] | s[2]) {
    dx += s[0] * in.Lx;
    dy += s[1] * in.Ly;
    dz += s[2] * in.Lz;
  }
}

// One row from the spheres' arrays, or from sphere j's ghost record when the cursor is at this
// row: the per-row loop below AVX2 and the AVX-512 kernel's rows after its last group of eight.
inline void one_row(const RowInputs& in, const RowOutputs& out, std::size_t c, GhostCursor* ghost) {
  const std::size_t i = in.ti[c], j = in.tj[c];
  const double *xj = in.x + 3 * j, *vj = in.v + 3 * j, *wj = in.w + 3 * j;
  if (ghost && ghost->at < ghost->end && ghost->row[ghost->at] == c) {
    xj = ghost->copy + 9 * ghost->ghost[ghost->at++];
    vj = xj + 3;
    wj = xj + 6;
  }
  double dx, dy, dz;
  separation(in, c, xj, dx, dy, dz);
  const double *vi = in.v + 3 * i, *wi = in.w + 3 * i;
  store_row_geometry(c,
                     row_geometry(dx, dy, dz, in.radius[i], in.radius[j], vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2], wi[0],
                                  wi[1], wi[2], wj[0], wj[1], wj[2]),
                     out);
}

// Which spheres j the AVX-512 rows ask for ahead of reading them: those of the rows `ahead`
// rows on (none if 0), before `rows_end`, whose j lies in [own_begin, own_end) (another share's
// sphere comes from its ghost record: touching its lines would pull them from the core that
// moves it).
struct JPrefetch {
  std::size_t ahead = 0, rows_end = 0, own_begin = 0, own_end = 0;
};

// Rows [b, e) of the pair table with AVX-512 instructions: eight rows at a time, each sphere's
// three components loaded as one vector and transposed in registers, where the staged block
// kernel moves every component through memory one by one (docs/performance.md, "Vector levels").
// The same operations in the same order as row_geometry, lane by lane: the same bits. Clears
// the rows' force slots as the block kernel does (clear_forces). Call only where simd::level() is avx512.
void rows_avx512(const RowInputs& in, const RowOutputs& out, std::size_t b, std::size_t e, GhostCursor* ghost,
                 const JPrefetch& prefetch);

}  // namespace granframe::pair_geometry
