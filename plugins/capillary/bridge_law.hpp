// Capillary bridge laws (private to this plugin): what both laws share — the prefactor kappa,
// the contact angle, the bridge_volume column, the cached bridge shape, range and time-step
// advice — and the one contact loop each law instantiates with its own force formula.
#pragma once
#include <granframe/plugin.hpp>
#include <granframe/simd.hpp>
#include <granframe/detail/simd_rows.hpp>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace granframe::capillary {

// What a law needs about one bridge; depends only on the bridge volume and the two radii, so
// it is computed when the volume changes and cached in contact state columns.
struct BridgeShape {
  double force_at_contact = 0;  // N: magnitude of the attraction for gap <= 0
  double decay = 0;             // 1/m: how fast the attraction falls with the gap (law-specific)
  double rupture = 0;           // m: gap beyond which the bridge breaks
};

// One block's rows [c, c + m) of the bridge loop (compute_bridges): per row, take[k] = the
// attraction at contact of a bonded bridge over a closed gap (else +0.0), active |= bonded, and
// the rows k whose bonded bridge spans an open gap appended to open; returns their count.
// bonded = vol > 0 and not gap > rupture. The scalar form is the reference.
inline std::size_t select_bridges(const double* __restrict vol, const double* __restrict gap,
                                  const double* __restrict at_contact, const double* __restrict rupture,
                                  std::uint8_t* __restrict active, double* __restrict take, std::uint32_t* __restrict open,
                                  std::size_t c, std::size_t m, std::size_t first_k = 0) {
  std::size_t n_open = 0;
  for (std::size_t k = first_k; k < m; ++k) {
    const std::size_t r = c + k;
    const double g = gap[r], f = at_contact[r];  // loaded unconditionally: a select, not a branch
    // bonded: a bridge not ruptured (g > rupture: the liquid takes the volume back)
    const bool bonded = (vol[r] > 0.0) & !(g > rupture[r]);
    // f or +0.0 by a bit mask: GCC turns a select of doubles here into a branch
    const std::uint64_t keep = 0 - static_cast<std::uint64_t>(bonded & (g <= 0.0));
    take[k] = std::bit_cast<double>(std::bit_cast<std::uint64_t>(f) & keep);
    active[r] |= static_cast<std::uint8_t>(bonded);
    open[n_open] = static_cast<std::uint32_t>(k);
    n_open += bonded & !(g <= 0.0);
  }
  return n_open;
}

#if GRANFRAME_SIMD_ROWS
// The same at AVX-512, eight rows at a time (the scalar loop above is a chain of compares and
// byte stores the compiler keeps scalar, and most of this law's time). `open` needs room for 8
// entries past the last one written. Call only where
// simd::level() is avx512.
__attribute__((target("avx512f,avx512dq,avx512vl,avx512bw,bmi2"))) inline std::size_t select_bridges_avx512(
    const double* __restrict vol, const double* __restrict gap, const double* __restrict at_contact,
    const double* __restrict rupture, std::uint8_t* __restrict active, double* __restrict take,
    std::uint32_t* __restrict open, std::size_t c, std::size_t m) {
  const __m512d zero = _mm512_setzero_pd();
  __m256i k8 = _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0);
  std::size_t n_open = 0, k = 0;
  for (; k + 8 <= m; k += 8, k8 = _mm256_add_epi32(k8, _mm256_set1_epi32(8))) {
    const std::size_t r = c + k;
    const __m512d g = _mm512_loadu_pd(gap + r);
    // The scalar compares exactly: vol > 0 and g <= 0 false for a NaN, !(g > rupture) true.
    const __mmask8 bonded = _mm512_cmp_pd_mask(_mm512_loadu_pd(vol + r), zero, _CMP_GT_OQ) &
                            _mm512_cmp_pd_mask(g, _mm512_loadu_pd(rupture + r), _CMP_NGT_UQ);
    const __mmask8 closed = _mm512_cmp_pd_mask(g, zero, _CMP_LE_OQ);
    _mm512_storeu_pd(take + k, _mm512_maskz_mov_pd(bonded & closed, _mm512_loadu_pd(at_contact + r)));
    std::uint64_t flags;
    std::memcpy(&flags, active + r, 8);
    flags |= _pdep_u64(bonded, 0x0101010101010101ull);
    std::memcpy(active + r, &flags, 8);
    const __mmask8 spanning = bonded & static_cast<__mmask8>(~closed);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(open + n_open), _mm256_maskz_compress_epi32(spanning, k8));
    n_open += static_cast<std::size_t>(__builtin_popcount(spanning));
  }
  // The last rows by the scalar loop, appended after the vector rows' entries.
  return n_open + select_bridges(vol, gap, at_contact, rupture, active, take, open + n_open, c, m, k);
}
#else
inline std::size_t select_bridges_avx512(const double* vol, const double* gap, const double* at_contact,
                                         const double* rupture, std::uint8_t* active, double* take, std::uint32_t* open,
                                         std::size_t c, std::size_t m) {
  return select_bridges(vol, gap, at_contact, rupture, active, take, open, c, m);
}
#endif

