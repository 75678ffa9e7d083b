// The pair geometry at AVX-512 (pair_geometry.hpp). Compiled for the baseline like the rest of
// the kernel; only these functions carry the AVX-512 target, and the kernel calls them only
// where the CPU has it (simd::level()).
#include "forces/pair_geometry.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "forces/simd_rows.hpp"

namespace granframe::pair_geometry {

#if GRANFRAME_SIMD_ROWS
namespace {
#define GF_AVX512 __attribute__((target("avx512f,avx512dq,avx512vl,bmi2"), always_inline)) inline

using simd::avx512::deinterleave;
using simd::avx512::Lanes;
using simd::avx512::load3;
using simd::avx512::store_rows;
using simd::avx512::transpose;

// Eight signed bytes as doubles.
GF_AVX512 __m512d widen(std::uint64_t bytes) {
  return _mm512_cvtepi32_pd(_mm256_cvtepi8_epi32(_mm_cvtsi64_si128(static_cast<long long>(bytes))));
}


template <bool Ghosts, bool Prefetch>
__attribute__((target("avx512f,avx512dq,avx512vl,bmi2"))) void rows(const RowInputs& in, const RowOutputs& out,
                                                                     std::size_t b, std::size_t e, GhostCursor* ghost,
                                                                     const JPrefetch& prefetch) {
  const double* __restrict x = in.x;
  const double* __restrict v = in.v;
  const double* __restrict w = in.w;
  const Index* __restrict ti = in.ti;
  const Index* __restrict tj = in.tj;
  const __m512d half = _mm512_set1_pd(0.5), one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd();
  std::size_t c = b;
  // A ghost record was written by the other core in this step: its read waits for the line to
  // come over, so the record of the ghost row eight ahead is asked for now.
  constexpr std::uint32_t kGhostAhead = 8;
  for (; c + 8 <= e; c += 8) {
    if constexpr (Ghosts)
      if (ghost->at + kGhostAhead < ghost->end) {
        const double* record = ghost->copy + 9 * ghost->ghost[ghost->at + kGhostAhead];
        _mm_prefetch(reinterpret_cast<const char*>(record), _MM_HINT_T0);
        _mm_prefetch(reinterpret_cast<const char*>(record + 8), _MM_HINT_T0);
      }
    // Sphere j mostly lies a few dozen spheres on from i in the sorted order, in lines the
    // hardware has not fetched yet: with the arrays beyond L2, all four (x, v, w, radius) are
    // asked for two groups ahead, for every row, since the near rows miss as much as the far
    // ones (docs/performance.md, "Prefetching sphere j").
    if constexpr (Prefetch)
      if (c + prefetch.ahead + 8 <= prefetch.rows_end)
        for (int k = 0; k < 8; ++k) {
          const std::size_t later = tj[c + prefetch.ahead + k];
          if (later - prefetch.own_begin >= prefetch.own_end - prefetch.own_begin) continue;
          _mm_prefetch(reinterpret_cast<const char*>(x + 3 * later), _MM_HINT_T0);
          _mm_prefetch(reinterpret_cast<const char*>(v + 3 * later), _MM_HINT_T0);
          _mm_prefetch(reinterpret_cast<const char*>(w + 3 * later), _MM_HINT_T0);
          _mm_prefetch(reinterpret_cast<const char*>(in.radius + later), _MM_HINT_T0);
        }
    // Sphere j's arrays, or its ghost record's (x, v, w contiguous) for another share's sphere.
    const double *xj[8], *vj[8], *wj[8];
    for (int k = 0; k < 8; ++k) {
      const std::size_t j = tj[c + k];
      xj[k] = x + 3 * j;
      vj[k] = v + 3 * j;
      wj[k] = w + 3 * j;
      if constexpr (Ghosts)
        if (ghost->at < ghost->end && ghost->row[ghost->at] == c + k) {
          xj[k] = ghost->copy + 9 * ghost->ghost[ghost->at++];
          vj[k] = xj[k] + 3;
          wj[k] = xj[k] + 6;
        }
    }
    __m256d r[8];
    for (int k = 0; k < 8; ++k) r[k] = _mm256_sub_pd(load3(xj[k]), load3(x + 3 * ti[c + k]));
    Lanes d = transpose(r);
    for (int k = 0; k < 8; ++k) r[k] = _mm256_sub_pd(load3(vj[k]), load3(v + 3 * ti[c + k]));
    const Lanes dv = transpose(r);
    for (int k = 0; k < 8; ++k) r[k] = load3(w + 3 * ti[c + k]);
    const Lanes wi = transpose(r);
    for (int k = 0; k < 8; ++k) r[k] = load3(wj[k]);
    const Lanes wsj = transpose(r);
    // Rows across a periodic face add their image shift s L, those of the group with a non-zero
    // shift only (a masked sum: the others keep their separation, signed zeros included). The
    // shifts' 24 bytes are the rows' (s0 s1 s2) in turn: widened to doubles, then per component.
    std::uint64_t s3[3];
    std::memcpy(s3, in.shift + c, sizeof s3);
    if (s3[0] | s3[1] | s3[2]) {
      const Lanes s = deinterleave(widen(s3[0]), widen(s3[1]), widen(s3[2]));
      const __mmask8 shifted = static_cast<__mmask8>(_mm512_cmpneq_pd_mask(s.x, zero) | _mm512_cmpneq_pd_mask(s.y, zero) |
                                                     _mm512_cmpneq_pd_mask(s.z, zero));
      d.x = _mm512_mask_add_pd(d.x, shifted, d.x, _mm512_mul_pd(s.x, _mm512_set1_pd(in.Lx)));
      d.y = _mm512_mask_add_pd(d.y, shifted, d.y, _mm512_mul_pd(s.y, _mm512_set1_pd(in.Ly)));
      d.z = _mm512_mask_add_pd(d.z, shifted, d.z, _mm512_mul_pd(s.z, _mm512_set1_pd(in.Lz)));
    }
    const __m256i ii = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ti + c));
    const __m256i jj = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(tj + c));
    const __m512d ri = _mm512_i32gather_pd(ii, in.radius, 8), rj = _mm512_i32gather_pd(jj, in.radius, 8);
    // row_geometry, lane by lane.
    const __m512d dist = _mm512_sqrt_pd(
        _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(d.x, d.x), _mm512_mul_pd(d.y, d.y)), _mm512_mul_pd(d.z, d.z)));
    const __m512d gap = _mm512_sub_pd(_mm512_sub_pd(dist, ri), rj);
    const __m512d inv_dist = _mm512_div_pd(one, dist);
    const __m512d nx = _mm512_mul_pd(d.x, inv_dist), ny = _mm512_mul_pd(d.y, inv_dist), nz = _mm512_mul_pd(d.z, inv_dist);
    const __m512d bi = _mm512_add_pd(ri, _mm512_mul_pd(half, gap)), bj = _mm512_add_pd(rj, _mm512_mul_pd(half, gap));
    const __m512d sx = _mm512_add_pd(_mm512_mul_pd(bj, wsj.x), _mm512_mul_pd(bi, wi.x));
    const __m512d sy = _mm512_add_pd(_mm512_mul_pd(bj, wsj.y), _mm512_mul_pd(bi, wi.y));
    const __m512d sz = _mm512_add_pd(_mm512_mul_pd(bj, wsj.z), _mm512_mul_pd(bi, wi.z));
    const __m512d rx = _mm512_sub_pd(dv.x, _mm512_sub_pd(_mm512_mul_pd(sy, nz), _mm512_mul_pd(sz, ny)));
    const __m512d ry = _mm512_sub_pd(dv.y, _mm512_sub_pd(_mm512_mul_pd(sz, nx), _mm512_mul_pd(sx, nz)));
    const __m512d rz = _mm512_sub_pd(dv.z, _mm512_sub_pd(_mm512_mul_pd(sx, ny), _mm512_mul_pd(sy, nx)));
    _mm512_storeu_pd(out.gap + c, gap);
    // active = gap < 0, one byte per row (0 or 1; false for a NaN gap, as the scalar test).
    const std::uint64_t active = _pdep_u64(_mm512_cmp_pd_mask(gap, zero, _CMP_LT_OQ), 0x0101010101010101ull);
    std::memcpy(out.active + c, &active, 8);
    store_rows(out.normal + 3 * c, {nx, ny, nz});
    store_rows(out.rel_v + 3 * c, {rx, ry, rz});
  }
  for (; c < e; ++c) one_row(in, out, c, Ghosts ? ghost : nullptr);
  clear_forces(out, b, e);
}
#undef GF_AVX512
}  // namespace

void rows_avx512(const RowInputs& in, const RowOutputs& out, std::size_t b, std::size_t e, GhostCursor* ghost,
                 const JPrefetch& prefetch) {
  const bool ahead = prefetch.ahead > 0;
  if (ghost) ahead ? rows<true, true>(in, out, b, e, ghost, prefetch) : rows<true, false>(in, out, b, e, ghost, prefetch);
  else ahead ? rows<false, true>(in, out, b, e, nullptr, prefetch) : rows<false, false>(in, out, b, e, nullptr, prefetch);
}
#else
void rows_avx512(const RowInputs&, const RowOutputs&, std::size_t, std::size_t, GhostCursor*, const JPrefetch&) {
  throw std::logic_error("rows_avx512: this build has no AVX-512 kernels (simd::level() cannot be avx512)");
}
#endif

}  // namespace granframe::pair_geometry
