// How much two OpenMP threads can give on this machine, without granframe, for three kinds of
// loop, each timed with 1 and 2 threads (same total work):
//   latency:    the geometry's shape (a random read, a square root and a division per element,
//               30 000 elements, 8000-element lookup), scalar: bound by the sqrt/div latency;
//   throughput: the same arithmetic vectorised (AVX2, independent elements): bound by the
//               execution units;
//   memory:     a streaming triad over three 24 MB arrays: bound by the memory bandwidth;
//   sync:       an empty parallel region and a barrier, 2 threads;
//   update / update-shared: an integrator's kick and drift over 8000 spheres (three arrays of
//               3 doubles), alone, then with a loop between updates in which each thread reads
//               the spheres the *other* thread updates (as a pass split differently over the
//               spheres would): only the update is timed.
// Two independent cores scale the first four ~2x; two hardware threads of one core (SMT) scale
// the latency-bound loop and not the others. update-shared measures what moving cache lines
// between the cores costs, the floor under the kernel's 2-thread step (bench/HISTORY.md has the
// comparison). Build and run:
//   g++ -O3 -fopenmp -fno-math-errno -mavx2 bench/omp_loop.cpp -o /tmp/omp_loop
//   OMP_WAIT_POLICY=active /tmp/omp_loop; OMP_WAIT_POLICY=passive /tmp/omp_loop
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

namespace {

template <class Loop>
void time_it(const char* what, int repeats, Loop loop) {
  double one = 0;
  for (int threads = 1; threads <= 2; ++threads) {
    omp_set_num_threads(threads);
    loop();  // warm-up
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) loop();
    const double us = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats * 1e6;
    if (threads == 1) one = us;
    std::printf("%-10s threads %d: %9.1f us per loop%s", what, threads, us, threads == 1 ? "\n" : "");
    if (threads == 2) std::printf("   speed-up %.2f\n", one / us);
  }
}

}  // namespace

int main() {
  const int n = 30000, lookups = 8000;
  std::vector<double> a(n), b(n), x(3 * lookups, 1.0);
  std::vector<unsigned> idx(n);
  for (int i = 0; i < n; ++i) {
    a[i] = i * 0.5 + 1;
    idx[i] = (i * 7919u) % lookups;
  }
  time_it("latency", 2000, [&] {
#pragma omp parallel for schedule(static)
    for (int c = 0; c < n; ++c) {
      const double d = x[3 * idx[c]] - a[c];
      b[c] = std::sqrt(d * d + a[c]) / (a[c] + 1.0);
    }
  });
  time_it("throughput", 2000, [&] {
#pragma omp parallel for schedule(static)
    for (int c = 0; c < n; ++c) b[c] = std::sqrt(a[c] * a[c] + a[c]) / (a[c] + 1.0);
  });
  const std::size_t big = 3'000'000;
  std::vector<double> p(big, 1.0), q(big, 2.0), r(big, 0.0);
  time_it("memory", 50, [&] {
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < big; ++k) r[k] = p[k] + 1.5 * q[k];
  });
  const int spheres = 8000;
  std::vector<double> pos(3 * spheres, 1.0), vel(3 * spheres, 0.1), force(3 * spheres, 1e-3);
  double sink = 0;
  for (const bool shared : {false, true}) {
    double one = 0;
    for (int threads = 1; threads <= 2; ++threads) {
      omp_set_num_threads(threads);
      double update = 0;
      const int repeats = 4000;
      for (int rep = 0; rep < repeats; ++rep) {
        if (shared) {
#pragma omp parallel for schedule(static) reduction(+ : sink)
          for (int k = 0; k < spheres; ++k) sink += pos[3 * (spheres - 1 - k)] + vel[3 * (spheres - 1 - k) + 1];
        }
        const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(static)
        for (int i = 0; i < spheres; ++i)
          for (int a = 0; a < 3; ++a) {
            vel[3 * i + a] += 5e-7 * force[3 * i + a];
            pos[3 * i + a] += 1e-6 * vel[3 * i + a];
          }
        update += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      }
      const double us = update / repeats * 1e6;
      if (threads == 1) one = us;
      std::printf("%-10s threads %d: %9.1f us per loop", shared ? "upd-shared" : "update", threads, us);
      if (threads == 2) std::printf("   speed-up %.2f", one / us);
      std::printf("\n");
    }
  }
  // What synchronising two threads costs: an empty parallel region (a fork and a join) and a
  // barrier inside one region; each is a few cache lines moving between the cores.
  {
    omp_set_num_threads(2);
    constexpr int repeats = 20000;
    volatile int touched = 0;
    auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) {
#pragma omp parallel
      touched = omp_get_thread_num();
    }
    const double region = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats * 1e6;
    t0 = std::chrono::steady_clock::now();
#pragma omp parallel
    for (int r = 0; r < repeats; ++r) {
#pragma omp barrier
    }
    const double barrier = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats * 1e6;
    std::printf("sync       threads 2: %9.2f us per parallel region, %.2f us per barrier\n", region, barrier);
  }
  std::printf("(checksums %.6g %.6g %.6g)\n", b[n / 2], r[big / 2], sink + pos[7]);
}