class BridgeLaw : public Interaction {
 public:
  static void declare_common(Declaration& d);
  void configure(const Params& p) override;
  void setup(Context& ctx) override;
  double range(const Context& ctx) const override;
  bool default_walls() const override { return false; }
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override;
  double bridge_rupture_distance(double volume, double ri, double rj) const override {
    return volume > 0 ? shape(volume, ri, rj).rupture : 0.0;
  }
  // Writes fn_cohesion and active only: a friction law after it may compute the elastic and
  // damping laws before it in its own pass.
  NormalForm normal_form() const override { return {NormalForm::none, 0.0}; }
  unsigned force_columns() const override { return fn_cohesion_column; }
  // Its block loop (no material filter, shapes cached) subtracts a part from every row, 0.0 where
  // no bridge pulls: it sets fn_cohesion as 0.0 - part instead when it is the column's first writer.
  unsigned take_force_columns(const Context&, unsigned may) override {
    sets_cohesion_ = (may & fn_cohesion_column) && material_filter.empty() && cache_ && cached_volume_slot_ >= 0;
    return sets_cohesion_ ? fn_cohesion_column : 0u;
  }

 protected:
  // Cold paths only (distribution, advice); the contact loop calls the final class directly.
  virtual BridgeShape shape(double volume, double ri, double rj) const = 0;
  // An upper bound of the rupture gap of any bridge present whose volume is <= volume.
  virtual double rupture_bound(double volume) const = 0;
  // d|f|/d(gap) at contact (N/m): the stiffness the time-step advice reports.
  virtual double stiffness_at_contact(const BridgeShape& s) const = 0;

  // The contact loop: Law::shape_of(volume, ri, rj) and Law::attraction(shape, gap) for
  // 0 <= gap <= rupture are inlined (no virtual call per contact).
  template <class Law>
  void compute_bridges(const Law& law, Context& ctx, ContactBatch& b);

  double kappa_ = 0;          // N/m: 2 pi gamma_s cos(theta), or given
  double contact_angle_ = 0;  // rad
  bool cache_ = true;
  bool cache_stale_ = false;  // set by configure(): kappa or the angle may have changed
  bool sets_cohesion_ = false;  // this step: fn_cohesion taken from the kernel (take_force_columns)
  double smallest_radius_ = 0;  // m: bounds radius-dependent rupture gaps from above

 private:
  int volume_slot_ = -1;
  int cached_volume_slot_ = -1, force_slot_ = -1, decay_slot_ = -1, rupture_slot_ = -1;
  mutable bool liquid_checked_ = false;
  // The pair table's generation and the volume column's version at the last shape check
  // (compute_bridges) and at the last largest-volume scan (range, with its result).
  std::uint64_t checked_generation_ = ~std::uint64_t{0}, checked_version_ = 0;
  mutable std::uint64_t ranged_generation_ = ~std::uint64_t{0}, ranged_version_ = 0;
  mutable double ranged_volume_ = 0;
};

