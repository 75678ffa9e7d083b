// The persistent contact table: state survives rebuilds by key, new pairs start at the
// column's initial value, active pairs are never dropped silently, made/broken events.
#include <granframe/contacts.hpp>
#include <granframe/particles.hpp>

#include <catch2/catch.hpp>

using namespace granframe;

namespace {
ParticleStore line_of(int n) {
  ParticleStore p;
  for (int k = 0; k < n; ++k) p.add(Vec3(k * 1e-3, 0, 0), 5e-4, 2700, 0);
  return p;
}
std::size_t find(const ContactTable& t, GlobalId a, GlobalId b) {
  for (std::size_t c = 0; c < t.size(); ++c)
    if (t.key_i[c] == std::min(a, b) && t.key_j[c] == std::max(a, b)) return c;
  return t.size();
}
}  // namespace

TEST_CASE("contact state persists across rebuilds and new pairs start at the initial value", "[contacts]") {
  ParticleStore p = line_of(4);
  ContactTable t;
  const int vol = t.register_state("bridge_volume", -1.0);
  CHECK(t.register_state("bridge_volume") == vol);  // registering twice returns the same column
  std::vector<PairCandidate> c1{{0, 1, {0, 0, 0}}, {2, 1, {0, 0, 0}}};
  t.rebuild(c1, p);
  REQUIRE(t.size() == 2);
  for (std::size_t c = 0; c < t.size(); ++c) CHECK(t.state(vol)[c] == -1.0);
  t.state(vol)[find(t, 0, 1)] = 7.0;
  t.state(vol)[find(t, 1, 2)] = 9.0;
  // Pair (1,2) given in the other order and a new pair (2,3): state follows the key.
  std::vector<PairCandidate> c2{{2, 3, {0, 0, 0}}, {1, 2, {0, 0, 0}}, {1, 0, {0, 0, 0}}};
  t.rebuild(c2, p);
  REQUIRE(t.size() == 3);
  CHECK(t.state(vol)[find(t, 0, 1)] == 7.0);
  CHECK(t.state(vol)[find(t, 1, 2)] == 9.0);
  CHECK(t.state(vol)[find(t, 2, 3)] == -1.0);
  // Keys are ordered: i holds the smaller global id.
  for (std::size_t c = 0; c < t.size(); ++c) CHECK(p.id[t.i[c]] < p.id[t.j[c]]);
}

TEST_CASE("a pair dropped by the neighbour search is erased only when it no longer interacts", "[contacts]") {
  ParticleStore p = line_of(3);
  ContactTable t;
  const int vol = t.register_state("bridge_volume");
  std::vector<PairCandidate> c1{{0, 1, {0, 0, 0}}, {1, 2, {0, 0, 0}}};
  t.rebuild(c1, p);
  t.begin_step();
  t.active[find(t, 0, 1)] = 1;  // (0,1) still interacting, (1,2) not
  t.state(vol)[find(t, 0, 1)] = 3.0;
  t.detect_events();
  t.end_step();
  t.rebuild(std::vector<PairCandidate>{}, p);
  REQUIRE(t.size() == 1);
  CHECK(t.key_i[0] == 0);
  CHECK(t.state(vol)[0] == 3.0);
}

TEST_CASE("made and broken events follow the active flag between steps", "[contacts]") {
  ParticleStore p = line_of(3);
  ContactTable t;
  std::vector<PairCandidate> c{{0, 1, {0, 0, 0}}, {1, 2, {0, 0, 0}}};
  t.rebuild(c, p);
  t.begin_step();
  t.active[0] = 1;
  t.detect_events();
  CHECK(t.made == std::vector<std::size_t>{0});
  CHECK(t.broken.empty());
  t.end_step();
  t.begin_step();
  CHECK(t.active[0] == 0);  // begin_step clears it: laws must re-assert interaction each step
  t.active[1] = 1;
  t.detect_events();
  CHECK(t.made == std::vector<std::size_t>{1});
  CHECK(t.broken == std::vector<std::size_t>{0});
  t.end_step();
  CHECK(t.active_count() == 1);
}

