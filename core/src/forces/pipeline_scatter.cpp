// The pair pipeline's scatter: the rows' forces and torques to their spheres, each sphere's sum in
// table order for any thread count, and the wall rows' forces to their spheres and walls.
#include "forces/pair_pipeline.hpp"
#include "forces/pair_scatter.hpp"
#include "forces/prefetch.hpp"

#include <granframe/simd.hpp>
#include <granframe/snapshot.hpp>

#include <omp.h>

namespace granframe {

using pair_pipeline::force_columns;
using pair_pipeline::prefetch_rows;
using pair_scatter::pair_load;
using pair_scatter::PairForceColumns;
using pair_scatter::PairLoad;

namespace {
// One thread share of the scatter (PairPipeline::plan). Foreign = false for a single share, whose
// spheres are all its own: no foreign lists, no owner test. Plain pointer parameters, not a
// closure, so that the compiler knows the sums' stores alias nothing it reads.
struct ShareSpan {
  std::size_t sphere_begin, sphere_end, row_begin, row_end;
  const std::uint32_t *named_begin, *named_end;  // its spheres that other shares' rows name, ascending
};
// The hand-over between shares: an outgoing row's load on its j sphere, as the j side of the
// loop in scatter_share computes it, packed into the slot of the receiver's foreign list.
struct Handover {
  const std::uint32_t *start, *row, *slot;  // per share: outgoing rows (table order) and slots
  const std::uint32_t *foreign_start, *foreign_row;  // per sphere: incoming rows, table order
  double* load;                                      // 6 per slot
  std::uint8_t* active;                              // per slot
};

void pack_handover(int share, const Handover& h, const PairForceColumns& cols, const Index* __restrict tj,
                   const double* __restrict radius) {
  double* __restrict load = h.load;
  std::uint8_t* __restrict active = h.active;
  for (std::uint32_t k = h.start[share]; k < h.start[share + 1]; ++k) {
    const std::size_t c = h.row[k], f = h.slot[k];
    active[f] = cols.active[c];
    if (!cols.active[c]) continue;
    const PairLoad l = pair_load(cols, c);
    const double arm_j = radius[tj[c]] + 0.5 * cols.gap[c];
    double* s = load + 6 * f;
    s[0] = -1.0 * l.fx;
    s[1] = -1.0 * l.fy;
    s[2] = -1.0 * l.fz;
    s[3] = arm_j * l.qx;
    s[4] = arm_j * l.qy;
    s[5] = arm_j * l.qz;
  }
}

template <bool Foreign, bool Prefetch>
void scatter_share(const ShareSpan& span, const PairForceColumns& cols, const Index* __restrict ti, const Index* __restrict tj,
                   const double* __restrict radius, const Handover& h, double* __restrict sum, double* __restrict pf,
                   double* __restrict pt, std::size_t ahead, bool wide, bool set, bool zeroed) {
  const std::size_t p0 = span.sphere_begin, p1 = span.sphere_end, r0 = span.row_begin, r1 = span.row_end;
  const std::uint32_t* __restrict foreign_start = h.foreign_start;
  const std::uint32_t* __restrict foreign_row = h.foreign_row;
  const double* __restrict load = h.load;
  const std::uint8_t* __restrict load_active = h.active;
  // A packed load added to a sum: the same additions, in the same order, as adding the row here.
  auto add_handed_over = [&](double* __restrict s, std::size_t f) {
    for (int a = 0; a < 6; ++a) s[a] += load[6 * f + a];
  };
  // Earlier shares' rows first (a foreign list is in table order). Only the spheres that other
  // shares' rows name have a foreign list: visited through their list rather than by a test per
  // sphere.
  // `zeroed`: the last scatter left the sums at 0 as it read them out (below), which saves a
  // pass of stores over 48 B a sphere.
  if (!zeroed)
    for (std::size_t i = p0; i < p1; ++i) {
      double* s = sum + 6 * i;
      s[0] = s[1] = s[2] = s[3] = s[4] = s[5] = 0.0;
    }
  if constexpr (Foreign)
    for (const std::uint32_t* named = span.named_begin; named != span.named_end; ++named) {
      const std::size_t i = *named;
      for (std::uint32_t f = foreign_start[i]; f < foreign_start[i + 1] && foreign_row[f] < r0; ++f)
        if (load_active[f]) add_handed_over(sum + 6 * i, f);
    }
  if (wide) {
    pair_scatter::scatter_rows_avx512(cols, ti, tj, radius, sum, r0, r1, p0, p1, Foreign, Prefetch ? ahead : 0);
  } else {
    for (std::size_t c = r0; c < r1; ++c) {
      if (Prefetch && c + ahead < r1) {  // the sum a later row adds to, for writing, and its radius
        const std::size_t later = tj[c + ahead];
        if (!Foreign || (later >= p0 && later < p1)) {
          __builtin_prefetch(sum + 6 * later, 1);
          __builtin_prefetch(sum + 6 * later + 5, 1);
          __builtin_prefetch(radius + later);
        }
      }
      pair_scatter::add_row(cols, ti, tj, radius, sum, c, p0, p1, Foreign);
    }
  }
  if constexpr (Foreign)  // later shares' rows last
    for (const std::uint32_t* named = span.named_begin; named != span.named_end; ++named) {
      const std::size_t i = *named;
      for (std::uint32_t f = foreign_start[i]; f < foreign_start[i + 1]; ++f)
        if (foreign_row[f] >= r1 && load_active[f]) add_handed_over(sum + 6 * i, f);
    }
  // `set`: the forces were not cleared (nothing wrote them this step): 0.0 + s, the same bits.
  if (set)
    for (std::size_t i = p0; i < p1; ++i) {
      double* s = sum + 6 * i;
      for (int a = 0; a < 3; ++a) {
        pf[3 * i + a] = 0.0 + s[a];
        pt[3 * i + a] = 0.0 + s[3 + a];
      }
      s[0] = s[1] = s[2] = s[3] = s[4] = s[5] = 0.0;
    }
  else
    for (std::size_t i = p0; i < p1; ++i) {
      double* s = sum + 6 * i;
      pf[3 * i] += s[0];
      pf[3 * i + 1] += s[1];
      pf[3 * i + 2] += s[2];
      pt[3 * i] += s[3];
      pt[3 * i + 1] += s[4];
      pt[3 * i + 2] += s[5];
      s[0] = s[1] = s[2] = s[3] = s[4] = s[5] = 0.0;
    }
}
}  // namespace

void PairPipeline::scatter(ParticleStore& particles, ContactTable& pairs, bool cohesion_zero, bool set_forces,
                           bool capture_events) {
  auto& p = particles;
  auto& t = pairs;
  // Every sum a scatter adds to belongs to a share, whose sums it sets back to 0 as it reads
  // them out: between scatters of one plan the array holds zeros (new elements too).
  const bool zeroed = sums_zeroed_;
  sums_zeroed_ = !share_sphere_.empty() && share_sphere_.back() == p.size();
  scatter_sum_.resize(6 * p.size());
  PairForceColumns cols = force_columns(t);
  cols.cohesion_zero = cohesion_zero;
  double* pf = reinterpret_cast<double*>(p.force.data());
  double* pt = reinterpret_cast<double*>(p.torque.data());
  const int shares = this->shares();
  auto span = [&](int k) {
    const std::uint32_t* named = ghost_sphere_.data();
    return shares == 1 ? ShareSpan{share_sphere_[k], share_sphere_[k + 1], share_row_[k], share_row_[k + 1], nullptr, nullptr}
                       : ShareSpan{share_sphere_[k], share_sphere_[k + 1], share_row_[k], share_row_[k + 1],
                                   named + ghost_start_[k], named + ghost_start_[k + 1]};
  };
  const Handover h{handover_start_.data(), handover_row_.data(),  handover_slot_.data(),  foreign_start_.data(),
                   foreign_row_.data(),    handover_load_.data(), handover_active_.data()};
  // Rows ahead whose sphere j's sum and radius are prefetched (56 B a sphere).
  const std::size_t ahead = prefetch_rows(options_.prefetch, p.size(), 56);
  // At AVX-512 the rows' loads eight at a time in vectors (pair_scatter_avx512.cpp): the
  // scalar row's additions with fewer instructions, so it is taken at every N.
  const bool wide = simd::level() == simd::Level::avx512;
  // The shares cover every sphere of the plan; a sphere added since has no share: then the
  // forces are cleared here after all.
  const bool set = set_forces && !share_sphere_.empty() && share_sphere_.back() == p.size();
  if (set_forces && !set) p.clear_forces();
  const bool capture = capture_events;
  if (capture) share_events_.resize(shares);
  events_captured_ = capture;
  captured_generation_ = t.generation();
  if (shares == 1) {
    // A template parameter: a test in the loop, even never taken, slows the scatter.
    if (ahead) scatter_share<false, true>(span(0), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, ahead, wide, set, zeroed);
    else scatter_share<false, false>(span(0), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, 0, wide, set, zeroed);
    if (capture) capture_share_events(t, 0);
    return;
  }
  // Should the runtime give fewer threads than planned, a thread takes several shares: same sums.
  // The rows that name another share's sphere are handed over packed, so that a thread reads a
  // few contiguous lines written by the other core rather than a line of each of the row's
  // columns (on this machine a line moving between cores costs more than the row's arithmetic).
#pragma omp parallel num_threads(shares)
  {
    const int n = omp_get_num_threads();
    for (int k = omp_get_thread_num(); k < shares; k += n) pack_handover(k, h, cols, t.j.data(), p.radius.data());
#pragma omp barrier
    for (int k = omp_get_thread_num(); k < shares; k += n) {
      if (ahead) scatter_share<true, true>(span(k), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, ahead, wide, set, zeroed);
      else scatter_share<true, false>(span(k), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, 0, wide, set, zeroed);
      if (capture) capture_share_events(t, k);
    }
  }
}

void PairPipeline::scatter_walls(ParticleStore& particles, const ContactTable& walls, Domain& domain) {
  auto& p = particles;
  auto& w = walls;
  for (std::size_t c = 0; c < w.size(); ++c) {
    if (!w.active[c]) continue;
    const Index i = w.i[c];
    const Vec3 f_i = -(w.fn_contact[c] + w.fn_cohesion[c]) * w.normal[c] + w.ft[c];
    p.force[i] += f_i;
    p.torque[i] += branch_i(p.radius[i], w.gap[c], w.normal[c]).cross(w.ft[c]);
    domain.walls[w.j[c]].force -= f_i;
  }
}

}  // namespace granframe
