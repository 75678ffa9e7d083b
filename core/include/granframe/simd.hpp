// Vector instruction sets chosen at run time. A hot loop is written once, as a lambda over a
// block of rows; simd::for_blocks runs it compiled for AVX-512, AVX2 or the x86-64 baseline,
// the widest the CPU (and GRANFRAME_SIMD) allows. The binary stays portable (no -march=native)
// and the numbers do not depend on the level: the build forbids contraction into fused
// multiply-adds (-ffp-contract=off, an interface option of the SDK) and reassociation, and
// vector square roots, divisions, products, sums, min/max and selects round exactly as their
// scalar forms do. tests/unit/test_simd.cpp runs scenes at every level and compares bit for bit.
//
// Why: a contact law's square roots and divisions are throughput-bound, and a vector unit
// retires a pair for eight rows in about the time a scalar pair takes (docs/performance.md,
// "Vector levels"). Random reads of particle j keep a whole law loop from
// vectorising, so a block kernel first gathers its rows into small local arrays (scalar),
// then does the arithmetic over them (vectorised), then stores.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>
#if defined(_OPENMP)
#include <omp.h>
#endif

namespace granframe::simd {

enum class Level : int { baseline = 0, avx2 = 1, avx512 = 2 };

// The level loops run at: the widest the CPU supports, lowered by the environment variable
// GRANFRAME_SIMD=baseline|avx2|avx512 (a higher level than the CPU has is refused with a warning
// on stderr and the CPU's own used). Decided once per process.
Level level();
const char* name(Level level);
// The widest level this CPU (and operating system) can run, whatever GRANFRAME_SIMD says.
Level highest_supported();
// For tests: run at `level` from now on (clamped to what the CPU supports); returns the previous.
Level set_level(Level level);

// std::min / std::max by value: the same result, NaN operands included (min(a, b) is a unless
// b < a), but a select of values the vectoriser takes, where std::min's select of references
// becomes a load through a chosen address that keeps a loop scalar.
inline double min(double a, double b) { return b < a ? b : a; }
inline double max(double a, double b) { return a < b ? b : a; }

// Rows per block: the local arrays of a block kernel stay in L1 and give the vectoriser whole
// AVX-512 registers.
inline constexpr std::size_t kBlock = 64;

// The entries k < m (m <= kBlock) where flag[k] != 0.0, in ascending order, written to rows[0 ..
// n - 1]; returns n. A block kernel's list of the few rows a costly expression is needed for (a
// loop appending to a list stays scalar; at AVX-512 this is a compress of eight flags at a time).
std::size_t list_where(const double* flag, std::size_t m, std::uint32_t* rows);

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
// flatten: the lambda (and what it calls) is inlined and compiled with the wrapper's target.
template <class F>
__attribute__((target("avx512f,avx512dq,avx512vl,avx512bw,avx2,bmi2,popcnt"), flatten, noinline)) void run_avx512(const F& f) {
  f();
}
template <class F>
__attribute__((target("avx2,bmi2,popcnt"), flatten, noinline)) void run_avx2(const F& f) {
  f();
}
template <class F>
__attribute__((flatten, noinline)) void run_baseline(const F& f) {
  f();
}
template <class F>
inline void run(Level lv, const F& f) {
  switch (lv) {
    case Level::avx512: run_avx512(f); break;
    case Level::avx2: run_avx2(f); break;
    default: run_baseline(f); break;
  }
}
#else
template <class F>
inline void run(Level, const F& f) {
  f();
}
#endif

// kernel(begin, end) over consecutive blocks of at most kBlock rows covering [begin, end), each
// block compiled for `lv`; the blocks are shared among the OpenMP threads (static schedule) when
// the range has more than `parallel_above` rows. The kernel must write only its own rows (or
// thread-private data): then the result does not depend on the thread count. OpenMP outlines a
// parallel region before the wrapper's target applies, hence a dispatch per block, not per loop.
template <class Kernel>
void for_blocks(Level lv, std::size_t begin, std::size_t end, std::size_t parallel_above, const Kernel& kernel) {
  if (end <= begin) return;
  const std::ptrdiff_t blocks = static_cast<std::ptrdiff_t>((end - begin + kBlock - 1) / kBlock);
#pragma omp parallel for schedule(static) if (end - begin > parallel_above)
  for (std::ptrdiff_t k = 0; k < blocks; ++k) {
    const std::size_t b = begin + static_cast<std::size_t>(k) * kBlock;
    const std::size_t e = std::min(end, b + kBlock);
    run(lv, [&] { kernel(b, e); });
  }
}

// Whether `shares` splits exactly [begin, end) into at least two parts (for_ranges, for_shares).
inline bool covers(const std::vector<std::size_t>& shares, std::size_t begin, std::size_t end) {
  return shares.size() >= 3 && shares.front() == begin && shares.back() == end;
}

// kernel(first, last) called once per thread on its part of [begin, end) (any length): the
// parts of `shares` when it covers exactly that range with at least two parts, else equal
// contiguous parts when the range has more than `parallel_above` rows, else one call. For plain
// loops over a range, compiled as the caller is (no vector level: a short law loop the compiler
// vectorises in place loses more in the level wrappers than it gains).
template <class Kernel>
void for_ranges(std::size_t begin, std::size_t end, std::size_t parallel_above, const std::vector<std::size_t>& shares,
                const Kernel& kernel) {
  if (end <= begin) return;
  const bool follow = covers(shares, begin, end);
  if (!follow && end - begin <= parallel_above) {
    kernel(begin, end);
    return;
  }
#pragma omp parallel num_threads(follow ? static_cast<int>(shares.size()) - 1 : omp_get_max_threads())
  {
#if defined(_OPENMP)
    const int threads = omp_get_num_threads(), me = omp_get_thread_num();
#else
    const int threads = 1, me = 0;
#endif
    if (follow) {
      const int parts = static_cast<int>(shares.size()) - 1;
      for (int k = me; k < parts; k += threads) kernel(shares[k], shares[k + 1]);
    } else {
      const std::size_t n = end - begin, q = n / threads, r = n % threads;
      const std::size_t first = begin + me * q + std::min<std::size_t>(me, r);
      const std::size_t last = first + q + (static_cast<std::size_t>(me) < r ? 1 : 0);
      if (last > first) kernel(first, last);
    }
  }
}

// kernel(begin, end) over [begin, end) cut at `shares` (thread k takes [shares[k], shares[k+1]),
// in blocks of at most kBlock rows each compiled for `lv`), when `shares` covers exactly that
// range with at least two parts: the kernel's split of a table among its threads
// (ContactTable::thread_rows). Otherwise as for_blocks. The same contract as for_blocks: a
// kernel writes only its own rows, so the split changes where the work runs, never the numbers.
template <class Kernel>
void for_shares(Level lv, std::size_t begin, std::size_t end, std::size_t parallel_above, const std::vector<std::size_t>& shares,
                const Kernel& kernel) {
  if (!covers(shares, begin, end)) {
    for_blocks(lv, begin, end, parallel_above, kernel);
    return;
  }
  for_ranges(begin, end, parallel_above, shares, [&](std::size_t first, std::size_t last) {
    for (std::size_t b = first; b < last; b += kBlock) {
      const std::size_t e = std::min(last, b + kBlock);
      run(lv, [&] { kernel(b, e); });
    }
  });
}

}  // namespace granframe::simd
