// Unit tests for the cell-list neighbour search: candidate sets against O(N^2) brute force.
#include <algorithm>
#include <catch2/catch.hpp>
#include <granframe/detail/neighbour.hpp>
#include <granframe/simd.hpp>
#include <random>
#include <tuple>
#include <vector>

namespace {

using granframe::Domain;
using granframe::NeighbourSearch;
using granframe::PairCandidate;
using granframe::ParticleStore;
using granframe::Vec3;

constexpr double kDensity = 2500.0;
constexpr std::array<double, 3> kRadii{0.5e-3, 0.75e-3, 1.0e-3};

using PairKey = std::tuple<int, int, int, int, int>;  // i, j, shift x, y, z with i < j

PairKey normalised(const PairCandidate& p) {
  if (p.i <= p.j) return {p.i, p.j, p.shift[0], p.shift[1], p.shift[2]};
  return {p.j, p.i, -p.shift[0], -p.shift[1], -p.shift[2]};
}

std::vector<PairKey> sorted_keys(const std::vector<PairCandidate>& pairs) {
  std::vector<PairKey> keys;
  keys.reserve(pairs.size());
  for (const auto& p : pairs) keys.push_back(normalised(p));
  std::sort(keys.begin(), keys.end());
  return keys;
}

// A pair listed twice, even with two different images, is a duplicate.
bool has_duplicate_pair(const std::vector<PairKey>& sorted) {
  return std::adjacent_find(sorted.begin(), sorted.end(), [](const PairKey& a, const PairKey& b) {
           return std::get<0>(a) == std::get<0>(b) && std::get<1>(a) == std::get<1>(b);
         }) != sorted.end();
}

// Uniform positions in [place_lo, place_hi) (overlaps allowed: the search does not care).
ParticleStore random_particles(unsigned seed, int count, const Vec3& place_lo,
                               const Vec3& place_hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 2);
  ParticleStore particles;
  for (int k = 0; k < count; ++k) {
    Vec3 x;
    for (int a = 0; a < 3; ++a) {
      x[a] = place_lo[a] + unit(rng) * (place_hi[a] - place_lo[a]);
      if (x[a] >= place_hi[a]) x[a] = place_lo[a];  // keep [lo, hi) despite rounding
    }
    particles.add(x, kRadii[pick(rng)], kDensity, 0);
  }
  return particles;
}

Domain make_domain(const Vec3& lo, const Vec3& hi, std::array<bool, 3> periodic) {
  Domain d;
  d.box.lo = lo;
  d.box.hi = hi;
  d.periodic = periodic;
  return d;
}

std::vector<PairKey> brute_force_pairs(const ParticleStore& p, const Domain& domain, double extra) {
  std::vector<PairKey> out;
  const Vec3 L = domain.box.length();
  const int n = static_cast<int>(p.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Vec3 raw = p.position[j] - p.position[i];
      const Vec3 d = domain.minimum_image(raw);
      if (d.norm() < p.radius[i] + p.radius[j] + extra) {
        int s[3] = {0, 0, 0};
        for (int a = 0; a < 3; ++a)
          if (domain.periodic[a]) s[a] = static_cast<int>(std::lround((d[a] - raw[a]) / L[a]));
        out.emplace_back(i, j, s[0], s[1], s[2]);
      }
    }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<PairKey> brute_force_walls(const ParticleStore& p, const Domain& domain, double extra) {
  std::vector<PairKey> out;
  for (int i = 0; i < static_cast<int>(p.size()); ++i)
    for (int w = 0; w < static_cast<int>(domain.walls.size()); ++w)
      if ((p.position[i] - domain.walls[w].point).dot(domain.walls[w].normal) < p.radius[i] + extra)
        out.emplace_back(i, w, 0, 0, 0);
  std::sort(out.begin(), out.end());
  return out;
}

bool any_shifted(const std::vector<PairKey>& keys) {
  return std::any_of(keys.begin(), keys.end(), [](const PairKey& k) {
    return std::get<2>(k) != 0 || std::get<3>(k) != 0 || std::get<4>(k) != 0;
  });
}

// Builds the list and checks it against brute force; returns the reference set for extra checks.
std::vector<PairKey> check_pairs(const ParticleStore& particles, const Domain& domain, double range,
                                 double skin, NeighbourSearch& search) {
  search.set_skin(skin);
  std::vector<PairCandidate> pairs, wall_pairs;
  search.build(particles, domain, range, pairs, wall_pairs);
  const auto found = sorted_keys(pairs);
  const auto expected = brute_force_pairs(particles, domain, range + skin);
  INFO("cells " << search.stats().cells[0] << " x " << search.stats().cells[1] << " x "
                << search.stats().cells[2] << ", found " << found.size() << ", expected "
                << expected.size());
  CHECK_FALSE(has_duplicate_pair(found));
  CHECK(std::all_of(pairs.begin(), pairs.end(), [](const PairCandidate& p) { return p.i < p.j; }));
  CHECK(found == expected);
  CHECK(search.stats().candidate_pairs == pairs.size());
  REQUIRE_FALSE(expected.empty());  // a vacuous comparison would prove nothing
  return expected;
}

// A search with this skin, built once on the particles (no law range).
NeighbourSearch built_search(const ParticleStore& particles, const Domain& domain, double skin) {
  NeighbourSearch search;
  search.set_skin(skin);
  std::vector<PairCandidate> pairs, wall_pairs;
  search.build(particles, domain, 0.0, pairs, wall_pairs);
  return search;
}
}  // namespace

