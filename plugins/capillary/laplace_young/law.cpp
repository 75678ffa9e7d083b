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
    outside_ = 0;
    warned_ = false;
  }

  // The bridges outside the table, counted (and warned about once) per force evaluation.
  void prepare(Context& ctx) override {
    BridgeLaw::prepare(ctx);
    const ContactTable& t = ctx.pairs;
    const auto volume = t.state(volume_slot_);
    const auto& radius = ctx.particles.radius;
    for (std::size_t c = 0; c < t.size(); ++c) {
      const double v = volume[c];
      if (!(v > 0.0)) continue;
      const double ri = radius[t.i[c]], rj = radius[t.j[c]];
      if (!coordinates_of(ri, rj, v).inside) note_outside(ctx, ri, rj, v);
    }
  }

  void block(simd::Level level, const Context& ctx, ContactRows& r) const override {
    simd::run(level, [&] { bridge_rows(ctx, r); });
  }

  // Per row with a bridge: its rupture gap (cached with the volume it is for: a new or changed
  // bridge looks it up again, and a stage that sets a parameter clears the cache), then the force
  // at its gap; ruptured bridges are left inactive (the liquid takes the volume back).
  void bridge_rows(const Context& ctx, ContactRows& r) const {
    const double* vol = r.column(volume_slot_);
    double* cached = r.state(cached_volume_slot_);
    double* gaps = r.state(rupture_slot_);
    const auto& radius = ctx.particles.radius;
    for (std::size_t k = 0; k < r.size; ++k) {
      const double v = vol[k];
      if (!(v > 0.0) || (r.applies && !r.applies[k])) continue;
      const double ri = radius[r.i[k]], rj = radius[r.j[k]];
      const Coordinates at = coordinates_of(ri, rj, v);
      if (cached[k] != v) gaps[k] = rupture_of(at, v), cached[k] = v;
      const double rupture = gaps[k];
      const double gap = r.gap[k];
      if (gap > rupture) continue;
      const double xi = gap <= 0 ? 0.0 : 2 / std::numbers::pi * std::asin(std::sqrt(gap / rupture));
      r.fn_cohesion[k] -= two_pi_gamma_ * std::sqrt(ri * rj) * std::exp(table().force_at(at.ratio, at.log_volume, contact_angle_, xi));
      r.acting[k] = 1.0;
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
  std::uint64_t outside_ = 0;  // bridge-steps outside the table so far
  bool warned_ = false;
};

}  // namespace granframe::capillary

GRANFRAME_PLUGIN("laplace_young", "0.1.0", [](granframe::Registry& r) {
  r.add<granframe::capillary::LaplaceYoung>("capillary/laplace_young", granframe::Kind::interaction);
})
