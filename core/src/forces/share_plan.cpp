// The pair pipeline's share plan, made at each rebuild of the pair table: which spheres and rows
// each thread owns, the rows that name another share's sphere (force hand-overs), the spheres
// other shares read (ghost records); and the made and broken rows each share captures.
#include "forces/pair_pipeline.hpp"

#include <granframe/simd.hpp>

#include <omp.h>

#include <algorithm>
#include <cmath>

namespace granframe {

// Forces reach the particles by a scatter in table order (each row added to both of its
// spheres), split among the threads by spheres: thread t owns a contiguous share of spheres and
// the pair rows whose i is in it (the table is sorted by i). A sphere's force is summed in the
// same order for any thread count, which is what makes the results bit-identical: first the rows
// of earlier shares that name it as j, then its own share's rows, then later shares' rows, each
// group in table order, i.e. exactly the order of the one-thread scatter. The rows of other
// shares are listed per sphere here, at each rebuild; they are the only data a thread reads
// from another's rows, a few per cent of them, where a per-sphere gather would read every
// contact's columns at random.
void PairPipeline::plan(const ParticleStore& particles, ContactTable& pairs) {
  const std::size_t np = particles.size(), nc = pairs.size();
  planned_generation_ = pairs.generation();
  // Constant between rebuilds: filled once here for every entry rather than at every step.
  {
    std::vector<double> inv_mass(np);
    for (std::size_t i = 0; i < np; ++i) inv_mass[i] = 1.0 / particles.mass[i];
    for (std::size_t c = 0; c < nc; ++c)
      pairs.reduced_mass[c] = 1.0 / (inv_mass[pairs.i[c]] + inv_mass[pairs.j[c]]);
  }
  // Shares need the table sorted by i (ContactTable::rebuild sorts it; a remapped one may not be).
  const bool by_i = std::is_sorted(pairs.i.begin(), pairs.i.end());
  const int shares = np > 2048 && by_i ? std::max(1, omp_get_max_threads()) : 1;
  // The shares are those of simd::for_blocks over the spheres (static schedule of blocks, as the
  // integrator runs), so the thread that sums a sphere's force is the one that then moves it.
  const std::size_t blocks = (np + simd::kBlock - 1) / simd::kBlock;
  share_sphere_.assign(shares + 1, np);
  share_row_.assign(shares + 1, nc);
  const auto& split = options_.thread_split;
  const bool imposed = !split.empty() && split.size() + 1 == static_cast<std::size_t>(shares);
  for (int t = 0; t < shares; ++t) {
    const std::size_t q = blocks / shares, r = blocks % shares;
    std::size_t first_block = t * q + std::min<std::size_t>(t, r);
    if (imposed && t > 0)  // whole blocks, at least one per share
      first_block = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(split[t - 1] * double(blocks))),
                                            static_cast<std::size_t>(t), blocks - static_cast<std::size_t>(shares - t));
    share_sphere_[t] = std::min(np, first_block * simd::kBlock);
    share_row_[t] = static_cast<std::size_t>(
        std::lower_bound(pairs.i.begin(), pairs.i.end(), static_cast<Index>(share_sphere_[t])) - pairs.i.begin());
  }
  pairs.thread_rows.clear();
  if (shares > 1) pairs.thread_rows = share_row_;
  if (shares == 1) {
    for (auto* v : {&foreign_start_, &foreign_row_, &handover_row_, &handover_slot_, &ghost_sphere_, &ghost_start_,
                    &ghost_of_handover_})
      std::vector<std::uint32_t>().swap(*v);
    std::vector<double>().swap(handover_load_);
    std::vector<std::uint8_t>().swap(handover_active_);
    return;
  }
  // The rows that name another share's sphere, visited share by share in table order: that
  // order is each share's outgoing (hand-over) list, and per named sphere its foreign list.
  auto for_each_foreign = [&](auto&& f) {
    for (int t = 0; t < shares; ++t)
      for (std::size_t c = share_row_[t]; c < share_row_[t + 1]; ++c) {
        const std::size_t j = pairs.j[c];
        if (j < share_sphere_[t] || j >= share_sphere_[t + 1]) f(t, j, c);
      }
  };
  foreign_start_.assign(np + 1, 0);
  handover_start_.assign(shares + 1, 0);
  for_each_foreign([&](int t, std::size_t j, std::size_t) {
    ++foreign_start_[j + 1];
    ++handover_start_[t + 1];
  });
  for (std::size_t k = 0; k < np; ++k) foreign_start_[k + 1] += foreign_start_[k];
  for (int t = 0; t < shares; ++t) handover_start_[t + 1] += handover_start_[t];
  const std::size_t n = foreign_start_[np];
  foreign_row_.resize(n);
  handover_row_.resize(n);
  handover_slot_.resize(n);
  std::vector<std::uint32_t> fill(foreign_start_.begin(), foreign_start_.end() - 1);
  std::size_t next = 0;
  for_each_foreign([&](int, std::size_t j, std::size_t c) {
    handover_row_[next] = static_cast<std::uint32_t>(c);
    handover_slot_[next++] = fill[j];
    foreign_row_[fill[j]++] = static_cast<std::uint32_t>(c);
  });
  // Ghost records: one per sphere that other shares' rows name, grouped by owner share.
  std::vector<std::uint32_t> ghost_of_sphere(np, 0);
  ghost_sphere_.clear();
  ghost_start_.assign(shares + 1, 0);
  for (int t = 0; t < shares; ++t) {
    ghost_start_[t] = static_cast<std::uint32_t>(ghost_sphere_.size());
    for (std::size_t i = share_sphere_[t]; i < share_sphere_[t + 1]; ++i)
      if (foreign_start_[i + 1] > foreign_start_[i]) {
        ghost_of_sphere[i] = static_cast<std::uint32_t>(ghost_sphere_.size());
        ghost_sphere_.push_back(static_cast<std::uint32_t>(i));
      }
  }
  ghost_start_[shares] = static_cast<std::uint32_t>(ghost_sphere_.size());
  ghost_of_handover_.resize(n);
  for (std::size_t k = 0; k < n; ++k) ghost_of_handover_[k] = ghost_of_sphere[pairs.j[handover_row_[k]]];
  handover_load_.resize(6 * foreign_row_.size());
  handover_active_.resize(foreign_row_.size());
}