TEST_CASE("neighbour pairs match brute force for every periodicity combination", "[neighbour]") {
  const Vec3 lo(-0.004, 0.001, 0.0), hi(0.018, 0.02, 0.016);
  const std::vector<std::array<bool, 3>> combos = {
      {false, false, false}, {true, true, true},  {true, false, false}, {false, true, false},
      {false, false, true},  {true, true, false}, {false, true, true}};
  const std::vector<std::pair<double, double>> range_skin = {
      {0.0, 0.0}, {0.0, 0.2e-3}, {0.3e-3, 0.25e-3}};
  unsigned seed = 11;
  for (const auto& periodic : combos)
    for (const auto& [range, skin] : range_skin) {
      const int count = 300 + static_cast<int>(seed % 7) * 250;
      const ParticleStore particles = random_particles(seed++, count, lo, hi);
      const Domain domain = make_domain(lo, hi, periodic);
      INFO("periodic " << periodic[0] << periodic[1] << periodic[2] << ", range " << range
                       << ", skin " << skin << ", particles " << count);
      NeighbourSearch search;
      const auto expected = check_pairs(particles, domain, range, skin, search);
      if (domain.any_periodic()) CHECK(any_shifted(expected));
      CHECK(search.stats().cells[0] > 2);
    }
}

TEST_CASE("neighbour pairs are right with 2000 particles in a fully periodic box", "[neighbour]") {
  const Vec3 lo = Vec3::Zero(), hi(0.02, 0.02, 0.02);
  const ParticleStore particles = random_particles(2024, 2000, lo, hi);
  NeighbourSearch search;
  check_pairs(particles, make_domain(lo, hi, {true, true, true}), 0.1e-3, 0.2e-3, search);
}

TEST_CASE("periodic boxes only two or three cut-offs long give each pair once", "[neighbour]") {
  const double range = 0.1e-3, skin = 0.15e-3;
  const double cutoff = 2.0 * kRadii[2] + range + skin;
  // Just over two cut-offs the grid has a single cell per axis; at 2.5 two; at 3.5 three.
  for (const auto& [factor, cells] :
       std::vector<std::pair<double, int>>{{2.0 + 1e-9, 1}, {2.5, 2}, {3.5, 3}}) {
    const Vec3 lo(0.001, -0.002, 0.0);
    const Vec3 hi = lo + Vec3::Constant(factor * cutoff);
    for (const auto& periodic : std::vector<std::array<bool, 3>>{
             {true, true, true}, {true, false, false}, {false, true, true}}) {
      ParticleStore particles = random_particles(static_cast<unsigned>(factor * 10), 120, lo, hi);
      // Two particles hugging opposite faces of every periodic direction touch through them.
      Vec3 near_lo = 0.5 * (lo + hi), near_hi = near_lo;
      std::array<int, 3> image{0, 0, 0};
      for (int a = 0; a < 3; ++a)
        if (periodic[a]) {
          near_lo[a] = lo[a] + 1e-6;
          near_hi[a] = hi[a] - 1e-6;
          image[a] = -1;
        }
      particles.add(near_lo, kRadii[2], kDensity, 0);
      particles.add(near_hi, kRadii[2], kDensity, 0);
      const Domain domain = make_domain(lo, hi, periodic);
      INFO("box length " << factor << " cut-offs, periodic " << periodic[0] << periodic[1]
                         << periodic[2]);
      NeighbourSearch search;
      const auto expected = check_pairs(particles, domain, range, skin, search);
      CHECK(any_shifted(expected));
      CHECK(search.stats().cells[0] == cells);
      const int last = static_cast<int>(particles.size()) - 1;
      CHECK(std::binary_search(expected.begin(), expected.end(),
                               PairKey{last - 1, last, image[0], image[1], image[2]}));
    }
  }
}

