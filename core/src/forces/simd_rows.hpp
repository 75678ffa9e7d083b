// Moving a block's rows of a three-component column (a table's normal, relative_velocity, ft, or
// the spheres' position, velocity, spin: three contiguous doubles per row) into a block kernel's
// local arrays at AVX-512: eight rows' components loaded as one vector each and transposed in
// registers, where a scalar loop moves every component through memory on its own
// (docs/performance.md, "Vector levels"). The same values: the bits do not depend on which is used.
//
// gather_rows3_avx512: call only where simd::level() is avx512 (it is compiled for that target
// whatever the caller's; a block kernel of simd::for_blocks is compiled for every level, so it
// tests the level it runs at and keeps its scalar loop for the others). `rows`: the table rows
// of the block's entries first .. first + m (a law's list of rows), or null for the consecutive
// rows first .. first + m. The avx512:: pieces are for code compiled for AVX-512 itself.
// (A block is added back into a column row by row by the scalar loop, not by masked stores:
// a masked store does not forward to the next row's load.)
#pragma once
#include <granframe/simd.hpp>

#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__GNUC__) && defined(__x86_64__)
#if !defined(__clang__)
#pragma GCC diagnostic push
// GCC 12 warns inside its own AVX-512 headers (the undefined operands of the masked forms)
// wherever they are inlined, in this header or in the code that includes it: a false positive,
// silenced for the headers' lines (the warning takes the state at the line it names).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#define GRANFRAME_SIMD_ROWS 1
#endif

