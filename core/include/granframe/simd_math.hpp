// Functions of the vector layer that a law calls on a block's arrays: exp(x) one value at a time
// (exponential) and over a block (exponentials), with the same bits either way and at every
// vector level, so that a law using it evolves bit for bit the same at every level
// (tests/unit/test_simd_math.cpp). glibc's exp is a call per value that no loop vectorises.
//
// Method: x = n ln2 + r with n = nearest(x / ln2), |r| <= ln2 / 2 (ln2 split in two, Cody and
// Waite, so x - n ln2_hi is exact), exp(r) by its Taylor series to r^13 (truncation below 1e-17)
// by Horner's rule, then times 2^n built in the exponent bits. Plain multiplies and adds, no FMA:
// the SDK compiles with -ffp-contract=off and the baseline level has no FMA, so every form rounds
// the same operations. Outside [-708, 709] (underflow to subnormals, overflow) and for NaN, both
// forms return std::exp's value, so nothing depends on where the range ends.
#pragma once
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace granframe::simd {

namespace exponential_detail {
inline constexpr double kLog2e = 1.4426950408889634;
inline constexpr double kLn2Hi = 6.93147180369123816490e-01;  // ln 2, its first 32 bits
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;  // the rest
inline constexpr double kLow = -708.0, kHigh = 709.0;
// 1.5 2^52: y + kRound - kRound rounds |y| < 2^51 to the nearest integer, ties to even (as
// nearbyint does), and leaves that integer in the low bits of y + kRound.
inline constexpr double kRound = 6755399441055744.0;
// 1/k! for k = 13 down to 2, rounded to double.
inline constexpr double kInvFactorial[12] = {
    1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0, 1.0 / 362880.0, 1.0 / 40320.0,
    1.0 / 5040.0,       1.0 / 720.0,       1.0 / 120.0,      1.0 / 24.0,      1.0 / 6.0,      0.5};

// exp(x) for x in [kLow, kHigh], branch-free.
inline double exponential_inside(double x) {
  const double t = x * kLog2e + kRound;
  const double n = t - kRound;
  const double r = (x - n * kLn2Hi) - n * kLn2Lo;
  double p = kInvFactorial[0];
  for (int k = 1; k < 12; ++k) p = p * r + kInvFactorial[k];
  p = p * r + 1.0;
  p = p * r + 1.0;
  // 2^n: n + 1023 into the exponent field (the bits of t above n's shift out).
  const auto scale = std::bit_cast<double>((std::bit_cast<std::uint64_t>(t) + 1023) << 52);
  return p * scale;
}
}  // namespace exponential_detail

inline double exponential(double x) {
  using namespace exponential_detail;
  if (!(x >= kLow && x <= kHigh)) return std::exp(x);
  return exponential_inside(x);
}

// out[k] = exponential(x[k]) for k < m: one loop without a branch, which vectorises at the
// caller's level, then std::exp for the values outside the range.
inline void exponentials(const double* __restrict x, double* __restrict out, std::size_t m) {
  using namespace exponential_detail;
  for (std::size_t k = 0; k < m; ++k) {
    const bool inside = x[k] >= kLow && x[k] <= kHigh;
    out[k] = exponential_inside(inside ? x[k] : 0.0);  // 0: no overflow in the lanes not used
  }
  for (std::size_t k = 0; k < m; ++k)
    if (!(x[k] >= kLow && x[k] <= kHigh)) out[k] = std::exp(x[k]);
}

}  // namespace granframe::simd