template <class Law>
void BridgeLaw::compute_bridges(const Law& law, Context& ctx, ContactBatch& b) {
  if (b.walls) return;  // no bridges with walls (setup refuses walls: true)
  ContactTable& t = b.table;
  const auto& radius = ctx.particles.radius;
  const auto volume = std::as_const(t).state(volume_slot_);
  auto attract = [&](std::ptrdiff_t c, const BridgeShape& s) {
    const double gap = t.gap[c];
    if (gap > s.rupture) return;  // ruptured: left inactive, the liquid takes the volume back
    t.fn_cohesion[c] -= gap <= 0.0 ? s.force_at_contact : law.attraction(s, gap);
    t.active[c] = 1;
  };
  if (cache_ && cached_volume_slot_ >= 0) {
    auto cached_volume = t.state(cached_volume_slot_);
    auto force = t.state(force_slot_), decay = t.state(decay_slot_), rupture = t.state(rupture_slot_);
    if (cache_stale_) {  // a stage changed a parameter: every shape is recomputed once
      std::fill(cached_volume.begin(), cached_volume.end(), 0.0);
      cache_stale_ = false;
      checked_generation_ = ~std::uint64_t{0};
    }
    // The shapes are those of the volumes of the last check while no one took the volume column
    // for writing and the rows stayed the same: then no block needs its check (a pass over two
    // columns, 16 bytes a row, at every step).
    const bool volumes_checked = checked_generation_ == t.generation() && checked_version_ == t.state_version(volume_slot_);
    checked_generation_ = t.generation();
    checked_version_ = t.state_version(volume_slot_);
    // Each bridge writes only its own row (and shape_of / attraction are pure): parallel over the
    // table, with the same numbers for any thread count.
    if (material_filter.empty()) {
      // The same loop on raw arrays: through the table's vectors every store to a force or
      // state column made the compiler reload the other columns' addresses.
      const double *volumes = volume.data(), *gaps = t.gap.data(), *radii = radius.data();
      double *cached = cached_volume.data(), *forces = force.data(), *decays = decay.data(), *ruptures = rupture.data();
      double* cohesion = t.fn_cohesion.data();
      std::uint8_t* active = t.active.data();
      const Index *ti = t.i.data(), *tj = t.j.data();
      // Per block of rows, in loops without a data-dependent branch (whether a bridge is open,
      // closed or ruptured is a coin toss the predictor loses, and each miss exposes an
      // exponential's latency): the rows whose bridge spans an open gap are
      // listed and their attractions (an exponential each) computed in a loop of independent
      // calls that the core overlaps; then every row subtracts its part, 0.0 for rows without a
      // bonded bridge (which changes no bit), so the numbers are those of a plain loop.
      const simd::Level level = simd::level();
      const bool wide = level == simd::Level::avx512;
      const bool set = sets_cohesion_;
      simd::for_ranges(b.begin, b.end, 4096, t.thread_rows, [=, &law](std::size_t first, std::size_t last) {
        const double* __restrict vol = volumes;
        const double* __restrict gap = gaps;
        double* __restrict cv = cached;
        double* __restrict f0 = forces;
        double* __restrict dk = decays;
        double* __restrict rupt = ruptures;
        double* __restrict fc = cohesion;
        std::uint8_t* __restrict act = active;
        constexpr std::size_t B = 256;
        std::uint32_t open[B + 8];  // rows of the block (from its first) whose bridge spans an open gap
        double take[B];         // what each row of the block subtracts from fn_cohesion (0: nothing)
        for (std::size_t block = first; block < last; block += B) {
          const std::size_t m = std::min(last, block + B) - block;
          // A new or changed bridge in the block (rare): a positive volume whose bits differ from
          // the cached one's. On the bits as integers (a positive double is a positive int64),
          // compiled for the widest vector level: as a loop of double compares it stayed scalar
          // and was a third of this law's time.
          std::int64_t stale = 0;
          if (!volumes_checked) simd::run(level, [&] {
            std::int64_t any = 0;
            for (std::size_t k = 0; k < m; ++k) {
              const auto v = std::bit_cast<std::int64_t>(vol[block + k]), w = std::bit_cast<std::int64_t>(cv[block + k]);
              any |= v > 0 ? v ^ w : 0;
            }
            stale = any;
          });
          if (stale) {
            for (std::size_t c = block; c < block + m; ++c) {
              const double v = vol[c];
              if (!(v > 0.0) || v == cv[c]) continue;
              const BridgeShape s = law.shape_of(v, radii[ti[c]], radii[tj[c]]);
              f0[c] = s.force_at_contact;
              dk[c] = s.decay;
              rupt[c] = s.rupture;
              cv[c] = v;
            }
          }
          const std::size_t n_open = wide ? select_bridges_avx512(vol, gap, f0, rupt, act, take, open, block, m)
                                          : select_bridges(vol, gap, f0, rupt, act, take, open, block, m);
          // A law with a batch form (eight exponentials at a time) computes the same bits with it.
          if constexpr (requires { law.attractions(f0, dk, gap, open, n_open, block, take, wide); }) {
            law.attractions(f0, dk, gap, open, n_open, block, take, wide);
          } else {
            for (std::size_t q = 0; q < n_open; ++q) {
              const std::size_t k = open[q], c = block + k;
              take[k] = law.attraction(BridgeShape{f0[c], dk[c], rupt[c]}, gap[c]);
            }
          }
          if (set)
            for (std::size_t k = 0; k < m; ++k) fc[block + k] = 0.0 - take[k];
          else
            for (std::size_t k = 0; k < m; ++k) fc[block + k] -= take[k];
        }
      });
      return;
    }
    // Each thread on the kernel's share of the rows (ContactTable::thread_rows).
    simd::for_ranges(b.begin, b.end, 4096, t.thread_rows, [&](std::size_t first, std::size_t last) {
      for (std::size_t c = first; c < last; ++c) {
        const double v = volume[c];
        if (!(v > 0.0) || !applies(ctx, b, c)) continue;
        if (v != cached_volume[c]) {
          const BridgeShape s = law.shape_of(v, radius[t.i[c]], radius[t.j[c]]);
          force[c] = s.force_at_contact;
          decay[c] = s.decay;
          rupture[c] = s.rupture;
          cached_volume[c] = v;
        }
        attract(c, BridgeShape{force[c], decay[c], rupture[c]});
      }
    });
  } else {
    simd::for_ranges(b.begin, b.end, 4096, t.thread_rows, [&](std::size_t first, std::size_t last) {
      for (std::size_t c = first; c < last; ++c) {
        const double v = volume[c];
        if (!(v > 0.0) || !applies(ctx, b, c)) continue;
        attract(c, law.shape_of(v, radius[t.i[c]], radius[t.j[c]]));
      }
    });
  }
}