// The made and broken rows of a share, found by the thread that owns them while their `active`
// flags are in its cache (read after the step, half would come from the other core). It also
// brings was_active up to date, which ContactTable::end_step would do after the contact_events
// phase: no component between the two changes `active` without `was_active` (ContactTable).
void PairPipeline::capture_share_events(ContactTable& pairs, int share) {
  ShareEvents& ev = share_events_[share];
  ev.made.clear();
  ev.broken.clear();
  pairs.changed_rows(share_row_[share], share_row_[share + 1], ev.made, ev.broken, true);
}

// The pair table's events of this step: the shares' captures in share order (ascending rows,
// as ContactTable::detect_events lists them), or the table's own comparison.
void PairPipeline::detect_events(ContactTable& pairs) {
  // A component that rebuilt the table after the interaction phase (none does: the liquid
  // rebuilds in contact_events, after this): its rows are compared anew, which misses the rows
  // captured before the rebuild (their was_active is already up to date).
  if (events_captured_ && captured_generation_ != pairs.generation()) events_captured_ = false;
  if (!events_captured_) {
    pairs.detect_events();
    return;
  }
  pairs.made.clear();
  pairs.broken.clear();
  for (const ShareEvents& ev : share_events_) {
    pairs.made.insert(pairs.made.end(), ev.made.begin(), ev.made.end());
    pairs.broken.insert(pairs.broken.end(), ev.broken.begin(), ev.broken.end());
  }
}

// ContactTable::end_step for the pair table, unless the scatter's capture already brought
// was_active up to date for this step.
void PairPipeline::end_step(ContactTable& pairs) {
  if (!events_captured_) pairs.end_step();
  events_captured_ = false;
}

}  // namespace granframe