TEST_CASE("remap_local follows a permutation of the particle store", "[contacts]") {
  ParticleStore p = line_of(4);
  const int film = p.register_field("film_volume", 1, 0.5);
  p.field(film)[3] = 2.0;
  ContactTable t;
  std::vector<PairCandidate> c{{0, 3, {1, 0, 0}}};
  t.rebuild(c, p);
  std::vector<Index> order{3, 2, 1, 0};
  p.permute(order);
  t.remap_local(p);
  CHECK(p.id[t.i[0]] == 0);
  CHECK(p.id[t.j[0]] == 3);
  CHECK(p.field(film)[0] == 2.0);  // extension fields move with their particle
  CHECK(p.local(3) == 0);
  CHECK(t.shift[0][0] == 1);
}

// The kernel re-plans its thread shares when the generation changes, even if the size did not.
TEST_CASE("rebuild and remap_local change the table's generation and clear its thread split", "[contacts]") {
  ParticleStore p = line_of(4);
  ContactTable t;
  const auto g0 = t.generation();
  std::vector<PairCandidate> c{{0, 1, {0, 0, 0}}};
  t.rebuild(c, p);
  const auto g1 = t.generation();
  CHECK(g1 != g0);
  t.thread_rows = {0, 1};
  t.rebuild(c, p);  // the same pairs, the same size: still a new generation
  CHECK(t.generation() != g1);
  CHECK(t.thread_rows.empty());
  const auto g2 = t.generation();
  t.thread_rows = {0, 1};
  t.remap_local(p);
  CHECK(t.generation() != g2);
  CHECK(t.thread_rows.empty());
}

TEST_CASE("swapping a pair's order flips its periodic image shift", "[contacts]") {
  ParticleStore p = line_of(2);
  ContactTable t;
  std::vector<PairCandidate> c{{1, 0, {1, 0, -1}}};
  t.rebuild(c, p);
  REQUIRE(t.size() == 1);
  CHECK(t.i[0] == 0);
  CHECK(t.shift[0] == std::array<std::int8_t, 3>{-1, 0, 1});
}

// rebuild matches old rows to candidates on local indices, after checking each old row's
// indices against its key: a store reordered since the last rebuild (without remap_local), and
// ids that are not in local order, must still carry every state by key.
TEST_CASE("state follows the key when the store was reordered since the last rebuild", "[contacts]") {
  ParticleStore p = line_of(5);
  p.permute(std::vector<Index>{4, 2, 0, 3, 1});  // local k now holds id 4, 2, 0, 3, 1
  auto at = [&](GlobalId id) { return p.local(id); };
  ContactTable t;
  const int vol = t.register_state("bridge_volume", -1.0);
  std::vector<PairCandidate> c1{{at(0), at(1), {0, 0, 0}}, {at(3), at(2), {0, 0, 0}}, {at(4), at(0), {0, 0, 0}}};
  t.rebuild(c1, p);
  REQUIRE(t.size() == 3);
  t.state(vol)[find(t, 0, 1)] = 1.0;
  t.state(vol)[find(t, 2, 3)] = 23.0;
  t.state(vol)[find(t, 0, 4)] = 4.0;
  t.begin_step();
  t.active[find(t, 0, 4)] = 1;  // (0,4) interacts but will not be proposed again
  t.detect_events();
  t.end_step();
  p.permute(std::vector<Index>{2, 0, 4, 1, 3});  // the table's local indices are now stale
  std::vector<PairCandidate> c2{{at(2), at(3), {0, 0, 0}}, {at(1), at(0), {0, 0, 0}}, {at(3), at(4), {0, 0, 0}}};
  t.rebuild(c2, p);
  REQUIRE(t.size() == 4);
  CHECK(t.state(vol)[find(t, 0, 1)] == 1.0);
  CHECK(t.state(vol)[find(t, 2, 3)] == 23.0);
  CHECK(t.state(vol)[find(t, 0, 4)] == 4.0);   // kept: still active
  CHECK(t.state(vol)[find(t, 3, 4)] == -1.0);  // new
  for (std::size_t c = 0; c < t.size(); ++c) {
    CHECK(p.id[t.i[c]] == t.key_i[c]);
    CHECK(p.id[t.j[c]] == t.key_j[c]);
    CHECK(t.key_i[c] < t.key_j[c]);
    if (c > 0) CHECK((t.i[c - 1] < t.i[c] || (t.i[c - 1] == t.i[c] && t.j[c - 1] < t.j[c])));
  }
}