TEST_CASE("non-periodic directions handle particles outside the box and sparse clouds",
          "[neighbour]") {
  NeighbourSearch search;
  SECTION("particles spill out of the box on every side") {
    const Vec3 lo = Vec3::Zero(), hi(0.01, 0.01, 0.01);
    const ParticleStore particles =
        random_particles(7, 800, Vec3::Constant(-0.006), Vec3::Constant(0.016));
    check_pairs(particles, make_domain(lo, hi, {false, false, false}), 0.0, 0.1e-3, search);
    // The grid must have grown to the particles, not collapsed them into the edge cells.
    CHECK(search.stats().cells[0] >= 8);
  }
  SECTION("box spills out in x, only y periodic") {
    const Vec3 lo(0.0, 0.0, 0.0), hi(0.01, 0.012, 0.01);
    const ParticleStore particles =
        random_particles(8, 600, Vec3(-0.004, 0.0, 0.0), Vec3(0.014, 0.012, 0.01));
    check_pairs(particles, make_domain(lo, hi, {false, true, false}), 0.0, 0.1e-3, search);
  }
  SECTION("a small cluster in a huge box does not allocate a huge grid") {
    const Vec3 lo = Vec3::Zero(), hi(1.0, 1.0, 1.0);
    const ParticleStore particles =
        random_particles(9, 400, Vec3::Constant(0.5), Vec3::Constant(0.51));
    check_pairs(particles, make_domain(lo, hi, {false, false, false}), 0.0, 0.1e-3, search);
    const auto& c = search.stats().cells;
    CHECK(static_cast<std::size_t>(c[0]) * c[1] * c[2] <= 2 * particles.size() + 64);
  }
  SECTION("a zero box (no box given) uses the particles' extent") {
    const ParticleStore particles =
        random_particles(10, 500, Vec3::Constant(-0.01), Vec3::Constant(0.0));
    check_pairs(particles, Domain{}, 0.2e-3, 0.1e-3, search);
  }
}

TEST_CASE("a rebuild with reused scratch gives the same result", "[neighbour]") {
  const Vec3 lo = Vec3::Zero(), hi(0.015, 0.015, 0.015);
  ParticleStore particles = random_particles(31, 900, lo, hi);
  const Domain domain = make_domain(lo, hi, {true, false, true});
  NeighbourSearch search;
  check_pairs(particles, domain, 0.0, 0.2e-3, search);
  check_pairs(particles, domain, 0.0, 0.2e-3, search);
  ParticleStore fewer = random_particles(32, 400, lo, hi);
  check_pairs(fewer, domain, 0.0, 0.2e-3, search);
  CHECK(search.stats().builds == 3);
}

