// What both capillary laws share: kappa from its two possible sources, the bridge_volume
// column and the shape cache, the neighbour range, and the time-step advice.
#include "bridge_law.hpp"

#include <fmt/format.h>

#include <granframe/simd.hpp>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <limits>
#include <numbers>

namespace granframe::capillary {

void BridgeLaw::declare_common(Declaration& d) {
  d.real("kappa").unit("N/m").optional().positive().doc(
      "capillary force prefactor kappa = 2 pi gamma_s cos(theta); give it or surface_tension, not both");
  d.real("surface_tension").unit("N/m").optional().positive().doc(
      "liquid surface tension gamma_s; kappa is then 2 pi gamma_s cos(contact_angle)");
  d.real("contact_angle").unit("rad").def(0.0).min(0.0).max(std::numbers::pi / 2, true).doc(
      "solid-liquid-gas contact angle theta, in radians (0 = perfectly wetting); sets the rupture gap and, "
      "with surface_tension, kappa");
  d.validate = [](const Params& p) {
    std::vector<std::string> e;
    if (p.has("kappa") == p.has("surface_tension"))
      e.push_back(p.has("kappa") ? "give kappa or surface_tension, not both"
                                 : "give the force prefactor: kappa (N/m) or surface_tension (N/m)");
    return e;
  };
}

void BridgeLaw::configure(const Params& p) {
  contact_angle_ = p.real("contact_angle");
  kappa_ = p.has("kappa") ? p.real("kappa") : 2.0 * std::numbers::pi * p.real("surface_tension") * std::cos(contact_angle_);
  cache_stale_ = true;
}

void BridgeLaw::setup(Context& ctx) {
  if (acts_on_walls)
    throw UsageError(fmt::format("{}: capillary bridges with walls are not modelled (the liquid never forms "
                                 "them); remove `walls: true`", type()));
  ContactTable& t = ctx.pairs;
  volume_slot_ = t.register_state("bridge_volume", 0.0);
  // Each bridge's shape, kept with the volume it is for: recomputed only when the volume changes.
  std::string prefix = name();
  std::replace(prefix.begin(), prefix.end(), '/', '_');
  cached_volume_slot_ = t.register_state(prefix + ".cached_volume", 0.0);
  force_slot_ = t.register_state(prefix + ".force_at_contact", 0.0);
  decay_slot_ = t.register_state(prefix + ".decay", 0.0);
  rupture_slot_ = t.register_state(prefix + ".rupture_gap", 0.0);
  smallest_radius_ = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < ctx.particles.size(); ++i) smallest_radius_ = std::min(smallest_radius_, ctx.particles.radius[i]);
  ctx.log.info("{}: kappa = {:g} N/m, contact angle {:g} rad", type(), kappa_, contact_angle_);
}

void BridgeLaw::prepare(Context& ctx) {
  ContactTable& t = ctx.pairs;
  if (cache_stale_) {  // a stage changed a parameter: every shape is recomputed once
    auto cached = t.state(cached_volume_slot_);
    std::fill(cached.begin(), cached.end(), 0.0);
    cache_stale_ = false;
    checked_generation_ = ~std::uint64_t{0};
  }
  // The shapes are those of the volumes of the last check while no one took the volume column
  // for writing and the rows stayed the same: then no block needs its check.
  volumes_checked_ = checked_generation_ == t.generation() && checked_version_ == t.state_version(volume_slot_);
  checked_generation_ = t.generation();
  checked_version_ = t.state_version(volume_slot_);
}

double BridgeLaw::range(const Context& ctx) const {
  // The first call comes after every component's setup, before the first neighbour build:
  // the one place where a missing liquid component can be reported before anything runs.
  if (!liquid_checked_) {
    if (ctx.particles.find_field("film_volume") < 0)
      throw UsageError(fmt::format(
          "{}: capillary bridges need a liquid component to create them; add e.g. `liquid: {{type: "
          "liquid/homogeneous, water_content: 0.007}}` (or bridge_volume: V for one fixed volume per bond)",
          type()));
    liquid_checked_ = true;
  }
  // The largest volume bounds every rupture gap: a bridge never acts beyond range(). Asked at
  // every step (neighbour check), over every pair: non-negative doubles order as their bit
  // patterns do as integers, so an integer maximum, which vectorises (simd.hpp), finds the
  // largest volume exactly; negative volumes come out below 0 and are ignored, as before. A
  // result that is not a finite volume (a NaN somewhere) is re-derived by the plain loop.
  const ContactTable& t = ctx.pairs;
  if (ranged_generation_ == t.generation() && ranged_version_ == t.state_version(volume_slot_))
    return ranged_volume_ > 0 ? rupture_bound(ranged_volume_) : 0.0;  // no volume written since
  const auto volume = t.state(volume_slot_);
  const double* values = volume.data();
  const std::size_t n = volume.size();
  std::int64_t top = 0;
  simd::run(simd::level(), [&] {
    std::int64_t m = 0;
    for (std::size_t c = 0; c < n; ++c) {
      const auto bits = std::bit_cast<std::int64_t>(values[c]);
      m = bits > m ? bits : m;
    }
    top = m;
  });
  double vmax = std::bit_cast<double>(top);
  if (!(vmax <= std::numeric_limits<double>::max())) {
    vmax = 0;
    for (double v : volume) vmax = std::max(vmax, v);
  }
  ranged_generation_ = t.generation();
  ranged_version_ = t.state_version(volume_slot_);
  ranged_volume_ = vmax;
  return vmax > 0 ? rupture_bound(vmax) : 0.0;
}

void BridgeLaw::advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const {
  if (volume_slot_ < 0) return;
  const ContactTable& t = ctx.pairs;
  const auto volume = t.state(volume_slot_);
  const auto& p = ctx.particles;
  double worst = std::numeric_limits<double>::infinity();
  std::size_t worst_c = 0;
  for (std::size_t c = 0; c < t.size(); ++c) {
    if (!(volume[c] > 0)) continue;
    const Index i = t.i[c], j = t.j[c];
    const double k = stiffness_at_contact(shape(volume[c], p.radius[i], p.radius[j]));
    const double m = 1.0 / (1.0 / p.mass[i] + 1.0 / p.mass[j]);
    const double dt = 2.0 / std::sqrt(k / m);
    if (dt < worst) {
      worst = dt;
      worst_c = c;
    }
  }
  if (!std::isfinite(worst)) return;
  const Index i = t.i[worst_c], j = t.j[worst_c];
  // The attraction softens as the gap opens (a negative stiffness): the motion is not
  // oscillatory, so exceeding this bound costs accuracy near contact, not stability.
  out.push_back({type(),
                 fmt::format("capillary stiffness at contact {:.3g} N/m, {:.3g} mm - {:.3g} mm bridge of {:.3g} m^3",
                             stiffness_at_contact(shape(volume[worst_c], p.radius[i], p.radius[j])),
                             2e3 * p.radius[i], 2e3 * p.radius[j], volume[worst_c]),
                 worst, false});
}

}  // namespace granframe::capillary
