// exp(x) for the capillary laws, one value at a time and eight at a time at AVX-512, with the
// same bits either way, so the wet packing still evolves bit for bit the same at every vector
// level (tests/unit/test_thread_determinism.cpp; this function: tests/laws/test_capillary_exponential.cpp).
// glibc's exp is a call per value that no loop vectorises (docs/performance.md, "The fused
// force pass").
//
// Method: x = n ln2 + r with n = nearest(x / ln2), |r| <= ln2 / 2 (ln2 split in two, Cody and
// Waite, so x - n ln2_hi is exact), exp(r) by its Taylor series to r^13 (truncation below 1e-17)
// by Horner's rule, then times 2^n built in the exponent bits. Plain multiplies and adds, no
// FMA: the build compiles with -ffp-contract=off and the baseline level has no FMA, so every
// form rounds the same operations. The error against std::exp is measured by the tests.
// Outside [-708, 709] (underflow to subnormals, overflow) and for NaN, both forms return
// std::exp's value, so nothing depends on where the range ends.
#pragma once
#include <granframe/detail/simd_rows.hpp>

#include <bit>
#include <cmath>
#include <cstdint>

namespace granframe::capillary {

namespace exponential_detail {
inline constexpr double kLog2e = 1.4426950408889634;
inline constexpr double kLn2Hi = 6.93147180369123816490e-01;  // ln 2, its first 32 bits
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;  // the rest
inline constexpr double kLow = -708.0, kHigh = 709.0;
// 1/k! for k = 13 down to 2, rounded to double.
inline constexpr double kInvFactorial[12] = {
    1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0, 1.0 / 362880.0, 1.0 / 40320.0,
    1.0 / 5040.0,       1.0 / 720.0,       1.0 / 120.0,      1.0 / 24.0,      1.0 / 6.0,      0.5};
}  // namespace exponential_detail

inline double exponential(double x) {
  using namespace exponential_detail;
  if (!(x >= kLow && x <= kHigh)) return std::exp(x);
  const double n = std::nearbyint(x * kLog2e);
  const double r = (x - n * kLn2Hi) - n * kLn2Lo;
  double p = kInvFactorial[0];
  for (int k = 1; k < 12; ++k) p = p * r + kInvFactorial[k];
  p = p * r + 1.0;
  p = p * r + 1.0;
  const auto scale = std::bit_cast<double>(static_cast<std::uint64_t>(static_cast<std::int64_t>(n) + 1023) << 52);
  return p * scale;
}

#if GRANFRAME_SIMD_ROWS
// The same operations on eight lanes; lanes outside the range go through the scalar form.
__attribute__((target("avx512f,avx512dq,avx512vl"))) inline __m512d exponential_avx512(__m512d x) {
  using namespace exponential_detail;
  const __mmask8 inside = _mm512_cmp_pd_mask(x, _mm512_set1_pd(kLow), _CMP_GE_OQ) &
                          _mm512_cmp_pd_mask(x, _mm512_set1_pd(kHigh), _CMP_LE_OQ);
  const __m512d xi = _mm512_maskz_mov_pd(inside, x);  // 0 in the other lanes: no spurious overflow
  const __m512d n = _mm512_roundscale_pd(_mm512_mul_pd(xi, _mm512_set1_pd(kLog2e)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m512d r = _mm512_sub_pd(_mm512_sub_pd(xi, _mm512_mul_pd(n, _mm512_set1_pd(kLn2Hi))),
                                  _mm512_mul_pd(n, _mm512_set1_pd(kLn2Lo)));
  __m512d p = _mm512_set1_pd(kInvFactorial[0]);
  for (int k = 1; k < 12; ++k) p = _mm512_add_pd(_mm512_mul_pd(p, r), _mm512_set1_pd(kInvFactorial[k]));
  const __m512d one = _mm512_set1_pd(1.0);
  p = _mm512_add_pd(_mm512_mul_pd(p, r), one);
  p = _mm512_add_pd(_mm512_mul_pd(p, r), one);
  const __m512i bits = _mm512_slli_epi64(_mm512_add_epi64(_mm512_cvtpd_epi64(n), _mm512_set1_epi64(1023)), 52);
  __m512d out = _mm512_mul_pd(p, _mm512_castsi512_pd(bits));
  if (inside != 0xff) {
    alignas(64) double lanes[8], in[8];
    _mm512_store_pd(lanes, out);
    _mm512_store_pd(in, x);
    for (int l = 0; l < 8; ++l)
      if (!((inside >> l) & 1)) lanes[l] = std::exp(in[l]);
    out = _mm512_load_pd(lanes);
  }
  return out;
}
#endif

}  // namespace granframe::capillary
