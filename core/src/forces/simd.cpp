// Which vector level the block kernels of simd.hpp run at (detected once per process).
#include <granframe/simd.hpp>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace granframe::simd {
namespace {

Level detect() {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  __builtin_cpu_init();
  // The features the wrappers of simd.hpp compile for; libgcc also checks that the operating
  // system saves the vector registers (XGETBV).
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("popcnt"))
    return Level::avx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("popcnt")) return Level::avx2;
#endif
  return Level::baseline;
}

Level from_environment(Level cpu) {
  const char* asked = std::getenv("GRANFRAME_SIMD");
  if (!asked || !*asked) return cpu;
  for (Level l : {Level::baseline, Level::avx2, Level::avx512}) {
    if (std::strcmp(asked, name(l)) != 0) continue;
    if (static_cast<int>(l) > static_cast<int>(cpu)) {
      std::fprintf(stderr, "granframe: GRANFRAME_SIMD=%s: this CPU supports at most %s; using %s\n", asked, name(cpu), name(cpu));
      return cpu;
    }
    return l;
  }
  std::fprintf(stderr, "granframe: GRANFRAME_SIMD=%s: expected baseline, avx2 or avx512; using %s\n", asked, name(cpu));
  return cpu;
}

std::atomic<int>& current() {
  static std::atomic<int> level{static_cast<int>(from_environment(highest_supported()))};
  return level;
}

}  // namespace

Level highest_supported() {
  static const Level cpu = detect();
  return cpu;
}

Level level() { return static_cast<Level>(current().load(std::memory_order_relaxed)); }

Level set_level(Level wanted) {
  const int cap = static_cast<int>(highest_supported());
  const int l = std::min(static_cast<int>(wanted), cap);
  return static_cast<Level>(current().exchange(l));
}

const char* name(Level level) {
  switch (level) {
    case Level::avx512: return "avx512";
    case Level::avx2: return "avx2";
    default: return "baseline";
  }
}

namespace {
std::size_t list_where_scalar(const double* flag, std::size_t from, std::size_t m, std::uint32_t* rows, std::size_t n) {
  for (std::size_t k = from; k < m; ++k) {
    rows[n] = static_cast<std::uint32_t>(k);
    n += flag[k] != 0.0;
  }
  return n;
}

#if defined(__GNUC__) && defined(__x86_64__)
__attribute__((target("avx512f,avx512dq,avx512vl"))) std::size_t list_where_avx512(const double* flag, std::size_t m,
                                                                                  std::uint32_t* rows) {
  std::size_t n = 0, k = 0;
  __m256i index = _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0);
  for (; k + 8 <= m; k += 8, index = _mm256_add_epi32(index, _mm256_set1_epi32(8))) {
    const __mmask8 set = _mm512_cmp_pd_mask(_mm512_loadu_pd(flag + k), _mm512_setzero_pd(), _CMP_NEQ_UQ);
    _mm256_mask_compressstoreu_epi32(rows + n, set, index);
    n += static_cast<std::size_t>(__builtin_popcount(set));
  }
  return list_where_scalar(flag, k, m, rows, n);
}
#endif
}  // namespace

std::size_t list_where(const double* flag, std::size_t m, std::uint32_t* rows) {
#if defined(__GNUC__) && defined(__x86_64__)
  if (level() == Level::avx512) return list_where_avx512(flag, m, rows);
#endif
  return list_where_scalar(flag, 0, m, rows, 0);
}

}  // namespace granframe::simd