namespace granframe::simd {

// out[a][k] = column[3 row(k) + a] for from <= k < m, one component at a time: the form for the
// levels below AVX-512, and the AVX-512 form's rows after its last group of eight.
inline void gather_rows3(const double* __restrict column, const std::uint32_t* rows, std::size_t first, std::size_t m,
                         double (&out)[3][kBlock], std::size_t from = 0) {
  for (std::size_t k = from; k < m; ++k) {
    const std::size_t c = rows ? rows[first + k] : first + k;
    for (int a = 0; a < 3; ++a) out[a][k] = column[3 * c + a];
  }
}

// column[3 (first + k) + a] = in[a][k] for from <= k < m: the inverse of gather_rows3 for
// consecutive rows.
inline void scatter_rows3(const double (&in)[3][kBlock], double* __restrict column, std::size_t first, std::size_t m,
                          std::size_t from = 0) {
  for (std::size_t k = from; k < m; ++k)
    for (int a = 0; a < 3; ++a) column[3 * (first + k) + a] = in[a][k];
}

#if GRANFRAME_SIMD_ROWS
#define GRANFRAME_AVX512_INLINE __attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) inline
// Not always_inline: a block kernel is also compiled for the lower levels, where it calls them.
#define GRANFRAME_AVX512_ROWS __attribute__((target("avx512f,avx512dq,avx512vl"))) inline

namespace avx512 {
// A row's three components as [c0 c1 c2 0]; the masked lane is not read from memory, so the
// last row of a column is loaded safely.
GRANFRAME_AVX512_INLINE __m256d load3(const double* p) { return _mm256_maskz_loadu_pd(0x7, p); }

// The components of eight rows: x, y, z of rows 0..7 in lanes 0..7.
struct Lanes {
  __m512d x, y, z;
};

// Eight rows [c0 c1 c2 _] to their components.
GRANFRAME_AVX512_INLINE Lanes transpose(const __m256d (&r)[8]) {
  const __m512d r01 = _mm512_insertf64x4(_mm512_castpd256_pd512(r[0]), r[1], 1);
  const __m512d r23 = _mm512_insertf64x4(_mm512_castpd256_pd512(r[2]), r[3], 1);
  const __m512d r45 = _mm512_insertf64x4(_mm512_castpd256_pd512(r[4]), r[5], 1);
  const __m512d r67 = _mm512_insertf64x4(_mm512_castpd256_pd512(r[6]), r[7], 1);
  // Indices 0-7 name the first operand's lanes, 8-15 the second's.
  const __m512i xy = _mm512_set_epi64(13, 9, 5, 1, 12, 8, 4, 0);
  const __m512i zz = _mm512_set_epi64(14, 10, 6, 2, 14, 10, 6, 2);
  const __m512d xy03 = _mm512_permutex2var_pd(r01, xy, r23);  // x0 x1 x2 x3 y0 y1 y2 y3
  const __m512d xy47 = _mm512_permutex2var_pd(r45, xy, r67);
  const __m512d z03 = _mm512_permutex2var_pd(r01, zz, r23);  // z0 z1 z2 z3 (twice)
  const __m512d z47 = _mm512_permutex2var_pd(r45, zz, r67);
  return {_mm512_shuffle_f64x2(xy03, xy47, 0x44), _mm512_shuffle_f64x2(xy03, xy47, 0xEE),
          _mm512_shuffle_f64x2(z03, z47, 0x44)};
}

// Eight rows as a column keeps them, in three registers (a = x0 y0 z0 x1 y1 z1 x2 y2, b = z2 x3
// y3 z3 x4 y4 z4 x5, c = y5 z5 x6 y6 z6 x7 y7 z7), to their components.
GRANFRAME_AVX512_INLINE Lanes deinterleave(__m512d a, __m512d b, __m512d c) {
  // The first five or six of each component from a and b, the rest from c.
  const __m512d x = _mm512_permutex2var_pd(a, _mm512_set_epi64(0, 0, 15, 12, 9, 6, 3, 0), b);
  const __m512d y = _mm512_permutex2var_pd(a, _mm512_set_epi64(0, 0, 0, 13, 10, 7, 4, 1), b);
  const __m512d z = _mm512_permutex2var_pd(a, _mm512_set_epi64(0, 0, 0, 14, 11, 8, 5, 2), b);
  return {_mm512_permutex2var_pd(x, _mm512_set_epi64(13, 10, 5, 4, 3, 2, 1, 0), c),
          _mm512_permutex2var_pd(y, _mm512_set_epi64(14, 11, 8, 4, 3, 2, 1, 0), c),
          _mm512_permutex2var_pd(z, _mm512_set_epi64(15, 12, 9, 4, 3, 2, 1, 0), c)};
}

// Eight consecutive rows' components stored as a column keeps them: x0 y0 z0 x1 ... z7.
GRANFRAME_AVX512_INLINE void store_rows(double* out, const Lanes& v) {
  const __m512i a0 = _mm512_set_epi64(10, 2, 0, 9, 1, 0, 8, 0);   // x0 y0 _ x1 y1 _ x2 y2
  const __m512i b0 = _mm512_set_epi64(7, 6, 9, 4, 3, 8, 1, 0);    // z0, z1 into the gaps
  const __m512i a1 = _mm512_set_epi64(5, 0, 12, 4, 0, 11, 3, 0);  // _ x3 y3 _ x4 y4 _ x5
  const __m512i b1 = _mm512_set_epi64(7, 12, 5, 4, 11, 2, 1, 10);  // z2 x3 y3 z3 x4 y4 z4 x5
  const __m512i a2 = _mm512_set_epi64(0, 15, 7, 0, 14, 6, 0, 13);  // y5 _ x6 y6 _ x7 y7 _
  const __m512i b2 = _mm512_set_epi64(15, 6, 5, 14, 3, 2, 13, 0);  // y5 z5 x6 y6 z6 x7 y7 z7
  _mm512_storeu_pd(out, _mm512_permutex2var_pd(_mm512_permutex2var_pd(v.x, a0, v.y), b0, v.z));
  _mm512_storeu_pd(out + 8, _mm512_permutex2var_pd(_mm512_permutex2var_pd(v.x, a1, v.y), b1, v.z));
  _mm512_storeu_pd(out + 16, _mm512_permutex2var_pd(_mm512_permutex2var_pd(v.x, a2, v.y), b2, v.z));
}
}  // namespace avx512

// out[a][k] = column[3 row(k) + a] for k < m.
GRANFRAME_AVX512_ROWS void gather_rows3_avx512(const double* __restrict column, const std::uint32_t* rows,
                                              std::size_t first, std::size_t m, double (&out)[3][kBlock]) {
  std::size_t k = 0;
  for (; k + 8 <= m; k += 8) {
    __m256d r[8];
    for (int q = 0; q < 8; ++q) r[q] = avx512::load3(column + 3 * (rows ? rows[first + k + q] : first + k + q));
    const avx512::Lanes v = avx512::transpose(r);
    _mm512_storeu_pd(out[0] + k, v.x);
    _mm512_storeu_pd(out[1] + k, v.y);
    _mm512_storeu_pd(out[2] + k, v.z);
  }
  gather_rows3(column, rows, first, m, out, k);
}

// out[a][k] = column[3 (first + k) + a] for the consecutive rows k < m: three whole vectors a group
// of eight, deinterleaved in registers.
GRANFRAME_AVX512_ROWS void load_rows3_avx512(const double* __restrict column, std::size_t first, std::size_t m,
                                            double (&out)[3][kBlock]) {
  std::size_t k = 0;
  for (; k + 8 <= m; k += 8) {
    const double* p = column + 3 * (first + k);
    const avx512::Lanes v = avx512::deinterleave(_mm512_loadu_pd(p), _mm512_loadu_pd(p + 8), _mm512_loadu_pd(p + 16));
    _mm512_storeu_pd(out[0] + k, v.x);
    _mm512_storeu_pd(out[1] + k, v.y);
    _mm512_storeu_pd(out[2] + k, v.z);
  }
  gather_rows3(column, nullptr, first, m, out, k);
}

// flags[k] |= (values[k] != 0) for k < m in whole groups of eight; returns how many it took.
__attribute__((target("avx512f,avx512dq,avx512vl,bmi2"))) inline std::size_t or_flags_avx512(std::uint8_t* flags,
                                                                                          const double* values,
                                                                                          std::size_t m) {
  std::size_t k = 0;
  for (; k + 8 <= m; k += 8) {
    const __mmask8 set = _mm512_cmp_pd_mask(_mm512_loadu_pd(values + k), _mm512_setzero_pd(), _CMP_NEQ_UQ);
    std::uint64_t bytes;
    std::memcpy(&bytes, flags + k, 8);
    bytes |= _pdep_u64(set, 0x0101010101010101ull);
    std::memcpy(flags + k, &bytes, 8);
  }
  return k;
}

// column[3 (first + k) + a] = in[a][k] for k < m: whole groups of eight in registers, the rest
// by scatter_rows3.
GRANFRAME_AVX512_ROWS void scatter_rows3_avx512(const double (&in)[3][kBlock], double* __restrict column,
                                               std::size_t first, std::size_t m) {
  std::size_t k = 0;
  for (; k + 8 <= m; k += 8)
    avx512::store_rows(column + 3 * (first + k),
                       avx512::Lanes{_mm512_loadu_pd(in[0] + k), _mm512_loadu_pd(in[1] + k), _mm512_loadu_pd(in[2] + k)});
  scatter_rows3(in, column, first, m, k);
}

#undef GRANFRAME_AVX512_INLINE
#undef GRANFRAME_AVX512_ROWS
#else
// Without the AVX-512 forms (another compiler or CPU family, where simd::level() is never
// avx512): the plain loop, so that code calling it compiles everywhere.
inline void gather_rows3_avx512(const double* __restrict column, const std::uint32_t* rows, std::size_t first,
                                std::size_t m, double (&out)[3][kBlock]) {
  gather_rows3(column, rows, first, m, out);
}
inline void scatter_rows3_avx512(const double (&in)[3][kBlock], double* __restrict column, std::size_t first,
                                 std::size_t m) {
  scatter_rows3(in, column, first, m);
}
inline std::size_t or_flags_avx512(std::uint8_t*, const double*, std::size_t) { return 0; }
inline void load_rows3_avx512(const double* __restrict column, std::size_t first, std::size_t m, double (&out)[3][kBlock]) {
  gather_rows3(column, nullptr, first, m, out);
}
#endif

}  // namespace granframe::simd

#if GRANFRAME_SIMD_ROWS && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
