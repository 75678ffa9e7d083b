// capillary/linear_bridge: an example out-of-tree capillary law (tools/plugin_template).
// f = -kappa R in overlap, -kappa R (1 - gap/d) for 0 <= gap < d, 0 beyond, d = c V^(1/3).
#include <granframe/contact_model.hpp>
#include <granframe/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

// A force that falls linearly from its contact value to zero at the rupture gap: the simplest
// bridge law with a finite reach. R = sqrt(Ri Rj) as in Richefeu et al. (2006) eq. (4); the
// rupture gap scales as V^(1/3) as in Lian, Thornton, Adams (1993) for a wetting liquid.
class LinearBridge final : public granframe::ContactLawOf<LinearBridge> {
 public:
  static void declare(granframe::Declaration& d) {
    d.summary("Capillary bridge with a linear decay: f = -kappa R for gap < 0, -kappa R (1 - gap/d) for "
              "0 <= gap < d, 0 beyond (the bridge ruptures); R = sqrt(Ri Rj), d = rupture_factor Vb^(1/3). "
              "Acts on pairs whose bridge_volume > 0 (set by the liquid component).")
        .reference("example law of tools/plugin_template; R after Richefeu, Radjai, El Youssoufi, Eur. Phys. "
                   "J. E 21 (2006) 359, eq. (4); rupture gap after Lian, Thornton, Adams, J. Colloid "
                   "Interface Sci. 161 (1993) 138");
    d.real("kappa").unit("N/m").positive().doc("force prefactor: the attraction at contact is kappa R");
    d.real("rupture_factor").unit("-").def(1.0).positive().doc(
        "c in the rupture gap d = c Vb^(1/3) (1 is Lian's formula for a perfectly wetting liquid)");
  }

  void configure(const granframe::Params& p) override {
    kappa_ = p.real("kappa");
    rupture_factor_ = p.real("rupture_factor");
  }

  // The liquid component owns the bridges; this law reads the volume it writes.
  void setup(granframe::Context& ctx) override {
    if (acts_on_walls) throw granframe::UsageError(type() + ": no bridges with walls; remove `walls: true`");
    volume_slot_ = ctx.pairs.register_state("bridge_volume", 0.0);
  }

  // Bridges act across a gap: the neighbour search must reach the largest rupture gap.
  double range(const granframe::Context& ctx) const override {
    if (ctx.particles.find_field("film_volume") < 0)
      throw granframe::UsageError(type() + ": capillary bridges need a liquid component, e.g. "
                                  "`liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}`");
    double largest = 0;
    for (double v : std::as_const(ctx.pairs).state(volume_slot_)) largest = std::max(largest, v);
    return rupture_gap(largest);
  }
  // Tells the liquid which pairs a bridge of this volume can span (it must grow with volume).
  double bridge_rupture_distance(double volume, double ri, double rj) const override { return rupture_gap(volume); }
  bool default_walls() const override { return false; }

  // The force sum this law adds to: the attraction goes to fn_cohesion, so a friction law after
  // it reads fn_contact as the laws before it left it; and it holds pairs across a gap (acting).
  unsigned writes() const override { return fn_cohesion_column | acting_flag; }

  // One block of the pair table (at most ContactRows::kRows rows), compiled for every vector
  // level. The arithmetic loop reads and writes only the block's arrays and local ones, with
  // selects instead of branches, so that it vectorises: the radii (read by sphere index) and
  // the rupture gaps (a library call) are computed before it, each in a loop of its own.
  void rows(const granframe::Context& ctx, granframe::ContactRows& r) const {
    constexpr std::size_t B = granframe::ContactRows::kRows;
    const std::size_t m = r.size;
    const double* __restrict volume = r.column(volume_slot_);  // read-only: not a change of the column
    const double* __restrict radius = ctx.particles.radius.data();
    alignas(64) double radii[B], rupture[B];
    for (std::size_t k = 0; k < m; ++k) radii[k] = radius[r.i[k]] * radius[r.j[k]];
    for (std::size_t k = 0; k < m; ++k) rupture[k] = rupture_gap(volume[k]);
    const double kappa = kappa_;
    for (std::size_t k = 0; k < m; ++k) {
      const double gap = r.gap[k], d = rupture[k];
      // A bridge beyond its rupture gap no longer acts, so the liquid gets a `broken` event.
      const bool bond = (volume[k] > 0.0) & !(gap >= d);
      const double at_contact = kappa * std::sqrt(radii[k]);
      const double attraction = gap <= 0.0 ? at_contact : at_contact * (1.0 - gap / d);
      r.fn_cohesion[k] -= bond ? attraction : 0.0;
      r.acting[k] = bond ? 1.0 : r.acting[k];  // holds the pair, across the gap too
    }
  }

 private:
  double rupture_gap(double volume) const { return volume > 0 ? rupture_factor_ * std::cbrt(volume) : 0.0; }
  double kappa_ = 0, rupture_factor_ = 1;
  int volume_slot_ = -1;
};

}  // namespace

GRANFRAME_PLUGIN("bridges", "0.1.0", [](granframe::Registry& r) {
  r.add<LinearBridge>("capillary/linear_bridge", granframe::Kind::interaction);
})