// capillary/richefeu: Richefeu, Radjai, El Youssoufi (2006) eqs. (4)-(7).
class Richefeu final : public BridgeLaw {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void compute(Context& ctx, ContactBatch& b) override;

  BridgeShape shape_of(double volume, double ri, double rj) const;
  double attraction(const BridgeShape& s, double gap) const;
  // take[open[q]] = attraction of row block + open[q] for q < n_open (shapes from the cache
  // columns), the same bits as attraction(); eight rows at a time where `wide` (AVX-512).
  void attractions(const double* at_contact, const double* decay, const double* gap, const std::uint32_t* open,
                   std::size_t n_open, std::size_t block, double* take, bool wide) const;

 protected:
  BridgeShape shape(double volume, double ri, double rj) const override { return shape_of(volume, ri, rj); }
  double rupture_bound(double volume) const override;
  double stiffness_at_contact(const BridgeShape& s) const override { return s.force_at_contact * s.decay; }

 private:
  double lambda_c_ = 0.9, debonding_factor_ = 1.0;
};

// capillary/willett: Willett, Adams, Johnson, Seville (2000) closed-form force, eq. (12).
class Willett final : public BridgeLaw {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void compute(Context& ctx, ContactBatch& b) override;

  BridgeShape shape_of(double volume, double ri, double rj) const;
  double attraction(const BridgeShape& s, double gap) const;

 protected:
  BridgeShape shape(double volume, double ri, double rj) const override { return shape_of(volume, ri, rj); }
  double rupture_bound(double volume) const override;
  double stiffness_at_contact(const BridgeShape& s) const override { return 2.1 * s.force_at_contact * s.decay; }

 private:
  bool willett_rupture_ = true;  // false: Lian et al.'s (1 + theta/2) V^(1/3)
};

}  // namespace granframe::capillary
