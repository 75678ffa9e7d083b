// Results do not depend on the thread count nor on the vector instruction set: a wet periodic
// packing large enough for every parallel loop (and the spatial sort) to engage, run with 1 and
// with 2 threads, and at every vector level of simd.hpp the CPU has, bit for bit.
#include "harness.hpp"

#include <granframe/simd.hpp>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <spdlog/sinks/ringbuffer_sink.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

using namespace granframe;

namespace {

// 17^3 = 4913 spheres of two sizes on a jittered cubic lattice of spacing 0.99 mm in a periodic
// box: about 3 overlapping contacts and 13 candidate pairs per sphere (> 4096 contacts and >
// 4096 particles, above the thresholds where the kernel and the laws go parallel), stirred with
// random velocities and spins, bridges of fixed volume in every gap within reach.
std::string packing_scene(const std::string& friction_options = "") {
  constexpr int kSide = 17;
  constexpr double kSpacing = 0.99e-3;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::string> lines;
  for (int i = 0; i < kSide; ++i)
    for (int j = 0; j < kSide; ++j)
      for (int k = 0; k < kSide; ++k) {
        const double radius = (i + j + k) % 2 ? 0.5e-3 : 0.49e-3;
        lines.push_back(fmt::format(
            "  - add: {{position: [{:.9g}, {:.9g}, {:.9g}], radius: {}, velocity: [{:.6f}, {:.6f}, {:.6f}], "
            "angular_velocity: [{:.3f}, {:.3f}, {:.3f}]}}\n",
            kSpacing * (i + 0.5) + 2e-6 * u(rng), kSpacing * (j + 0.5) + 2e-6 * u(rng), kSpacing * (k + 0.5) + 2e-6 * u(rng),
            radius, 0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng), 20 * u(rng), 20 * u(rng), 20 * u(rng)));
      }
  // Listed (hence numbered) in random order, as a packing file is: after the spatial sort, a
  // pair's lower id is then as often its higher index, and the force assembly's shares get rows
  // naming spheres of earlier and of later shares.
  std::shuffle(lines.begin(), lines.end(), rng);
  std::string particles;
  for (const auto& l : lines) particles += l;
  const double length = kSide * kSpacing;
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
domain: {{box: [[0, 0, 0], [{L:.9g}, {L:.9g}, {L:.9g}]], periodic: true}}
neighbour: {{skin: 5.0e-5}}
particles:
{particles}integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: capillary/richefeu, kappa: 0.4}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4{friction}}}
liquid: {{type: liquid/homogeneous, bridge_volume: 1.0e-12}}
run: {{steps: 1}}
)", fmt::arg("L", length), fmt::arg("particles", particles), fmt::arg("friction", friction_options));
}

struct State {
  std::vector<GlobalId> id;
  std::vector<Vec3> position, velocity, angular_velocity, force;
  std::size_t active = 0;
  std::vector<std::size_t> shares;  // the kernel's split of the pair rows (ContactTable::thread_rows)
  std::vector<double> mobilisation;  // the friction's contact column, per pair row
};

State run_with(int threads, int steps, const std::string& friction_options = "", std::vector<double> split = {},
               int prefetch = -1) {
  RunOptions options;
  options.threads = threads;
  options.thread_split = std::move(split);
  options.prefetch = prefetch;
  auto t = testing::make_sim(packing_scene(friction_options), {}, options);
  auto& sim = **t;
  for (int s = 0; s < steps; ++s) sim.step();
  const auto& p = sim.particles();
  const auto& pairs = sim.pairs();
  const int slot = pairs.find_state("friction_mobilisation");
  std::vector<double> mobilisation;
  if (slot >= 0) mobilisation.assign(pairs.state(slot).begin(), pairs.state(slot).end());
  return {p.id, p.position, p.velocity, p.angular_velocity, p.force, pairs.active_count(), pairs.thread_rows, mobilisation};
}

std::size_t differing_spheres(const State& a, const State& b) {
  std::size_t differing = 0;
  for (std::size_t k = 0; k < a.id.size(); ++k)
    if (a.position[k] != b.position[k] || a.velocity[k] != b.velocity[k] || a.angular_velocity[k] != b.angular_velocity[k] ||
        a.force[k] != b.force[k])
      ++differing;
  return differing;
}

