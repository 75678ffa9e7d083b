// damping/normal_viscous: fd = -2·αn·sqrt(m·kn)·δ̇n in overlap, with the dissipative sign
// (the paper prints +, which would inject energy; physics.md).
#include "laws.hpp"
#include <granframe/lightest_pair.hpp>

#include <cmath>

namespace granframe::contact {

void NormalViscous::declare(Declaration& d) {
  d.summary("Viscous normal damping fd = -2 alpha_n sqrt(m kn) d(gap)/dt in overlap; kn from the "
            "elastic laws before it in the stack, m the reduced mass.")
      .reference("Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006), eq. (3); Schafer, Dippel, Wolf, J. Phys. I 6 (1996)");
  d.real("alpha_n").unit("-").non_negative().doc("damping rate (fraction of critical damping); >= 1 is overdamped");
  d.boolean("clip").def(false).doc(
      "forbid the elastic+damping force from becoming attractive (at alpha_n = 0.8 the restitution "
      "coefficient goes from 0.015 to 0.18)");
}

void NormalViscous::configure(const Params& p) {
  alpha_ = p.real("alpha_n");
  clip_ = p.boolean("clip");
}

void NormalViscous::setup(Context& ctx) {
  kn_ = 0;
  for (auto* law : ctx.interactions) {
    if (law == this) break;
    kn_ += law->normal_stiffness();
  }
  if (kn_ <= 0)
    throw UsageError("damping/normal_viscous needs an elastic law with a linear stiffness (e.g. elastic/linear) "
                     "before it in interactions:");
  if (alpha_ >= 1.0)
    ctx.log.warn("damping/normal_viscous: alpha_n = {} >= 1 is overdamped: colliding spheres do not bounce "
                 "and separate only as the spring relaxes", alpha_);
  pair_root_ = ctx.pairs.register_state("damping_root_reduced_mass", 0.0);
  wall_root_ = ctx.wall_contacts.register_state("damping_root_reduced_mass", 0.0);
}

// sqrt(m) per row, kept while the rows stay the same: a reduced mass changes only when the
// table's rows do, and a square root per row and step costs more than reading it.
void NormalViscous::prepare(Context& ctx) {
  auto refresh = [](ContactTable& t, int slot, std::uint64_t& generation) {
    if (generation == t.generation()) return;
    auto root = t.state(slot);
    for (std::size_t c = 0; c < t.size(); ++c) root[c] = std::sqrt(t.reduced_mass[c]);
    generation = t.generation();
  };
  refresh(ctx.pairs, pair_root_, pair_generation_);
  if (acts_on_walls) refresh(ctx.wall_contacts, wall_root_, wall_generation_);
}

// In overlap only, by a select (the kernel fills the normal and relative velocity of every row).
// clip: the elastic + damping sum (fn_contact so far) never attractive.
void NormalViscous::rows(const Context&, ContactRows& r) const {
  const double coef = 2.0 * alpha_ * std::sqrt(kn_);
  const double* root_mass = r.column(r.walls ? wall_root_ : pair_root_);
  for (std::size_t k = 0; k < r.size; ++k) {
    const double gap_rate = r.velocity[0][k] * r.normal[0][k] + r.velocity[1][k] * r.normal[1][k] +
                            r.velocity[2][k] * r.normal[2][k];
    const double fd = -coef * root_mass[k] * gap_rate;
    const double clipped = clip_ && r.fn_contact[k] + fd < 0.0 ? -r.fn_contact[k] : fd;
    r.fn_contact[k] += r.gap[k] < 0.0 ? clipped : 0.0;
  }
}

void NormalViscous::advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const {
  const auto lp = lightest_pair(ctx.particles);
  if (lp.reduced_mass <= 0 || kn_ <= 0) return;
  // Explicit spring-dashpot stability limit: dt < 2/omega0 (sqrt(1 + alpha^2) - alpha).
  const double omega0 = std::sqrt(kn_ / lp.reduced_mass);
  out.push_back({"damping/normal_viscous",
                 fmt::format("damped contact (alpha_n = {:g}), {}", alpha_, lp.label),
                 2.0 / omega0 * (std::sqrt(1.0 + alpha_ * alpha_) - alpha_), true});
}

}  // namespace granframe::contact
