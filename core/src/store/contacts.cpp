// Contact table maintenance: rebuild with state carried over by key, events, per-step reset.
#include <granframe/contacts.hpp>
#include <granframe/particles.hpp>

#include <algorithm>
#include <cstring>
#include <numeric>

namespace granframe {

int ContactTable::register_state(const std::string& name, double initial) {
  if (int s = find_state(name); s >= 0) return s;
  state_.push_back({name, initial, std::vector<double>(size(), initial)});
  return static_cast<int>(state_.size()) - 1;
}

int ContactTable::find_state(const std::string& name) const {
  for (std::size_t s = 0; s < state_.size(); ++s)
    if (state_[s].name == name) return static_cast<int>(s);
  return -1;
}

void ContactTable::resize(std::size_t n) {
  auto each_column = [this](auto&& f) {  // the state columns apart: they grow with their initial value
    f(key_i), f(key_j), f(i), f(j), f(shift), f(gap), f(reduced_mass), f(normal), f(relative_velocity);
    f(fn_contact), f(fn_cohesion), f(ft), f(active), f(was_active);
  };
  // A table that grows by a few rows at a rebuild (a packing closing up) would otherwise move
  // every column to memory the system has yet to map, page by page (page faults are dear on a
  // VM): room for an eighth more is reserved, untouched until used.
  if (n > i.capacity()) {
    const std::size_t room = n + n / 8 + 64;
    each_column([room](auto& column) { column.reserve(room); });
    for (auto& s : state_) s.values.reserve(room);
  }
  each_column([n](auto& column) { column.resize(n); });
  for (auto& s : state_) s.values.resize(n, s.initial);
}

void ContactTable::rebuild(std::span<const PairCandidate> candidates,
                           const ParticleStore& particles) {
  thread_rows.clear();  // the rows change: the kernel splits them again (PairPipeline::plan)
  ++generation_;
  // A pair is matched by its key (ki < kj). Keys and local indices are in one-to-one
  // correspondence now, so both the candidates (oriented by key) and the old rows (their keys
  // looked up now: the store may have been reordered since) are matched on local (i, j). One
  // counting sort by i over both, then each sphere's few rows by j: linear in the rows, where
  // sorting by key compares (docs/performance.md, "Contact tables and their columns").
  const std::size_t n_old = size(), n_candidates = candidates.size();
  struct Item {
    Index i, j;
    std::int64_t source;  // >= 0: candidate; < 0: old row -1 - source
  };
  std::vector<Item> items;
  items.reserve(n_candidates + n_old);
  Index top = -1;
  for (std::size_t c = 0; c < n_candidates; ++c) {
    Index a = candidates[c].i, b = candidates[c].j;
    if (!walls_ && particles.id[a] > particles.id[b]) std::swap(a, b);  // exactly one key per pair
    items.push_back({a, b, static_cast<std::int64_t>(c)});
    top = std::max(top, a);
  }
  // An old row's local index is checked against its key (an array read) and looked up only
  // if the store moved that sphere (a hash lookup per row cost more than the rest).
  const std::size_t n_particles = particles.size();
  auto local = [&](Index held, GlobalId key) {
    return held >= 0 && static_cast<std::size_t>(held) < n_particles && particles.id[held] == key ? held
                                                                                                  : particles.local(key);
  };
  for (std::size_t o = 0; o < n_old; ++o) {
    const Index li = local(i[o], key_i[o]);
    const Index lj = walls_ ? Index(key_j[o]) : local(j[o], key_j[o]);
    if (li < 0 || lj < 0) continue;  // a sphere that is gone: its rows go
    items.push_back({li, lj, -1 - static_cast<std::int64_t>(o)});
    top = std::max(top, li);
  }
  std::vector<std::size_t> start(static_cast<std::size_t>(top + 2), 0);
  for (const Item& it : items) ++start[static_cast<std::size_t>(it.i) + 1];
  for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  std::vector<Item> by_i(items.size());
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (const Item& it : items) by_i[fill[static_cast<std::size_t>(it.i)]++] = it;
  }
  items = {};
  // Within a sphere's rows: by j, an old row before the candidates of the same pair.
  auto before = [](const Item& a, const Item& b) { return a.j != b.j ? a.j < b.j : a.source < b.source; };
  struct Entry {
    PairCandidate pc;
    std::ptrdiff_t old = -1;  // index in the previous table, if the pair was there
  };
  std::vector<Entry> next;
  next.reserve(n_candidates + 16);
  for (std::size_t s = 0; s + 1 < start.size(); ++s) {
    const auto first = by_i.begin() + static_cast<std::ptrdiff_t>(start[s]);
    const auto last = by_i.begin() + static_cast<std::ptrdiff_t>(start[s + 1]);
    std::sort(first, last, before);
    for (auto g = first; g != last;) {
      auto h = g;
      while (h != last && h->j == g->j) ++h;
      // [g, h): one pair; its old rows first (source < 0), then its candidates.
      auto cand = g;
      while (cand != h && cand->source < 0) ++cand;
      if (cand != h) {
        const std::ptrdiff_t old = cand != g ? static_cast<std::ptrdiff_t>(-1 - g->source) : -1;
        for (auto c = cand; c != h; ++c) {
          PairCandidate pc = candidates[static_cast<std::size_t>(c->source)];
          if (pc.i != c->i) {  // oriented by key: j's image seen from i is the opposite shift
            std::swap(pc.i, pc.j);
            for (auto& x : pc.shift) x = static_cast<std::int8_t>(-x);
          }
          next.push_back({pc, c == cand ? old : -1});
        }
      } else {
        // Still interacting but no longer proposed (a law's range was underestimated): keep it.
        for (auto c = g; c != h; ++c) {
          const auto o = static_cast<std::size_t>(-1 - c->source);
          if (active[o] || was_active[o]) next.push_back({{c->i, c->j, shift[o]}, static_cast<std::ptrdiff_t>(o)});
        }
      }
      g = h;
    }
  }

