// simd.hpp's pieces on their own: the by-value min/max agree with std::min/max bit for bit
// (signed zeros and NaN included), for_blocks visits every row of its range exactly once in
// blocks of at most kBlock rows (one and two threads), for_shares / for_ranges follow the
// kernel's thread shares, and set_level never goes above what the CPU has. The physics at every level is compared in test_thread_determinism.cpp.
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

// for_shares and for_ranges: each thread on its share when the shares cover the range (the
// rows of share k run on thread k), every row once, and the plain split otherwise.
TEST_CASE("for_shares and for_ranges visit every row once and follow the shares that cover the range", "[simd]") {
  const int threads_before = omp_get_max_threads();
  omp_set_num_threads(2);
  const std::size_t n = 9000;
  const std::vector<std::size_t> shares{0, 6000, n};  // uneven on purpose
  for (const bool blocks : {true, false})
    for (const auto& given : {shares, std::vector<std::size_t>{}, std::vector<std::size_t>{0, 10, 20}}) {
      INFO((blocks ? "for_shares" : "for_ranges") << ", " << given.size() << " share bounds");
      std::vector<int> visits(n, 0), thread_of(n, -1);
      std::vector<int> too_big(1, 0);
      int *v = visits.data(), *who = thread_of.data(), *big = too_big.data();
      auto kernel = [=](std::size_t b, std::size_t e) {
        if (blocks && e - b > simd::kBlock) big[0] = 1;
        for (std::size_t c = b; c < e; ++c) {
          ++v[c];
          who[c] = omp_get_thread_num();
        }
      };
      if (blocks) simd::for_shares(simd::level(), 0, n, 100, given, kernel);
      else simd::for_ranges(0, n, 100, given, kernel);
      CHECK(too_big[0] == 0);
      std::size_t wrong = 0;
      for (int x : visits) wrong += x != 1;
      CHECK(wrong == 0);
      if (given == shares) {
        std::size_t misplaced = 0;  // share k on thread k (the runtime gave two threads)
        for (std::size_t c = 0; c < n; ++c) misplaced += thread_of[c] != (c < 6000 ? 0 : 1);
        CHECK(misplaced == 0);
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
