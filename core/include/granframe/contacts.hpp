// The persistent contact table: every candidate pair from the neighbour search, keyed by global
// ids, with per-law state columns that survive neighbour rebuilds, and made/broken events.
#pragma once
#include <granframe/types.hpp>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace granframe {

class ParticleStore;
struct Domain;

// A pair proposed by the neighbour search. For a wall table, j is the wall index and shift is 0.
struct PairCandidate {
  Index i = 0, j = 0;
  std::array<std::int8_t, 3> shift{0, 0, 0};  // periodic image of j: x_j + shift·L
  bool operator==(const PairCandidate&) const = default;
};

// A named double column a law owns (e.g. a capillary bridge's liquid volume). Carried over by
// key when the table is rebuilt, reset to `initial` for new pairs, written to checkpoints.
struct StateColumn {
  std::string name;
  double initial = 0.0;
  std::vector<double> values;
  std::uint64_t version = 0;  // counts the times the column was taken for writing (state())
};

class ContactTable {
 public:
  explicit ContactTable(bool with_walls = false) : walls_(with_walls) {}
  bool walls() const { return walls_; }
  std::size_t size() const { return i.size(); }
  // Counts the changes of the row set (rebuild, remap_local): whoever keeps per-row plans
  // (the kernel's thread shares) compares it rather than the size.
  std::uint64_t generation() const { return generation_; }

  // --- identity (set by rebuild) -------------------------------------------------------
  std::vector<GlobalId> key_i, key_j;  // global id of i; of j (or the wall index)
  std::vector<Index> i, j;             // local indices (j = wall index in a wall table)
  std::vector<std::array<std::int8_t, 3>> shift;

  // --- geometry, refreshed by the kernel before the interaction phase ------------------
  // All four are set for every entry, whatever its gap (a law may run branch-free over the
  // whole table and select by gap; ABI 3 promised them only within the laws' largest range).
  // gap = |x_j - x_i| - R_i - R_j (negative in overlap); normal = unit vector from i to j;
  // relative_velocity = velocity of j's surface relative to i's at the contact point,
  // rotation included; reduced_mass = m_i m_j / (m_i + m_j) (m_i for a wall).
  std::vector<double> gap, reduced_mass;
  std::vector<Vec3> normal, relative_velocity;

  // --- forces, set by the contact model's pass (or zeroed by the kernel and added to) ----
  // A column that no law writes stays 0 between rebuilds.
  // Scalars along the normal, positive = repulsive (pushes i away from j).
  // fn_contact: the parts that act only in contact (elastic, damping): the friction
  // threshold reads it. fn_cohesion: attractive parts (capillary), usually negative.
  std::vector<double> fn_contact, fn_cohesion;
  std::vector<Vec3> ft;  // tangential force on i

  // active: the pair interacts this step (overlapping, or held by a law beyond contact).
  // The kernel sets active = (gap < 0) before the laws run; a law acting across a gap sets it.
  // Only active contacts' forces reach the particles. On the pair table the kernel finds the
  // step's made and broken contacts as it assembles the forces, at the end of the interaction
  // phase: a component that changes `active` later in the step (the liquid in contact_events)
  // sets `was_active` alike, as a contact that neither began nor ended this step.
  std::vector<std::uint8_t> active, was_active;

  double normal_force(std::size_t c) const { return fn_contact[c] + fn_cohesion[c]; }

  // --- threads -------------------------------------------------------------------------
  // How the kernel splits the rows among its threads (thread k: [thread_rows[k],
  // thread_rows[k+1])): the rows whose sphere i it moves, so that a row's columns stay on the
  // core that computes its geometry and assembles its force. Empty with one thread. A law's
  // loop over the table follows it through simd::for_shares; any split gives the same numbers,
  // this one saves moving cache lines between cores (docs/performance.md, "Threads and their
  // share plan").
  std::vector<std::size_t> thread_rows;

  // --- state columns -------------------------------------------------------------------
  int register_state(const std::string& name, double initial = 0.0);  // or return existing
  int find_state(const std::string& name) const;                      // -1 if absent
  // Taking a column for writing counts as changing it (state_version): a law that derives data
  // from a column and keeps it (the capillary law's bridge shapes, from bridge_volume) compares
  // the version, with generation(), instead of the column. Read through a const table
  // (std::as_const) so as not to count; take the span when writing, in the step that writes.
  std::span<double> state(int slot) {
    ++state_[slot].version;
    return state_[slot].values;
  }
  std::span<const double> state(int slot) const { return state_[slot].values; }
  std::uint64_t state_version(int slot) const { return state_[slot].version; }
  const std::vector<StateColumn>& states() const { return state_; }
  std::vector<StateColumn>& states() {
    for (auto& column : state_) ++column.version;
    return state_;
  }

  // Replaces the pair set by `candidates` (any order), keeping the state of pairs already
  // present (matched by global ids). A pair that is active but absent from `candidates` is
  // kept so that it breaks through the laws, never silently. Entries end up sorted by (i, j).
  void rebuild(std::span<const PairCandidate> candidates, const ParticleStore& particles);

  // Rewrites i, j after the particle store was permuted (keys are unchanged).
  void remap_local(const ParticleStore& particles);

  // Clears forces and sets active = false. The kernel calls it for the wall table before the
  // geometry pass; the pair table's geometry pass does the same work in its own loop.
  void begin_step();
  // Compares active against was_active and fills made/broken (table indices, ascending).
  void detect_events();
  // The rows of [b, e) whose active flag differs from was_active, appended in ascending order
  // to made_rows (now active) and broken_rows (no longer); `update`: their was_active takes the
  // new flag (the kernel's per-share capture while it assembles the forces).
  void changed_rows(std::size_t b, std::size_t e, std::vector<std::size_t>& made_rows,
                    std::vector<std::size_t>& broken_rows, bool update);
  // Copies active into was_active; at the end of a step.
  void end_step();

  std::vector<std::size_t> made, broken;
  std::size_t active_count() const;

 private:
  void resize(std::size_t n);
  bool walls_;
  std::uint64_t generation_ = 0;
  std::vector<StateColumn> state_;
};

// A contiguous range of a table handed to a law, with the law's material filter applied by
// applies(). Laws loop over [begin, end) themselves: no virtual call per contact.
struct ContactBatch {
  ContactTable& table;
  std::size_t begin = 0, end = 0;
  bool walls = false;
};

}  // namespace granframe