// Restores the process's vector level when a test ends, whatever happens.
struct LevelGuard {
  simd::Level saved = simd::level();
  ~LevelGuard() { simd::set_level(saved); }
};

}  // namespace

TEST_CASE("a wet periodic packing evolves bit for bit the same with 1, 2 and 3 threads", "[threads][determinism]") {
  constexpr int kSteps = 60;
  const State one = run_with(1, kSteps);
  const State two = run_with(2, kSteps);
  // The scene must exercise the parallel paths: enough interacting pairs, and motion.
  REQUIRE(one.id.size() == 4913);
  REQUIRE(one.active > 4096);
  REQUIRE(one.active == two.active);
  REQUIRE(one.id == two.id);  // same spatial order
  // exact equality: the scatter sums each sphere's rows in table order whatever the shares
  CHECK(differing_spheres(one, two) == 0);
  // Three shares: the middle one's spheres get rows from an earlier and from a later share.
  const State three = run_with(3, kSteps);
  REQUIRE(three.id == one.id);
  CHECK(differing_spheres(one, three) == 0);
  // Shares of very unequal size (RunOptions::thread_split): the same numbers.
  const State uneven_two = run_with(2, kSteps, "", {0.2}), uneven_three = run_with(3, kSteps, "", {0.55, 0.65});
  REQUIRE(uneven_two.shares.size() == 3);
  REQUIRE(uneven_three.shares.size() == 4);
  CHECK(uneven_two.shares[1] < two.shares[1] / 2);                     // 15 of 77 blocks instead of 39
  CHECK(uneven_three.shares[2] - uneven_three.shares[1] < three.shares[1] / 2);  // 8 blocks instead of 26
  CHECK(differing_spheres(one, uneven_two) == 0);
  CHECK(differing_spheres(one, uneven_three) == 0);
  // With the pair loops' prefetching on (by default only for packings whose per-sphere arrays
  // outgrow the L2, larger than this one): the same numbers, any thread count.
  CHECK(differing_spheres(one, run_with(1, kSteps, "", {}, 1)) == 0);
  CHECK(differing_spheres(one, run_with(2, kSteps, "", {}, 1)) == 0);
  CHECK(differing_spheres(one, run_with(3, kSteps, "", {0.55, 0.65}, 1)) == 0);
}

// The block kernels (geometry, the contact model's pass and its laws, the integrator; at AVX-512
// also the geometry's and the scatter's register kernels) compiled for AVX2 and AVX-512 must give
// the baseline build's numbers: no FMA contraction, no reassociation, exactly rounded vector
// square roots and divisions; with the relaxed and the explicit viscous update.
TEST_CASE("the wet packing evolves bit for bit the same at every vector level", "[threads][determinism][simd]") {
  constexpr int kSteps = 30;
  LevelGuard guard;
  const auto top = simd::highest_supported();
  if (top == simd::Level::baseline) WARN("this CPU has neither AVX2 nor AVX-512: only the baseline level is run");
  for (const std::string friction : {std::string(), std::string(", viscous_update: explicit")}) {
    simd::set_level(simd::Level::baseline);
    const State reference = run_with(1, kSteps, friction);
    REQUIRE(reference.active > 4096);
    for (auto level : {simd::Level::avx2, simd::Level::avx512}) {
      if (static_cast<int>(level) > static_cast<int>(top)) continue;
      simd::set_level(level);
      REQUIRE(simd::level() == level);
      const State vectorised = run_with(1, kSteps, friction);
      INFO("level " << simd::name(level) << ", friction options '" << friction << "'");
      REQUIRE(vectorised.id == reference.id);
      CHECK(vectorised.active == reference.active);
      CHECK(differing_spheres(vectorised, reference) == 0);
      // The pair loops' prefetching variants, per level (the staged geometry's runs only below
      // AVX-512, the AVX-512 geometry's and scatter's only at it).
      CHECK(differing_spheres(run_with(1, kSteps, friction, {}, 1), reference) == 0);
    }
  }
}

