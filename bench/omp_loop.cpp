// How much two OpenMP threads can give on this machine, without granframe: a loop of the
// geometry's shape (a random read, a square root and a division per element, 30 000 elements,
// 8000-element lookup) timed with 1 and 2 threads. docs/performance.md compares it with the
// kernel's own 2-thread figures. Build and run:
//   g++ -O3 -fopenmp -fno-math-errno bench/omp_loop.cpp -o /tmp/omp_loop
//   OMP_WAIT_POLICY=active /tmp/omp_loop; OMP_WAIT_POLICY=passive /tmp/omp_loop
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  const int n = 30000, lookups = 8000, repeats = 2000;
  std::vector<double> a(n), b(n), x(3 * lookups, 1.0);
  std::vector<unsigned> idx(n);
  for (int i = 0; i < n; ++i) {
    a[i] = i * 0.5 + 1;
    idx[i] = (i * 7919u) % lookups;
  }
  for (int threads = 1; threads <= 2; ++threads) {
    omp_set_num_threads(threads);
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) {
#pragma omp parallel for schedule(static)
      for (int c = 0; c < n; ++c) {
        const double d = x[3 * idx[c]] - a[c];
        b[c] = std::sqrt(d * d + a[c]) / (a[c] + 1.0);
      }
    }
    const double us = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats * 1e6;
    std::printf("threads %d: %.1f us per loop (checksum %.6g)\n", threads, us, b[n / 2]);
  }
}
