// The vector layer's exponential (granframe/simd_math.hpp): close to std::exp everywhere,
// exactly std::exp outside its range, and the block form's bits those of the scalar form at every
// vector level.
#include <catch2/catch.hpp>

#include <granframe/simd.hpp>
#include <granframe/simd_math.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

using granframe::simd::exponential;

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

TEST_CASE("simd exponential: within 2 ulps of std::exp over [-708, 709], std::exp beyond", "[simd][exp]") {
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

TEST_CASE("simd exponentials: the block form gives the bits of the scalar form at every vector level", "[simd][exp]") {
  using granframe::simd::Level;
  std::vector<double> x = points();
  // Values out of the range and NaNs among in-range ones.
  for (double v : {-800.0, 710.0, std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()})
    for (int k = 0; k < 5; ++k) x.insert(x.begin() + 3 * k + 1, v);
  for (const Level level : {Level::baseline, Level::avx2, Level::avx512}) {
    INFO("level " << granframe::simd::name(level));
    if (level > granframe::simd::highest_supported()) {
      // ctest reports the case as skipped on this line (SKIP_REGULAR_EXPRESSION, tests/CMakeLists.txt).
      WARN("SKIPPED: the CPU lacks " << granframe::simd::name(level) << ", its block form is not run");
      continue;
    }
    std::vector<double> block(x.size());
    granframe::simd::run(level, [&] {
      for (std::size_t k = 0; k < x.size(); k += 64)
        granframe::simd::exponentials(x.data() + k, block.data() + k, std::min<std::size_t>(64, x.size() - k));
    });
    std::size_t differ = 0;
    for (std::size_t k = 0; k < x.size(); ++k)
      differ += std::bit_cast<std::uint64_t>(block[k]) != std::bit_cast<std::uint64_t>(exponential(x[k]));
    CHECK(differ == 0);
  }
}
