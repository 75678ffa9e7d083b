// The contact model: the scene's contact laws, each written once as plain per-row physics, composed
// by the kernel into one pass per contact table. The pass takes the table block by block (at most
// simd::kBlock consecutive rows); for each block it loads the geometry once, hands the block to
// every law of the stack in turn (each adds its part to the block's force sums, in stack order) and
// stores the sums once. A law's loop over the block is compiled for every vector level by
// ContactLawOf, so a law written from tools/plugin_template/ runs as fast as the shipped ones.
// docs/writing-a-plugin.md shows a law; docs/architecture.md the pass.
#pragma once
#include <granframe/component.hpp>
#include <granframe/simd.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

namespace granframe {

// One block of a contact table as the laws see it. Geometry columns are read-only; the force sums
// start at 0 and each law adds its part (positive fn = repulsive; ft = the tangential force on i);
// a law that holds a pair across a gap (a bridge) sets acting[k] = 1 (the kernel then marks the row
// active, as it marked the rows in overlap).
struct ContactRows {
  static constexpr std::size_t kRows = simd::kBlock;

  explicit ContactRows(ContactTable& t) : table(t) {}
  ContactTable& table;
  std::size_t first = 0;  // table row of entry 0
  std::size_t size = 0;   // entries 0 .. size - 1 are rows first .. first + size - 1
  bool walls = false;     // a particle-wall table: j is the wall index

  // Per entry k: gap[k], reduced_mass[k], i[k], j[k] (the table's columns from row `first`).
  const double* __restrict gap = nullptr;
  const double* __restrict reduced_mass = nullptr;
  const Index* __restrict i = nullptr;
  const Index* __restrict j = nullptr;
  // The unit normal from i to j and the velocity of j's surface relative to i's at the contact
  // point (rotation included), by component: normal[0][k] is entry k's x.
  alignas(64) double normal[3][kRows];
  alignas(64) double velocity[3][kRows];
  // The force sums: fn_contact (parts acting only in contact, which the friction threshold reads),
  // fn_cohesion (attractive parts), ft (tangential force on i, by component).
  alignas(64) double fn_contact[kRows];
  alignas(64) double fn_cohesion[kRows];
  alignas(64) double ft[3][kRows];
  // 1.0 where a law holds the pair this step beyond overlap, else 0.0: set by the laws whose
  // writes() has acting_flag (and present only when one of the block's laws has it).
  alignas(64) double acting[kRows];
  // Laws with a material filter (`between:`): applies[k] != 0 where the law acts. The kernel puts
  // back the force sums and `acting` of the other rows after the law's block, so a law need not
  // look; one with state columns leaves those rows' state as for a row out of contact.
  // nullptr: the law acts on every row.
  const std::uint8_t* applies = nullptr;

  // A state column of this table (ContactTable::register_state) from row `first`: for writing, or
  // read-only (which does not count as changing it, ContactTable::state_version).
  double* state(int slot) const { return table.state(slot).data() + first; }
  const double* column(int slot) const { return std::as_const(table).state(slot).data() + first; }
};

// A contact law of the composed model. What it declares, the kernel reads: its parameters
// (declare), its state columns (registered in setup), its range (range), the force sums it adds to
// (writes) and whether it acts on walls (default_walls, `walls:`).
class ContactLaw : public Interaction {
 public:
  // The force sums this law adds to (Interaction::ForceColumn bits), and acting_flag if it may
  // hold a pair beyond overlap (ContactRows::acting).
  virtual unsigned writes() const = 0;
  // Once per force evaluation, after the kernel filled the geometry and before the pass: work that
  // is not per row (per-sphere sums, caches of per-row data that changed). Runs on one thread.
  virtual void prepare(Context& ctx) {}
  // The law over one block, at vector level `level` (ContactLawOf compiles it for each). Called
  // from several threads at once on different blocks: it writes only its block's rows.
  virtual void block(simd::Level level, const Context& ctx, ContactRows& rows) const = 0;
  // The law alone over a batch, adding to the table's force columns (the kernel never calls it: it
  // composes the stack; tests and other callers may).
  void compute(Context& ctx, ContactBatch& batch) final;
};

// Runs the laws, in order, over rows [begin, end) of `table` as the kernel's pass does (prepare is
// not called). `set`: the force columns (ForceColumn bits) the pass sets from 0 on every row
// instead of adding to what the table holds; `written`: the columns it stores at all.
void run_contact_laws(Context& ctx, ContactTable& table, bool walls, std::size_t begin, std::size_t end,
                      std::span<ContactLaw* const> laws, unsigned set, unsigned written);

// The base of a law: Law (the derived class) defines
//   void rows(const Context& ctx, ContactRows& r) const;
// a loop `for (std::size_t k = 0; k < r.size; ++k) { ... }` of plain arithmetic on r's arrays,
// with simd::min / simd::max and selects (`c ? a : b`) rather than branches, so that the loop
// vectorises. It is compiled here for each vector level, inlined into the level's wrapper.
template <class Law>
class ContactLawOf : public ContactLaw {
 public:
  void block(simd::Level level, const Context& ctx, ContactRows& rows) const final {
    const Law& law = static_cast<const Law&>(*this);
    simd::run(level, [&] { law.rows(ctx, rows); });
  }
};

}  // namespace granframe
