// capillary/linear_bridge: an example out-of-tree capillary law (tools/plugin_template).
// f = -kappa R in overlap, -kappa R (1 - gap/d) for 0 <= gap < d, 0 beyond, d = c V^(1/3).
#include <granframe/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

// A force that falls linearly from its contact value to zero at the rupture gap: the simplest
// bridge law with a finite reach. R = sqrt(Ri Rj) as in Richefeu et al. (2006) eq. (4); the
// rupture gap scales as V^(1/3) as in Lian, Thornton, Adams (1993) for a wetting liquid.
class LinearBridge final : public granframe::Interaction {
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

  void compute(granframe::Context& ctx, granframe::ContactBatch& b) override {
    if (b.walls) return;
    granframe::ContactTable& t = b.table;
    const auto volume = std::as_const(t).state(volume_slot_);
    const auto& radius = ctx.particles.radius;
    for (std::size_t c = b.begin; c < b.end; ++c) {
      if (!(volume[c] > 0.0) || !applies(ctx, b, c)) continue;
      const double d = rupture_gap(volume[c]);
      const double gap = t.gap[c];
      if (gap >= d) continue;  // ruptured: left inactive, so the liquid gets a `broken` event
      const double at_contact = kappa_ * std::sqrt(radius[t.i[c]] * radius[t.j[c]]);
      t.fn_cohesion[c] -= gap <= 0.0 ? at_contact : at_contact * (1.0 - gap / d);
      t.active[c] = 1;  // acts across the gap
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
