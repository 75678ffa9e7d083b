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
  key_i.resize(n);
  key_j.resize(n);
  i.resize(n);
  j.resize(n);
  shift.resize(n);
  gap.resize(n);
  reduced_mass.resize(n);
  normal.resize(n);
  relative_velocity.resize(n);
  fn_contact.resize(n);
  fn_cohesion.resize(n);
  ft.resize(n);
  active.resize(n);
  was_active.resize(n);
  for (auto& s : state_) s.values.resize(n, s.initial);
}

void ContactTable::rebuild(std::span<const PairCandidate> candidates,
                           const ParticleStore& particles) {
  thread_rows.clear();  // the rows change: the kernel splits them again (Simulation::plan_assembly)
  ++generation_;
  struct Entry {
    GlobalId ki, kj;
    PairCandidate pc;
    std::ptrdiff_t old = -1;  // index in the previous table, if the pair was there
  };
  std::vector<Entry> next;
  next.reserve(candidates.size() + 16);
  for (const auto& pc : candidates) {
    PairCandidate p = pc;
    GlobalId ki = particles.id[p.i];
    GlobalId kj = walls_ ? GlobalId(p.j) : particles.id[p.j];
    if (!walls_ && ki > kj) {  // keys are ordered so that a pair has exactly one key
      std::swap(p.i, p.j);
      std::swap(ki, kj);
      for (auto& s : p.shift) s = static_cast<std::int8_t>(-s);
    }
    next.push_back({ki, kj, p, -1});
  }
  auto by_key = [](const Entry& a, const Entry& b) {
    return a.ki != b.ki ? a.ki < b.ki : a.kj < b.kj;
  };
  std::sort(next.begin(), next.end(), by_key);

  // Match against the old table by key (sorted merge).
  std::vector<std::size_t> old_order(size());
  std::iota(old_order.begin(), old_order.end(), 0);
  std::sort(old_order.begin(), old_order.end(), [&](std::size_t a, std::size_t b) {
    return key_i[a] != key_i[b] ? key_i[a] < key_i[b] : key_j[a] < key_j[b];
  });
  std::vector<Entry> kept_active;
  std::size_t p = 0;
  for (std::size_t o : old_order) {
    while (p < next.size() && (next[p].ki < key_i[o] || (next[p].ki == key_i[o] && next[p].kj < key_j[o]))) ++p;
    if (p < next.size() && next[p].ki == key_i[o] && next[p].kj == key_j[o]) {
      next[p].old = static_cast<std::ptrdiff_t>(o);
    } else if (active[o] || was_active[o]) {
      // Still interacting but no longer proposed (a law's range was underestimated): keep it.
      const Index li = particles.local(key_i[o]);
      const Index lj = walls_ ? Index(key_j[o]) : particles.local(key_j[o]);
      if (li >= 0 && lj >= 0) kept_active.push_back({key_i[o], key_j[o], {li, lj, shift[o]}, static_cast<std::ptrdiff_t>(o)});
    }
  }
  next.insert(next.end(), kept_active.begin(), kept_active.end());
  // Memory order follows the particles (i, then j) so that laws stream through positions.
  std::sort(next.begin(), next.end(), [](const Entry& a, const Entry& b) {
    return a.pc.i != b.pc.i ? a.pc.i < b.pc.i : a.pc.j < b.pc.j;
  });

  const std::size_t n = next.size();
  std::vector<std::uint8_t> new_was_active(n, 0);
  std::vector<std::vector<double>> new_state(state_.size());
  for (std::size_t s = 0; s < state_.size(); ++s) new_state[s].assign(n, state_[s].initial);
  for (std::size_t k = 0; k < n; ++k) {
    if (next[k].old < 0) continue;
    const auto o = static_cast<std::size_t>(next[k].old);
    new_was_active[k] = was_active[o];
    for (std::size_t s = 0; s < state_.size(); ++s) new_state[s][k] = state_[s].values[o];
  }
  resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    key_i[k] = next[k].ki;
    key_j[k] = next[k].kj;
    i[k] = next[k].pc.i;
    j[k] = next[k].pc.j;
    shift[k] = next[k].pc.shift;
  }
  was_active.swap(new_was_active);
  for (std::size_t s = 0; s < state_.size(); ++s) state_[s].values.swap(new_state[s]);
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
  // Most steps change no contact: one memcmp settles it. Otherwise eight flags are compared
  // at a time and only the words that differ are looked at (a few contacts change a step).
  if (active.empty() || std::memcmp(active.data(), was_active.data(), active.size()) == 0) return;
  const std::size_t n = size(), words = n / 8;
  auto look = [&](std::size_t k) {
    if (active[k] && !was_active[k]) made.push_back(k);
    else if (!active[k] && was_active[k]) broken.push_back(k);
  };
  for (std::size_t w = 0; w < words; ++w) {
    std::uint64_t a, b;
    std::memcpy(&a, active.data() + 8 * w, 8);
    std::memcpy(&b, was_active.data() + 8 * w, 8);
    if (a == b) continue;
    for (std::size_t k = 8 * w; k < 8 * w + 8; ++k) look(k);
  }
  for (std::size_t k = 8 * words; k < n; ++k) look(k);
}

void ContactTable::end_step() { was_active = active; }

std::size_t ContactTable::active_count() const {
  return static_cast<std::size_t>(std::count(active.begin(), active.end(), 1));
}

}  // namespace granframe