TEST_CASE("wall candidates match brute force for a box of six walls", "[neighbour]") {
  const Vec3 lo = Vec3::Zero(), hi(0.012, 0.01, 0.014);
  // Some particles poke through the walls, as they do when walls are stiff but not rigid.
  const ParticleStore particles =
      random_particles(5, 1000, Vec3::Constant(-0.0008), hi + Vec3::Constant(0.0008));
  Domain domain = make_domain(lo, hi, {false, false, false});
  for (int a = 0; a < 3; ++a) {
    granframe::Wall low, high;
    low.point = lo;
    low.normal = Vec3::Unit(a);
    high.point = hi;
    high.normal = -Vec3::Unit(a);
    domain.walls.push_back(low);
    domain.walls.push_back(high);
  }
  for (const auto& [range, skin] :
       std::vector<std::pair<double, double>>{{0.0, 0.0}, {0.2e-3, 0.3e-3}}) {
    INFO("range " << range << ", skin " << skin);
    NeighbourSearch search;
    search.set_skin(skin);
    std::vector<PairCandidate> pairs, wall_pairs;
    search.build(particles, domain, range, pairs, wall_pairs);
    std::vector<PairKey> found;  // j is a wall index here: no i < j normalisation
    for (const auto& p : wall_pairs)
      found.emplace_back(p.i, p.j, p.shift[0], p.shift[1], p.shift[2]);
    std::sort(found.begin(), found.end());
    const auto expected = brute_force_walls(particles, domain, range + skin);
    CHECK(std::adjacent_find(found.begin(), found.end()) == found.end());
    CHECK(found == expected);
    CHECK(expected.size() > 100);
    CHECK(search.stats().candidate_wall_pairs == wall_pairs.size());
    CHECK(std::all_of(wall_pairs.begin(), wall_pairs.end(), [](const PairCandidate& p) {
      return p.shift == std::array<std::int8_t, 3>{0, 0, 0};
    }));
  }
}

TEST_CASE("needs_rebuild tracks motion, range growth and wall motion against the skin",
          "[neighbour]") {
  const double skin = 0.2e-3, range = 0.05e-3;
  const Vec3 lo = Vec3::Zero(), hi(0.01, 0.01, 0.01);
  ParticleStore particles = random_particles(3, 200, lo, hi);
  Domain domain = make_domain(lo, hi, {false, false, false});
  granframe::Wall floor;
  floor.point = lo;
  floor.normal = Vec3::UnitZ();
  domain.walls.push_back(floor);

  NeighbourSearch search;
  search.set_skin(skin);
  CHECK(search.needs_rebuild(particles, domain, range));  // never built
  std::vector<PairCandidate> pairs, wall_pairs;
  search.build(particles, domain, range, pairs, wall_pairs);
  CHECK_FALSE(search.needs_rebuild(particles, domain, range));

  const Vec3 start = particles.position[17];
  SECTION("tiny motions of every particle do not") {
    for (auto& x : particles.position) x += Vec3(0.01e-3, -0.02e-3, 0.015e-3);
    CHECK_FALSE(search.needs_rebuild(particles, domain, range));
  }
  SECTION("one particle moving more than half the skin does") {
    particles.position[17] = start + Vec3(0.0, 0.45 * skin, 0.0);
    CHECK_FALSE(search.needs_rebuild(particles, domain, range));
    particles.position[17] = start + Vec3(0.0, 0.55 * skin, 0.0);
    CHECK(search.needs_rebuild(particles, domain, range));
  }
  SECTION("range growing beyond the skin does") {
    CHECK_FALSE(search.needs_rebuild(particles, domain, range + 0.9 * skin));
    CHECK(search.needs_rebuild(particles, domain, range + 1.1 * skin));
  }
  SECTION("motion and range growth add up") {
    particles.position[17] = start + Vec3(0.3 * skin, 0.0, 0.0);
    CHECK_FALSE(search.needs_rebuild(particles, domain, range + 0.3 * skin));
    CHECK(search.needs_rebuild(particles, domain, range + 0.5 * skin));
  }
  SECTION("a wall moving more than the skin does") {
    domain.walls[0].point.z() += 0.9 * skin;
    CHECK_FALSE(search.needs_rebuild(particles, domain, range));
    domain.walls[0].point.z() += 0.2 * skin;
    CHECK(search.needs_rebuild(particles, domain, range));
  }
  SECTION("a change in the particle count does") {
    particles.add(Vec3::Constant(0.005), kRadii[0], kDensity, 0);
    CHECK(search.needs_rebuild(particles, domain, range));
  }
  SECTION("a zero skin asks for a rebuild every step") {
    search.set_skin(0.0);
    search.build(particles, domain, range, pairs, wall_pairs);
    CHECK(search.needs_rebuild(particles, domain, range));
  }
}

