// What a pair row adds to its two spheres' force and torque sums: shared by the kernel's scalar
// scatter (simulation.cpp) and its AVX-512 row loop, which must agree bit for bit.
#pragma once
#include <granframe/types.hpp>

#include <cstddef>
#include <cstdint>

namespace granframe::pair_scatter {

// What a pair row hands its particles: the force on i, -fn n + ft (fn = fn_contact + fn_cohesion),
// and n x ft, from which each side's torque is (R_side + gap/2) n x ft (b_i x ft = b_j x (-ft)).
// One definition for every place the scatter adds a row, whose sums must agree bit for bit.
struct PairLoad {
  double fx, fy, fz, qx, qy, qz;
};
// The pair table's columns the scatter reads.
struct PairForceColumns {
  const std::uint8_t* active;
  const double *fn_contact, *fn_cohesion, *normal, *ft, *gap;
  // fn_cohesion is known to hold +0.0 in every row (no law writes it: the dry stack): the
  // AVX-512 loop adds +0.0 itself instead of reading 8 B a row (the same sums).
  bool cohesion_zero = false;
};
inline PairLoad pair_load(const PairForceColumns& t, std::size_t c) {
  const double* n = t.normal + 3 * c;
  const double* s = t.ft + 3 * c;
  const double fn = t.fn_contact[c] + t.fn_cohesion[c];
  return {-fn * n[0] + s[0], -fn * n[1] + s[1], -fn * n[2] + s[2],
          n[1] * s[2] - n[2] * s[1], n[2] * s[0] - n[0] * s[2], n[0] * s[1] - n[1] * s[0]};
}

// One row added to its spheres' sums, the j side only for a sphere of [p0, p1) when `foreign`:
// the scalar scatter's row (and the AVX-512 loop's rows after its last group of eight).
__attribute__((always_inline)) inline void add_row(const PairForceColumns& cols, const Index* __restrict ti, const Index* __restrict tj,
                    const double* __restrict radius, double* __restrict sum, std::size_t c, std::size_t p0, std::size_t p1,
                    bool foreign) {
  if (!cols.active[c]) return;  // only active contacts' forces reach the particles
  const PairLoad l = pair_load(cols, c);
  const double half_gap = 0.5 * cols.gap[c];
  const std::size_t i = ti[c], j = tj[c];
  double* si = sum + 6 * i;
  const double arm_i = radius[i] + half_gap;
  si[0] += l.fx;
  si[1] += l.fy;
  si[2] += l.fz;
  si[3] += arm_i * l.qx;
  si[4] += arm_i * l.qy;
  si[5] += arm_i * l.qz;
  if (foreign && (j < p0 || j >= p1)) return;  // another share's sphere: its owner adds this row
  double* sj = sum + 6 * j;
  const double arm_j = radius[j] + half_gap;
  sj[0] += -1.0 * l.fx;
  sj[1] += -1.0 * l.fy;
  sj[2] += -1.0 * l.fz;
  sj[3] += arm_j * l.qx;
  sj[4] += arm_j * l.qy;
  sj[5] += arm_j * l.qz;
}

// The row loop of one thread share's scatter at AVX-512: rows [r0, r1) in table order, each
// active row adding to sum + 6 i its load (force; (R_i + gap/2) n x ft) and to sum + 6 j the
// opposite force and (R_j + gap/2) n x ft, the j side only for a sphere of [p0, p1) when
// `foreign` (another share's sphere gets it through its owner's hand-over). The same additions
// in the same order as the scalar loop: eight rows' loads computed at once in vectors, then
// each active row's six values added to each sum as one four-wide and one two-wide vector
// (docs/performance.md, "The pair pipeline"). `ahead` > 0: the sums of the rows that far ahead are
// prefetched (own spheres only when `foreign`). Call only where simd::level() is avx512.
void scatter_rows_avx512(const PairForceColumns& cols, const Index* ti, const Index* tj, const double* radius, double* sum,
                         std::size_t r0, std::size_t r1, std::size_t p0, std::size_t p1, bool foreign, std::size_t ahead);

}  // namespace granframe::pair_scatter
