// Capillary bridge laws (private to this plugin): what both laws share — the prefactor kappa,
// the contact angle, the bridge_volume column, the cached bridge shape, range and time-step
// advice — and the one contact loop each law instantiates with its own force formula.
#pragma once
#include <granframe/contact_model.hpp>
#include <granframe/plugin.hpp>
#include <granframe/simd.hpp>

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

class BridgeLaw : public ContactLaw {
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
  // fn_cohesion and active only: a friction law after it reads fn_contact as the laws before it left it.
  unsigned writes() const override { return fn_cohesion_column | acting_flag; }
  // Whether the cached shapes need a look this evaluation (a volume written, rows changed).
  void prepare(Context& ctx) override;

 protected:
  // Cold paths only (distribution, advice); the contact loop calls the final class directly.
  virtual BridgeShape shape(double volume, double ri, double rj) const = 0;
  // An upper bound of the rupture gap of any bridge present whose volume is <= volume.
  virtual double rupture_bound(double volume) const = 0;
  // d|f|/d(gap) at contact (N/m): the stiffness the time-step advice reports.
  virtual double stiffness_at_contact(const BridgeShape& s) const = 0;

  // The contact loop over one block: Law::shape_of(volume, ri, rj) for a new or changed bridge, and
  // Law::attractions(at_contact, decay, gap, rows, n, out), out[q] the attraction of entry rows[q]
  // (whose bridge spans an open gap) for q < n (inlined: no virtual call per contact).
  template <class Law>
  void bridge_rows(const Law& law, const Context& ctx, ContactRows& r) const;

  double kappa_ = 0;          // N/m: 2 pi gamma_s cos(theta), or given
  double contact_angle_ = 0;  // rad
  bool cache_stale_ = false;  // set by configure(): kappa or the angle may have changed
  double smallest_radius_ = 0;  // m: bounds radius-dependent rupture gaps from above
  int volume_slot_ = -1;
  int cached_volume_slot_ = -1, force_slot_ = -1, decay_slot_ = -1, rupture_slot_ = -1;
  // This evaluation: the cached shapes are those of the volumes (prepare).
  bool volumes_checked_ = false;

 private:
  mutable bool liquid_checked_ = false;
  // The pair table's generation and the volume column's version at the last shape check
  // (prepare) and at the last largest-volume scan (range, with its result).
  std::uint64_t checked_generation_ = ~std::uint64_t{0}, checked_version_ = 0;
  mutable std::uint64_t ranged_generation_ = ~std::uint64_t{0}, ranged_version_ = 0;
  mutable double ranged_volume_ = 0;
};

// A bridge law's block, compiled for each vector level (contact_model.hpp, ContactLawOf).
template <class Law>
class BridgeLawOf : public BridgeLaw {
 public:
  void block(simd::Level level, const Context& ctx, ContactRows& rows) const final {
    const Law& law = static_cast<const Law&>(*this);
    simd::run(level, [&] { bridge_rows(law, ctx, rows); });
  }
};