TEST_CASE("needs_rebuild measures periodic motion by the nearest image", "[neighbour]") {
  const double skin = 0.2e-3;
  const Vec3 lo = Vec3::Zero(), hi(0.01, 0.01, 0.01);
  ParticleStore particles = random_particles(4, 200, lo, hi);
  Domain domain = make_domain(lo, hi, {true, false, false});
  const NeighbourSearch search = built_search(particles, domain, skin);
  // Crossing the periodic boundary and being wrapped is a tiny motion, not a box length.
  particles.position[5].x() = particles.position[5].x() + 0.01 - 0.01e-3;
  CHECK_FALSE(search.needs_rebuild(particles, domain, 0.0));
  // The same jump in a non-periodic direction is a real displacement.
  particles.position[6].y() += 0.005;
  CHECK(search.needs_rebuild(particles, domain, 0.0));
  particles.position[6].y() -= 0.005;
  particles.position[5].x() -= 0.01;
  CHECK_FALSE(search.needs_rebuild(particles, domain, 0.0));
  // A periodic box that shrinks moves every image pair by the change of length.
  domain.box.hi.x() -= 0.9 * skin;
  CHECK_FALSE(search.needs_rebuild(particles, domain, 0.0));
  domain.box.hi.x() -= 0.2 * skin;
  CHECK(search.needs_rebuild(particles, domain, 0.0));
}

TEST_CASE("a periodic box shorter than two cut-offs is refused", "[neighbour]") {
  const double range = 0.1e-3, skin = 0.1e-3;
  const double cutoff = 2.0 * kRadii[2] + range + skin;
  const Vec3 lo = Vec3::Zero();
  ParticleStore particles;
  particles.add(Vec3::Constant(0.5 * cutoff), kRadii[2], kDensity, 0);
  particles.add(Vec3::Constant(0.8 * cutoff), kRadii[0], kDensity, 0);
  NeighbourSearch search;
  search.set_skin(skin);
  std::vector<PairCandidate> pairs, wall_pairs;
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 hi = Vec3::Constant(10.0 * cutoff);
    hi[axis] = 1.9 * cutoff;
    std::array<bool, 3> periodic{false, false, false};
    periodic[axis] = true;
    INFO("axis " << axis);
    CHECK_THROWS_AS(
        search.build(particles, make_domain(lo, hi, periodic), range, pairs, wall_pairs),
        granframe::UsageError);
    CHECK_THROWS_WITH(
        search.build(particles, make_domain(lo, hi, periodic), range, pairs, wall_pairs),
        Catch::Contains("twice the neighbour cut-off"));
    // The same length is fine when that direction is not periodic.
    CHECK_NOTHROW(search.build(particles, make_domain(lo, hi, {false, false, false}), range, pairs,
                               wall_pairs));
    hi[axis] = 2.0 * cutoff * (1.0 + 1e-12);
    CHECK_NOTHROW(search.build(particles, make_domain(lo, hi, periodic), range, pairs, wall_pairs));
  }
}

TEST_CASE("needs_rebuild finds any one sphere past half the skin, at every vector level", "[neighbour][simd]") {
  const double skin = 0.2e-3;
  const Vec3 lo = Vec3::Zero(), hi(0.01, 0.01, 0.01);
  // 203 spheres: 25 groups of eight and three after them (the AVX-512 form's tail).
  ParticleStore particles = random_particles(5, 203, lo, hi);
  Domain domain = make_domain(lo, hi, {true, true, false});
  const NeighbourSearch search = built_search(particles, domain, skin);
  using granframe::simd::Level;
  namespace simd = granframe::simd;
  const Level cpu = simd::level();
  for (const Level level : {Level::baseline, Level::avx2, Level::avx512}) {
    simd::set_level(level);
    INFO("level " << static_cast<int>(simd::level()));
    std::size_t missed = 0, false_alarms = 0;
    for (std::size_t k = 0; k < particles.size(); ++k) {
      const Vec3 start = particles.position[k];
      particles.position[k] = start + Vec3(0.0, 0.0, 0.55 * skin);
      missed += !search.needs_rebuild(particles, domain, 0.0);
      particles.position[k] = start + Vec3(0.0, 0.0, 0.45 * skin);
      false_alarms += search.needs_rebuild(particles, domain, 0.0);
      // Wrapped across a periodic face: a tiny motion, not a box length.
      particles.position[k] = start + Vec3(0.01, 0.0, 0.0);
      false_alarms += search.needs_rebuild(particles, domain, 0.0);
      particles.position[k] = start;
    }
    CHECK(missed == 0);
    CHECK(false_alarms == 0);
  }
  simd::set_level(cpu);
}
