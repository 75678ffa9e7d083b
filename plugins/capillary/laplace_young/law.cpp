// capillary/laplace_young: the bridge force and rupture gap of the exact (Laplace-Young,
// zero-gravity) pendular bridge, looked up in the shipped table (table.hpp); its own plugin
// library, with the parameters, range and time-step advice of the other capillary laws.
#include "../bridge_law.hpp"
#include "table.hpp"
#include "table_axes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>
#include <string>

namespace granframe::capillary {

namespace {

namespace ly = granframe::laplace_young;

// The table's coordinates of a pair and volume, clamped to its range (the caller counts).
struct Coordinates {
  double ratio, log_volume;
  bool inside;
};
Coordinates coordinates_of(double ri, double rj, double volume) {
  const double ratio = ri > rj ? ri / rj : rj / ri;
  const double lv = std::log10(volume / std::pow(ri * rj, 1.5));
  const double largest = ly::axes::largest_size_ratio;
  const auto& b = ly::axes::log_volume;
  const bool inside = ratio <= largest * (1 + 1e-12) && lv >= b.first - 1e-12 && lv <= b.last + 1e-12;
  return {std::min(ratio, largest), std::clamp(lv, b.first, b.last), inside};
}

}  // namespace

class LaplaceYoung final : public BridgeLaw {
 public:
  static void declare(Declaration& d) {
    d.summary("Capillary bridge of the Laplace-Young equation (axisymmetric, no gravity): f = -F(D, V, Ri, Rj, "
              "theta) from granframe's own solver through its dimensionless table, -F(0) for gap < 0, 0 beyond the "
              "bridge's stability limit (its rupture gap, reported to the liquid). F = kappa/cos(theta) * "
              "sqrt(Ri Rj) * table. Table: size ratio 1-2, V/(Ri Rj)^(3/2) 10^-3.2-1, contact angle 0-0.7 rad; a "
              "bridge outside it is counted and warned about, and takes the table's edge.")
        .reference("Laplace-Young bridges solved in plugins/capillary/laplace_young/solver.cpp (docs/laws.md, "
                   "\"Laplace-Young bridges\"); cf. Lian, Thornton, Adams, J. Colloid Interface Sci. 161 (1993) 138");
    declare_common(d);
    auto common = d.validate;
    d.validate = [common](const Params& p) {
      std::vector<std::string> e = common(p);
      if (p.real("contact_angle") > ly::axes::angle.last)
        e.push_back(fmt::format("contact_angle {:g} rad is beyond the Laplace-Young table ({:g} rad at most)",
                                p.real("contact_angle"), ly::axes::angle.last));
      return e;
    };
  }

  void configure(const Params& p) override {
    BridgeLaw::configure(p);
    // F/(2 pi gamma) is what the table gives; kappa = 2 pi gamma cos(theta) as in the other laws.
    two_pi_gamma_ = kappa_ / std::cos(contact_angle_);
    largest_rupture_ratio_ = 0;
    for (int i = 0; i < ly::axes::ratio.nodes; ++i)
      for (int j = 0; j < ly::axes::log_volume.nodes; ++j)
        largest_rupture_ratio_ = std::max(largest_rupture_ratio_,
                                          table().rupture_at(ly::axes::size_ratio_at(i), ly::axes::log_volume.at(j), contact_angle_));
  }

  void setup(Context& ctx) override {
    BridgeLaw::setup(ctx);
    bridge_volume_slot_ = ctx.pairs.register_state("bridge_volume", 0.0);
    if (cache_) {  // the columns BridgeLaw::setup registered for cache_shape
      std::string prefix = name();
      std::replace(prefix.begin(), prefix.end(), '/', '_');
      cached_volume_slot_ = ctx.pairs.register_state(prefix + ".cached_volume", 0.0);
      rupture_slot_ = ctx.pairs.register_state(prefix + ".rupture_gap", 0.0);
    }
    outside_ = 0;
    warned_ = false;
  }

  // Subtracts from fn_cohesion, which the kernel clears (it never sets it).
  unsigned take_force_columns(const Context&, unsigned) override { return 0; }

