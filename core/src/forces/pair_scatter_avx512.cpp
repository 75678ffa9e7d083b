// The force scatter's row loop at AVX-512 (pair_scatter.hpp). Compiled for the baseline like the
// rest of the kernel; only these functions carry the AVX-512 target.
#include "forces/pair_scatter.hpp"

#include "forces/simd_rows.hpp"

#include <stdexcept>
#include <utility>

namespace granframe::pair_scatter {

#if GRANFRAME_SIMD_ROWS
namespace {
#define GF_AVX512 __attribute__((target("avx512f,avx512dq,avx512vl,avx512bw"), always_inline)) inline

// One side's six values of eight rows (a0..a5: lanes 0..7 are the rows), regrouped so that row
// k's first four are half (k / 2) % 2 of rows4[2 (k % 2) + k / 4] and its last two the 128-bit
// lane k / 2 of rows2[k % 2].
struct SideRows {
  __m512d rows4[4];  // rows (0, 2), (4, 6), (1, 3), (5, 7): [a0 a1 a2 a3] of each
  __m512d rows2[2];  // [a4 a5] of rows 0, 2, 4, 6 and of rows 1, 3, 5, 7
};
GF_AVX512 SideRows regroup(__m512d a0, __m512d a1, __m512d a2, __m512d a3, __m512d a4, __m512d a5) {
  const __m512d t0 = _mm512_unpacklo_pd(a0, a1);  // a0 a1 of rows 0 | 2 | 4 | 6
  const __m512d t1 = _mm512_unpackhi_pd(a0, a1);  // of rows 1 | 3 | 5 | 7
  const __m512d t2 = _mm512_unpacklo_pd(a2, a3);
  const __m512d t3 = _mm512_unpackhi_pd(a2, a3);
  const __m512i first = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0), second = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
  return {{_mm512_permutex2var_pd(t0, first, t2), _mm512_permutex2var_pd(t0, second, t2),
           _mm512_permutex2var_pd(t1, first, t3), _mm512_permutex2var_pd(t1, second, t3)},
          {_mm512_unpacklo_pd(a4, a5), _mm512_unpackhi_pd(a4, a5)}};
}
// Row K's first four values and last two.
template <int K>
GF_AVX512 __m256d four(const SideRows& s) {
  const __m512d pair = s.rows4[(K % 2) * 2 + K / 4];
  if constexpr ((K / 2) % 2 == 0) return _mm512_castpd512_pd256(pair);
  else return _mm512_extractf64x4_pd(pair, 1);
}
template <int K>
GF_AVX512 __m128d two(const SideRows& s) {
  return _mm512_extractf64x2_pd(s.rows2[K % 2], K / 2);
}
template <int K>
GF_AVX512 void add_to(double* s, const SideRows& v) {
  _mm256_storeu_pd(s, _mm256_add_pd(_mm256_loadu_pd(s), four<K>(v)));
  _mm_storeu_pd(s + 4, _mm_add_pd(_mm_loadu_pd(s + 4), two<K>(v)));
}

// The active rows of the eight in table order, each to both of its spheres: the scalar loop's
// additions (a lambda would not carry the target: plain templates).
template <bool Foreign, int K>
GF_AVX512 void add_row_of(unsigned active, const Index* ti, const Index* tj, double* sum, std::size_t p0, std::size_t p1,
                          const SideRows& on_i, const SideRows& on_j) {
  if (!(active >> K & 1u)) return;
  add_to<K>(sum + 6 * ti[K], on_i);
  const std::size_t j = tj[K];
  if (Foreign && (j < p0 || j >= p1)) return;
  add_to<K>(sum + 6 * j, on_j);
}
template <bool Foreign, int... K>
GF_AVX512 void add_rows(unsigned active, const Index* ti, const Index* tj, double* sum, std::size_t p0, std::size_t p1,
                        const SideRows& on_i, const SideRows& on_j, std::integer_sequence<int, K...>) {
  (add_row_of<Foreign, K>(active, ti, tj, sum, p0, p1, on_i, on_j), ...);
}

template <bool Foreign, bool Prefetch, bool CohesionZero>
__attribute__((target("avx512f,avx512dq,avx512vl,avx512bw"))) void rows(const PairForceColumns& cols,
                                                                     const Index* __restrict ti, const Index* __restrict tj,
                                                                     const double* __restrict radius, double* __restrict sum,
                                                                     std::size_t r0, std::size_t r1, std::size_t p0,
                                                                     std::size_t p1, std::size_t ahead) {
  using simd::avx512::deinterleave;
  using simd::avx512::Lanes;
  const __m512d half = _mm512_set1_pd(0.5), minus_one = _mm512_set1_pd(-1.0), minus_zero = _mm512_set1_pd(-0.0);
  std::size_t c = r0;
  for (; c + 8 <= r1; c += 8) {
    if constexpr (Prefetch)
      for (std::size_t k = c + ahead; k < c + ahead + 8 && k < r1; ++k) {
        const std::size_t later = tj[k];
        if (!Foreign || (later >= p0 && later < p1)) {
          __builtin_prefetch(sum + 6 * later, 1);
          __builtin_prefetch(sum + 6 * later + 5, 1);
          __builtin_prefetch(radius + later);
        }
      }
    // Active rows of the eight, as bits (any non-zero flag counts, as in the scalar test).
    const unsigned active =
        _mm_cmpneq_epi8_mask(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(cols.active + c)), _mm_setzero_si128());
    if (!active) continue;
    const double* n3 = cols.normal + 3 * c;
    const double* s3 = cols.ft + 3 * c;
    const Lanes n = deinterleave(_mm512_loadu_pd(n3), _mm512_loadu_pd(n3 + 8), _mm512_loadu_pd(n3 + 16));
    const Lanes s = deinterleave(_mm512_loadu_pd(s3), _mm512_loadu_pd(s3 + 8), _mm512_loadu_pd(s3 + 16));
    // pair_load, lane by lane (-fn as a sign flip, as the scalar unary minus).
    const __m512d fn = _mm512_add_pd(_mm512_loadu_pd(cols.fn_contact + c),
                                     CohesionZero ? _mm512_setzero_pd() : _mm512_loadu_pd(cols.fn_cohesion + c));
    const __m512d minus_fn = _mm512_xor_pd(fn, minus_zero);
    const __m512d fx = _mm512_add_pd(_mm512_mul_pd(minus_fn, n.x), s.x);
    const __m512d fy = _mm512_add_pd(_mm512_mul_pd(minus_fn, n.y), s.y);
    const __m512d fz = _mm512_add_pd(_mm512_mul_pd(minus_fn, n.z), s.z);
    const __m512d qx = _mm512_sub_pd(_mm512_mul_pd(n.y, s.z), _mm512_mul_pd(n.z, s.y));
    const __m512d qy = _mm512_sub_pd(_mm512_mul_pd(n.z, s.x), _mm512_mul_pd(n.x, s.z));
    const __m512d qz = _mm512_sub_pd(_mm512_mul_pd(n.x, s.y), _mm512_mul_pd(n.y, s.x));
    const __m512d half_gap = _mm512_mul_pd(half, _mm512_loadu_pd(cols.gap + c));
    const __m256i ii = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ti + c));
    const __m256i jj = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(tj + c));
    const __m512d arm_i = _mm512_add_pd(_mm512_i32gather_pd(ii, radius, 8), half_gap);
    const __m512d arm_j = _mm512_add_pd(_mm512_i32gather_pd(jj, radius, 8), half_gap);
    const SideRows on_i = regroup(fx, fy, fz, _mm512_mul_pd(arm_i, qx), _mm512_mul_pd(arm_i, qy), _mm512_mul_pd(arm_i, qz));
    const SideRows on_j = regroup(_mm512_mul_pd(minus_one, fx), _mm512_mul_pd(minus_one, fy), _mm512_mul_pd(minus_one, fz),
                                  _mm512_mul_pd(arm_j, qx), _mm512_mul_pd(arm_j, qy), _mm512_mul_pd(arm_j, qz));
    add_rows<Foreign>(active, ti + c, tj + c, sum, p0, p1, on_i, on_j, std::make_integer_sequence<int, 8>());
  }
  for (; c < r1; ++c) add_row(cols, ti, tj, radius, sum, c, p0, p1, Foreign);
}
#undef GF_AVX512
}  // namespace

void scatter_rows_avx512(const PairForceColumns& cols, const Index* ti, const Index* tj, const double* radius, double* sum,
                         std::size_t r0, std::size_t r1, std::size_t p0, std::size_t p1, bool foreign, std::size_t ahead) {
  auto run = [&]<bool Foreign, bool Prefetch>() {
    if (cols.cohesion_zero) rows<Foreign, Prefetch, true>(cols, ti, tj, radius, sum, r0, r1, p0, p1, ahead);
    else rows<Foreign, Prefetch, false>(cols, ti, tj, radius, sum, r0, r1, p0, p1, ahead);
  };
  if (foreign && ahead) run.template operator()<true, true>();
  else if (foreign) run.template operator()<true, false>();
  else if (ahead) run.template operator()<false, true>();
  else run.template operator()<false, false>();
}
#else
void scatter_rows_avx512(const PairForceColumns&, const Index*, const Index*, const double*, double*, std::size_t,
                         std::size_t, std::size_t, std::size_t, bool, std::size_t) {
  throw std::logic_error("scatter_rows_avx512: this build has no AVX-512 kernels (simd::level() cannot be avx512)");
}
#endif

}  // namespace granframe::pair_scatter
