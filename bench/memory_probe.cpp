// What one core's memory gives, without granframe, to set the large-N pass times against
// (bench/RESULTS.md, N-scaling): run pinned to one core.
//   stream read:  a sum over 512 MB (8 independent sums, so the adds do not bound it);
//   stream rmw:   c += a over two 256 MB arrays (what a pass that adds into a column does;
//                 counted as the 24 bytes a double moves: a and c read, c written);
//   random read:  a chain of dependent reads at random over 512 MB and over 4 MB (a cache miss
//                 to DRAM, and a hit in the L2/L3, one at a time: the latency).
// Build and run:
//   g++ -O3 -march=native bench/memory_probe.cpp -o /tmp/memory_probe && taskset -c 0 /tmp/memory_probe
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <random>
#include <vector>

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Best of three: a pass that a neighbour's burst slowed is not the machine's figure.
template <class Pass>
double best_of_three(Pass pass) {
  double best = 1e300;
  for (int r = 0; r < 3; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    pass();
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

// A random cyclic permutation (Sattolo): following next[] from 0 visits every slot once.
std::vector<std::uint32_t> random_cycle(std::size_t n) {
  std::vector<std::uint32_t> next(n);
  std::iota(next.begin(), next.end(), 0u);
  std::mt19937_64 rng(12345);
  for (std::size_t k = n - 1; k > 0; --k) {
    std::uniform_int_distribution<std::size_t> pick(0, k - 1);
    std::swap(next[k], next[pick(rng)]);
  }
  return next;
}

// ns per dependent read, each read 64 bytes apart from any other (one line per slot).
double chase_ns(std::size_t bytes) {
  const std::size_t slots = bytes / 64;
  const std::vector<std::uint32_t> cycle = random_cycle(slots);
  std::vector<std::uint32_t> line(slots * 16);  // 16 x 4 bytes = one line per slot
  for (std::size_t s = 0; s < slots; ++s) line[16 * s] = cycle[s];
  const std::size_t reads = 4'000'000;
  volatile std::uint32_t sink = 0;
  const double t = best_of_three([&] {
    std::uint32_t at = 0;
    for (std::size_t k = 0; k < reads; ++k) at = line[16 * at];
    sink = at;
  });
  return t / reads * 1e9;
}

}  // namespace

int main() {
  const std::size_t n = 64'000'000;  // doubles: 512 MB
  std::vector<double> a(n, 1.0);
  double total = 0;
  const double t_read = best_of_three([&] {
    double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (std::size_t i = 0; i < n; i += 8)
      for (int k = 0; k < 8; ++k) s[k] += a[i + k];
    for (double v : s) total += v;
  });
  std::printf("stream read: %.1f GB/s\n", n * 8 / t_read / 1e9);
  const std::size_t h = n / 2;
  std::vector<double> c(h, 0.0);
  const double t_rmw = best_of_three([&] {
    for (std::size_t i = 0; i < h; ++i) c[i] += a[i];
  });
  total += c[h / 2];
  std::printf("stream rmw: %.1f GB/s\n", h * 24 / t_rmw / 1e9);
  a.clear();
  a.shrink_to_fit();
  c.clear();
  c.shrink_to_fit();
  std::printf("random read 512 MB: %.1f ns\n", chase_ns(std::size_t{512} << 20));
  std::printf("random read 4 MB: %.1f ns\n", chase_ns(std::size_t{4} << 20));
  std::printf("(checksum %g)\n", total);
}
