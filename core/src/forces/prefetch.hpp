// The pair loops' software prefetch of sphere j and the force columns the scatter reads: shared
// by the pair pipeline's geometry and scatter.
#pragma once
#include "forces/pair_scatter.hpp"

#include <granframe/contacts.hpp>

#include <unistd.h>

#include <cstddef>

namespace granframe::pair_pipeline {

// Software prefetch of the spheres j that the pair loops read (or add to) at random, some rows
// ahead, once those per-sphere arrays outgrow the core's L2: then each j is a miss to L3 or DRAM
// and a tight loop has too few in flight; while they fit, the prefetches only cost
// (docs/performance.md, "Prefetching sphere j").
constexpr std::size_t kPrefetchRows = 32, kVectorPrefetchRows = 16;
inline std::size_t l2_bytes() {
  static const std::size_t size = [] {
    const long s = sysconf(_SC_LEVEL2_CACHE_SIZE);
    return s > 0 ? static_cast<std::size_t>(s) : std::size_t{1} << 20;
  }();
  return size;
}
// Prefetch distance (rows) for a loop whose random reads of sphere j touch `bytes_per_sphere`;
// `forced`: RunOptions::prefetch.
inline std::size_t prefetch_rows(int forced, std::size_t spheres, std::size_t bytes_per_sphere) {
  if (forced >= 0) return forced ? kPrefetchRows : 0;
  return spheres * bytes_per_sphere > l2_bytes() ? kPrefetchRows : 0;
}

inline pair_scatter::PairForceColumns force_columns(const ContactTable& t) {
  return {t.active.data(), t.fn_contact.data(), t.fn_cohesion.data(), reinterpret_cast<const double*>(t.normal.data()),
          reinterpret_cast<const double*>(t.ft.data()), t.gap.data()};
}

}  // namespace granframe::pair_pipeline