  void compute(Context& ctx, ContactBatch& b) override {
    if (b.walls) return;
    ContactTable& t = b.table;
    const auto volume = std::as_const(t).state(bridge_volume_slot_);
    const auto& radius = ctx.particles.radius;
    std::span<double> cached, gaps;
    if (cache_) {
      cached = t.state(cached_volume_slot_), gaps = t.state(rupture_slot_);
      if (cache_stale_) std::fill(cached.begin(), cached.end(), 0.0), cache_stale_ = false;
    }
    for (std::size_t c = b.begin; c < b.end; ++c) {
      const double v = volume[c];
      if (!(v > 0.0) || !applies(ctx, b, c)) continue;
      const double ri = radius[t.i[c]], rj = radius[t.j[c]];
      const Coordinates at = coordinates_of(ri, rj, v);
      if (!at.inside) note_outside(ctx, ri, rj, v);
      // The rupture gap, cached with the volume it is for when cache_shape (a new or changed bridge
      // looks it up again, and a stage that sets a parameter clears the cache).
      double rupture;
      if (cache_) {
        if (cached[c] != v) gaps[c] = rupture_of(at, v), cached[c] = v;
        rupture = gaps[c];
      } else {
        rupture = rupture_of(at, v);
      }
      const double gap = t.gap[c];
      if (gap > rupture) continue;  // ruptured: left inactive, the liquid takes the volume back
      const double xi = gap <= 0 ? 0.0 : 2 / std::numbers::pi * std::asin(std::sqrt(gap / rupture));
      t.fn_cohesion[c] -= two_pi_gamma_ * std::sqrt(ri * rj) * std::exp(table().force_at(at.ratio, at.log_volume, contact_angle_, xi));
      t.active[c] = 1;
    }
  }

  void series(Context&, SeriesSink& sink) override { sink.put(name() + ".outside_table", static_cast<double>(outside_)); }

 protected:
  BridgeShape shape(double volume, double ri, double rj) const override {
    const Coordinates at = coordinates_of(ri, rj, volume);
    const double rupture = rupture_of(at, volume);
    const double scale = two_pi_gamma_ * std::sqrt(ri * rj);
    const double f0 = table().force_at(at.ratio, at.log_volume, contact_angle_, 0.0);
    // The decay rate d ln F / dD at contact, over a small first step of the table's gap coordinate.
    const double small = 1e-3, xi = 2 / std::numbers::pi * std::asin(std::sqrt(small));
    const double decay = (f0 - table().force_at(at.ratio, at.log_volume, contact_angle_, xi)) / (small * rupture);
    return {scale * std::exp(f0), decay, rupture};
  }
  // The rupture gap over V^(1/3) of any pair at this angle is at most the table's largest.
  double rupture_bound(double volume) const override { return largest_rupture_ratio_ * std::cbrt(volume); }
  double stiffness_at_contact(const BridgeShape& s) const override { return s.force_at_contact * s.decay; }

 private:
  static const ly::Table& table() { return ly::Table::shipped(); }
  double rupture_of(const Coordinates& at, double volume) const {
    return table().rupture_at(at.ratio, at.log_volume, contact_angle_) * std::cbrt(volume);
  }

  void note_outside(Context& ctx, double ri, double rj, double volume) {
    ++outside_;
    if (warned_) return;
    warned_ = true;
    ctx.log.warn("{}: a {:.3g} mm - {:.3g} mm bridge of {:.3g} m^3 is outside the Laplace-Young table ({}); such "
                 "bridges take the table's edge and are counted in /series/{}.outside_table",
                 type(), 2e3 * ri, 2e3 * rj, volume, table().range(), name());
  }

  double two_pi_gamma_ = 0, largest_rupture_ratio_ = 0;
  int bridge_volume_slot_ = -1, cached_volume_slot_ = -1, rupture_slot_ = -1;
  std::uint64_t outside_ = 0;  // bridge-steps outside the table so far
  bool warned_ = false;
};

}  // namespace granframe::capillary

GRANFRAME_PLUGIN("laplace_young", "0.1.0", [](granframe::Registry& r) {
  r.add<granframe::capillary::LaplaceYoung>("capillary/laplace_young", granframe::Kind::interaction);
})