  const std::size_t n = next.size();
  std::vector<std::uint8_t> new_was_active(n, 0);
  for (std::size_t k = 0; k < n; ++k)
    if (next[k].old >= 0) new_was_active[k] = was_active[static_cast<std::size_t>(next[k].old)];
  // Each state column is rewritten through one spare buffer, swapped in turn with the columns
  // (the spare ends up with the last column's old memory): no fresh memory per column.
  std::vector<double> spare;
  for (auto& column : state_) {
    spare.assign(n, column.initial);
    for (std::size_t k = 0; k < n; ++k)
      if (next[k].old >= 0) spare[k] = column.values[static_cast<std::size_t>(next[k].old)];
    column.values.swap(spare);
  }
  resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const PairCandidate& pc = next[k].pc;
    key_i[k] = particles.id[pc.i];
    key_j[k] = walls_ ? GlobalId(pc.j) : particles.id[pc.j];
    i[k] = pc.i;
    j[k] = pc.j;
    shift[k] = pc.shift;
  }
  was_active.swap(new_was_active);
  made.clear();
  broken.clear();
}

void ContactTable::remap_local(const ParticleStore& particles) {
  thread_rows.clear();
  ++generation_;
  for (std::size_t k = 0; k < size(); ++k) {
    i[k] = particles.local(key_i[k]);
    if (!walls_) j[k] = particles.local(key_j[k]);
  }
}

void ContactTable::begin_step() {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(size());
  double* __restrict fn = fn_contact.data();
  double* __restrict fc = fn_cohesion.data();
  // Not ft.data()->data(): a member call through the null data() of an empty table is UB (UBSan).
  double* __restrict f = reinterpret_cast<double*>(ft.data());
  std::uint8_t* __restrict a = active.data();
#pragma omp parallel for schedule(static) if (n > 4096)
  for (std::ptrdiff_t c = 0; c < n; ++c) {
    fn[c] = fc[c] = 0.0;
    f[3 * c] = f[3 * c + 1] = f[3 * c + 2] = 0.0;
    a[c] = 0;
  }
}

void ContactTable::detect_events() {
  made.clear();
  broken.clear();
  changed_rows(0, size(), made, broken, false);
}

// Most steps change no contact: one memcmp settles it. Otherwise eight flags are compared at a
// time and only the words that differ are looked at (a few contacts change a step).
void ContactTable::changed_rows(std::size_t b, std::size_t e, std::vector<std::size_t>& made_rows,
                                std::vector<std::size_t>& broken_rows, bool update) {
  std::uint8_t* __restrict now = active.data();
  std::uint8_t* __restrict was = was_active.data();
  if (b >= e || std::memcmp(now + b, was + b, e - b) == 0) return;
  auto look = [&](std::size_t k) {
    const bool is = now[k] != 0;
    if (is == (was[k] != 0)) return;
    (is ? made_rows : broken_rows).push_back(k);
    if (update) was[k] = now[k];
  };
  std::size_t c = b;
  for (; c + 8 <= e; c += 8) {
    std::uint64_t x, y;
    std::memcpy(&x, now + c, 8);
    std::memcpy(&y, was + c, 8);
    if (x != y)
      for (std::size_t k = c; k < c + 8; ++k) look(k);
  }
  for (; c < e; ++c) look(c);
}

void ContactTable::end_step() { was_active = active; }

std::size_t ContactTable::active_count() const {
  return static_cast<std::size_t>(std::count(active.begin(), active.end(), 1));
}

}  // namespace granframe