template <class Law>
void BridgeLaw::bridge_rows(const Law& law, const Context& ctx, ContactRows& r) const {
  const std::size_t m = r.size;
  const double* __restrict vol = r.column(volume_slot_);
  const double* __restrict gap = r.gap;
  double* __restrict cached = r.state(cached_volume_slot_);
  double* __restrict at_contact = r.state(force_slot_);
  double* __restrict decay = r.state(decay_slot_);
  double* __restrict rupture = r.state(rupture_slot_);
  // A new or changed bridge in the block (rare): a positive volume whose bits differ from the
  // cached one's, compared as integers (a positive double is a positive int64), which vectorises.
  if (!volumes_checked_) {
    std::int64_t stale = 0;
    for (std::size_t k = 0; k < m; ++k) {
      const auto v = std::bit_cast<std::int64_t>(vol[k]), w = std::bit_cast<std::int64_t>(cached[k]);
      stale |= v > 0 ? v ^ w : 0;
    }
    if (stale) {
      const auto& radius = ctx.particles.radius;
      for (std::size_t k = 0; k < m; ++k) {
        const double v = vol[k];
        if (!(v > 0.0) || v == cached[k]) continue;
        const BridgeShape s = law.shape_of(v, radius[r.i[k]], radius[r.j[k]]);
        at_contact[k] = s.force_at_contact;
        decay[k] = s.decay;
        rupture[k] = s.rupture;
        cached[k] = v;
      }
    }
  }
  // Every row's attraction as if its gap were open, then per row the part it takes: the force at
  // contact over a closed gap, the attraction over an open one, 0 without a bonded bridge
  // (bonded: a volume, and a gap not beyond the rupture gap; beyond, the liquid takes it back).
  // The rows whose bridge spans an open gap, listed: their attractions (an exponential each) are
  // computed over the list, a fraction of the block.
  constexpr std::size_t B = ContactRows::kRows;
  alignas(64) double spans[B], open[B], attraction[B];
  std::uint32_t spanning[B];
  for (std::size_t k = 0; k < m; ++k) {
    const double g = gap[k];
    spans[k] = (vol[k] > 0.0) & !(g <= 0.0) & !(g > rupture[k]) ? 1.0 : 0.0;
    open[k] = 0.0;
  }
  const std::size_t n = simd::list_where(spans, m, spanning);
  law.attractions(at_contact, decay, gap, spanning, n, attraction);
  for (std::size_t q = 0; q < n; ++q) open[spanning[q]] = attraction[q];
  for (std::size_t k = 0; k < m; ++k) {
    const double g = gap[k];
    const bool bond = (vol[k] > 0.0) & !(g > rupture[k]);
    const double part = g <= 0.0 ? at_contact[k] : open[k];
    r.fn_cohesion[k] -= bond ? part : 0.0;
    r.acting[k] = bond ? 1.0 : r.acting[k];
  }
}

// capillary/richefeu: Richefeu, Radjai, El Youssoufi (2006) eqs. (4)-(7).
class Richefeu final : public BridgeLawOf<Richefeu> {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;

  BridgeShape shape_of(double volume, double ri, double rj) const;
  double attraction(const BridgeShape& s, double gap) const;
  // out[q] = at_contact[k] exp(-gap[k] decay[k]), k = rows[q], for q < n: the same bits as attraction().
  void attractions(const double* at_contact, const double* decay, const double* gap, const std::uint32_t* rows,
                   std::size_t n, double* out) const;

 protected:
  BridgeShape shape(double volume, double ri, double rj) const override { return shape_of(volume, ri, rj); }
  double rupture_bound(double volume) const override;
  double stiffness_at_contact(const BridgeShape& s) const override { return s.force_at_contact * s.decay; }

 private:
  double lambda_c_ = 0.9, debonding_factor_ = 1.0;
};

// capillary/willett: Willett, Adams, Johnson, Seville (2000) closed-form force, eq. (12).
class Willett final : public BridgeLawOf<Willett> {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;

  BridgeShape shape_of(double volume, double ri, double rj) const;
  double attraction(const BridgeShape& s, double gap) const;
  // out[q] = attraction() of entry rows[q]'s cached shape at its gap, for q < n.
  void attractions(const double* at_contact, const double* decay, const double* gap, const std::uint32_t* rows,
                   std::size_t n, double* out) const {
    for (std::size_t q = 0; q < n; ++q) {
      const std::size_t k = rows[q];
      const double x = gap[k] * decay[k];
      out[q] = at_contact[k] / (1.0 + 2.1 * x + 10.0 * x * x);
    }
  }

 protected:
  BridgeShape shape(double volume, double ri, double rj) const override { return shape_of(volume, ri, rj); }
  double rupture_bound(double volume) const override;
  double stiffness_at_contact(const BridgeShape& s) const override { return 2.1 * s.force_at_contact * s.decay; }

 private:
  bool willett_rupture_ = true;  // false: Lian et al.'s (1 + theta/2) V^(1/3)
};

}  // namespace granframe::capillary
