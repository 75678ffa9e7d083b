// The capillary laws' exponential (plugins/capillary/exponential.hpp): close to std::exp
// everywhere, exactly std::exp outside its range, and the same bits at AVX-512 as one at a time.
#include <catch2/catch.hpp>

#include <capillary/exponential.hpp>
#include <granframe/simd.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

using granframe::capillary::exponential;

namespace {

// Distance in units in the last place between two finite positive doubles.
std::int64_t ulps(double a, double b) {
  const auto x = std::bit_cast<std::int64_t>(a), y = std::bit_cast<std::int64_t>(b);
  return x > y ? x - y : y - x;
}

// 1e6 points over the whole range and 1e6 where the laws use it (a gap over a decay length of
// up to 40: -40 <= x <= 0), the two ends and the points around zero.
std::vector<double> points() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> all(-708.0, 709.0), used(-40.0, 0.0);
  std::vector<double> x;
  for (int k = 0; k < 1000000; ++k) x.push_back(all(rng));
  for (int k = 0; k < 1000000; ++k) x.push_back(used(rng));
  for (double v : {-708.0, 709.0, 0.0, -0.0, 1e-300, -1e-300, 0.5 * std::log(2.0), -0.5 * std::log(2.0), -1e-17, 1e-17})
    x.push_back(v);
  return x;
}

}  // namespace

TEST_CASE("capillary exponential: within 2 ulps of std::exp over [-708, 709], std::exp beyond", "[capillary][exp]") {
  std::int64_t worst = 0;
  double worst_x = 0;
  for (double x : points()) {
    const std::int64_t d = ulps(exponential(x), std::exp(x));
    if (d > worst) worst = d, worst_x = x;
  }
  INFO("largest difference " << worst << " ulps, at x = " << worst_x);
  CHECK(worst <= 2);
  CHECK(exponential(0.0) == 1.0);
  CHECK(exponential(-0.0) == 1.0);
  // Outside the range: std::exp's own values, subnormals and overflow included.
  for (double x : {-708.5, -745.0, -800.0, 709.5, 710.0, -std::numeric_limits<double>::infinity(),
                   std::numeric_limits<double>::infinity()})
    CHECK(std::bit_cast<std::uint64_t>(exponential(x)) == std::bit_cast<std::uint64_t>(std::exp(x)));
  CHECK(std::isnan(exponential(std::numeric_limits<double>::quiet_NaN())));
}

#if GRANFRAME_SIMD_ROWS
TEST_CASE("capillary exponential: eight lanes at AVX-512 give the bits of the scalar form", "[capillary][exp][simd]") {
  if (granframe::simd::level() != granframe::simd::Level::avx512) {
    // ctest reports the case as skipped on this line (SKIP_REGULAR_EXPRESSION, tests/CMakeLists.txt).
    WARN("SKIPPED: no AVX-512 on this CPU, the eight-lane form is not run");
    return;
  }
  std::vector<double> x = points();
  // Lanes out of the range and NaNs among in-range ones.
  for (double v : {-800.0, 710.0, std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()})
    for (int k = 0; k < 5; ++k) x.insert(x.begin() + 3 * k + 1, v);
  while (x.size() % 8) x.push_back(-1.0);
  std::vector<double> wide(x.size());
  [&]() __attribute__((target("avx512f,avx512dq,avx512vl"))) {
    for (std::size_t k = 0; k < x.size(); k += 8)
      _mm512_storeu_pd(wide.data() + k, granframe::capillary::exponential_avx512(_mm512_loadu_pd(x.data() + k)));
  }();
  std::size_t differ = 0;
  for (std::size_t k = 0; k < x.size(); ++k)
    differ += std::bit_cast<std::uint64_t>(wide[k]) != std::bit_cast<std::uint64_t>(exponential(x[k]));
  CHECK(differ == 0);
}
#endif
