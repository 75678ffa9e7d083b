// simd.hpp's pieces on their own: the by-value min/max agree with std::min/max bit for bit
// (signed zeros and NaN included), for_blocks visits every row of its range exactly once in
// blocks of at most kBlock rows (one and two threads), and set_level never goes above what the
// CPU has. The physics at every level is compared in test_thread_determinism.cpp.
#include <granframe/simd.hpp>

#include <catch2/catch.hpp>
#include <omp.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <vector>

using namespace granframe;

TEST_CASE("simd::min and simd::max return what std::min and std::max return, NaN and signed zeros included", "[simd]") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<double> values{-inf, -1.5, -0.0, 0.0, 1e-300, 2.0, inf, nan};
  for (double a : values)
    for (double b : values) {
      INFO("a = " << a << ", b = " << b);
      CHECK(std::bit_cast<std::uint64_t>(simd::min(a, b)) == std::bit_cast<std::uint64_t>(std::min(a, b)));
      CHECK(std::bit_cast<std::uint64_t>(simd::max(a, b)) == std::bit_cast<std::uint64_t>(std::max(a, b)));
    }
}

TEST_CASE("for_blocks visits every row of its range once, in blocks of at most kBlock rows", "[simd]") {
  const int threads_before = omp_get_max_threads();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    for (std::size_t begin : {std::size_t{0}, std::size_t{5}})
      for (std::size_t end : {begin, begin + 1, begin + 64, begin + 130, begin + 9000}) {
        INFO("threads " << threads << ", rows [" << begin << ", " << end << ")");
        std::vector<int> visits(end + 3, 0);
        std::vector<int> too_big(1, 0);
        int* v = visits.data();
        int* big = too_big.data();
        // 100 rows above which the blocks are shared among threads: the 9000-row range goes parallel
        simd::for_blocks(simd::level(), begin, end, 100, [=](std::size_t b, std::size_t e) {
          if (e - b > simd::kBlock || e <= b) big[0] = 1;  // any thread may set it: same value
          for (std::size_t c = b; c < e; ++c) ++v[c];
        });
        CHECK(too_big[0] == 0);
        std::size_t wrong = 0;
        for (std::size_t c = 0; c < visits.size(); ++c) wrong += visits[c] != (c >= begin && c < end ? 1 : 0);
        CHECK(wrong == 0);
      }
  }
  omp_set_num_threads(threads_before);
}

TEST_CASE("set_level is clamped to what the CPU supports and restores", "[simd]") {
  const simd::Level before = simd::level();
  const simd::Level top = simd::highest_supported();
  simd::set_level(simd::Level::avx512);
  CHECK(static_cast<int>(simd::level()) == std::min(static_cast<int>(simd::Level::avx512), static_cast<int>(top)));
  simd::set_level(simd::Level::baseline);
  CHECK(simd::level() == simd::Level::baseline);
  simd::set_level(before);
  CHECK(simd::level() == before);
  CHECK(std::string(simd::name(simd::Level::avx2)) == "avx2");
}
