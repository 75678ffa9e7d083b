// equilibrium: the stage-ending criterion of static equilibrium. The paper's test (every friction
// force strictly inside the Coulomb cone) with a kinetic-energy and an unbalanced-force threshold.
//
// Cross-plugin contract: friction/viscous_coulomb registers the contact state column
// `friction_mobilisation` = gamma_t |v_t| / (mu fn_contact) (< 1 strictly inside the cone; 1e30
// when fn_contact <= 0 while sliding; 0 out of overlap). It is read here from both contact tables
// when present; without it (no friction law) the friction part of the criterion is vacuous.
#include <granframe/plugin.hpp>

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <string>

namespace granframe {
namespace {

constexpr const char* kMobilisationColumn = "friction_mobilisation";

class Equilibrium final : public Condition {
 public:
  static void declare(Declaration& d) {
    d.summary(
         "Static equilibrium, checked every check_every steps and met after `consecutive` passing checks in a "
         "row: (1) every interacting contact strictly inside the Coulomb cone, friction_mobilisation < "
         "max_mobilisation (vacuous without a friction law; contacts below cone_min_force left out; "
         "outside_cone_fraction may tolerate a few); (2) kinetic energy (translation and rotation) of "
         "the force network (particles with a force-carrying contact; rattlers are left out) below "
         "kinetic_energy_ratio x the elastic energy stored in the contacts, sum fn_contact^2 / (2 kn) "
         "(or below kinetic_energy J if given); (3) mean |net force| over the same particles below "
         "unbalanced_force x the mean |force| of the force-carrying contacts (pairs and walls); never met "
         "without a force-carrying contact (a gas at rest is not a packing). Emits "
         "`equilibrium_reached`; /series/ gets equilibrium_max_mobilisation, equilibrium_kinetic_energy "
         "(the ratio), equilibrium_unbalanced_force and equilibrium_outside_cone (fraction of the tested "
         "contacts failing the Coulomb test).")
        .reference("Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E (2007), sec. 2 (friction inside the Coulomb cone); "
                   "thresholds: docs/protocol.md");
    d.real("max_mobilisation").unit("-").positive().def(1.0).doc(
        "bound on gamma_t |v_t| / (mu fn) at every contact (strict; 1 = the paper's Coulomb-cone criterion)");
    d.real("cone_min_force").unit("-").non_negative().def(0.0).doc(
        "contacts whose elastic + damping normal force is below this fraction of its mean over the "
        "overlapping contacts are left out of the Coulomb test (0: every contact, the paper's test; a contact "
        "opening under a tensile bond slides at a threshold mu fn_contact that tends to 0)");
    d.real("outside_cone_fraction").unit("-").min(0).max(1).def(0.0).doc(
        "fraction of the tested contacts allowed outside the cone (0: none, the paper's test); with no tangential "
        "spring a contact carrying a tangential force ft creeps at ft / gamma_t, so a wet packing creeps for long "
        "(docs/protocol.md)");
    d.boolean("coulomb_cone").def(true).doc(
        "test the Coulomb cone; false for a stage that sets mu = 0, where friction/viscous_coulomb marks every "
        "sliding contact as outside the cone (1e30)");
    d.real("kinetic_energy_ratio").unit("-").positive().def(1e-4).doc(
        "bound on the kinetic energy relative to the elastic energy stored in the contacts");
    d.real("kinetic_energy").unit("J").optional().positive().doc(
        "absolute bound on the kinetic energy of the force network; replaces kinetic_energy_ratio when given");
    d.real("unbalanced_force").unit("-").positive().def(1e-3).doc(
        "bound on mean |net force on a particle| / mean |contact force|");
    d.integer("check_every").unit("steps").min(1).def(std::int64_t(100)).doc(
        "steps between checks (a check costs two passes over the contacts and one over the particles)");
    d.integer("consecutive").unit("checks").min(1).def(std::int64_t(3)).doc(
        "passing checks in a row needed (guards against a passing instant of an oscillation)");
  }

  void configure(const Params& p) override {
    max_mobilisation_ = p.real("max_mobilisation");
    coulomb_cone_ = p.boolean("coulomb_cone");
    cone_min_force_ = p.real("cone_min_force");
    outside_fraction_ = p.real("outside_cone_fraction");
    kinetic_ratio_ = p.real("kinetic_energy_ratio");
    kinetic_absolute_ = p.has("kinetic_energy") ? p.real("kinetic_energy") : -1.0;
    unbalanced_ = p.real("unbalanced_force");
    check_every_ = p.integer("check_every");
    consecutive_ = p.integer("consecutive");
  }

  void setup(Context& ctx) override {
    stiffness_ = 0;
    for (auto* law : ctx.interactions) stiffness_ += law->normal_stiffness();
    if (!(stiffness_ > 0) && kinetic_absolute_ < 0)
      throw UsageError("equilibrium: no contact law declares a linear normal stiffness, so the stored elastic "
                       "energy that scales kinetic_energy_ratio is unknown; give kinetic_energy (J) instead");
  }

  bool satisfied(Context& ctx) override {
    if (!evaluated_ || ctx.stage.start_step != stage_start_ || ctx.stage.index != stage_index_) {
      stage_start_ = ctx.stage.start_step;
      stage_index_ = ctx.stage.index;
      passed_in_a_row_ = 0;
    }
    if ((ctx.step - ctx.stage.start_step) % check_every_ != 0) return false;
    evaluate(ctx);
    evaluated_ = true;
    const bool friction_ok = !coulomb_cone_ || !has_mobilisation_ ||
                             (outside_fraction_ > 0 ? outside_cone_ <= outside_fraction_ * cone_tested_ : outside_cone_ == 0);
    const bool kinetic_ok = kinetic_absolute_ >= 0 ? kinetic_ < kinetic_absolute_ : kinetic_ratio_value_ < kinetic_ratio_;
    const bool balance_ok = unbalanced_value_ < unbalanced_;
    // A gas at rest balances trivially; a stage waiting for equilibrium waits for a packing.
    const bool packed = force_carrying_ > 0;
    passed_in_a_row_ = packed && friction_ok && kinetic_ok && balance_ok ? passed_in_a_row_ + 1 : 0;
    if (passed_in_a_row_ < consecutive_) return false;
    // Each of the three tests named with its measured value and its bound, so that a reader sees
    // what was tested and by how much it passed.
    std::string cone;
    if (!has_mobilisation_) cone = "Coulomb cone not tested (no friction law writes friction_mobilisation)";
    else if (!coulomb_cone_) cone = "Coulomb cone not tested (coulomb_cone: false)";
    else
      cone = fmt::format("Coulomb cone: {} of {} tested contacts at friction mobilisation >= {:g} (allowed: {}), "
                         "largest {:.3g}{}", outside_cone_, cone_tested_, max_mobilisation_,
                         outside_fraction_ > 0 ? fmt::format("{:g} of them", outside_fraction_) : std::string("none"),
                         max_mob_,
                         cone_min_force_ > 0 ? fmt::format(" (contacts under {:g} x the mean elastic normal force not "
                                                           "tested)", cone_min_force_)
                                             : std::string());
    const std::string kinetic =
        kinetic_absolute_ >= 0 ? fmt::format("kinetic energy {:.3g} J < {:g} J", kinetic_, kinetic_absolute_)
                               : fmt::format("kinetic/elastic energy {:.3g} < {:g}", kinetic_ratio_value_, kinetic_ratio_);
    ctx.log.info("equilibrium reached at step {} ({} passing checks in a row, every {} steps): {}; unbalanced force "
                 "{:.3g} < {:g} ({} force-carrying contacts, {} rattlers left out); {}",
                 ctx.step, passed_in_a_row_, check_every_, kinetic, unbalanced_value_, unbalanced_, force_carrying_,
                 rattlers_, cone);
    ctx.events.emit(Event{"equilibrium_reached",
                          {{"max_mobilisation", has_mobilisation_ ? max_mob_ : 0.0},
                           {"kinetic_energy_ratio", kinetic_ratio_value_},
                           {"kinetic_energy", kinetic_},
                           {"unbalanced_force", unbalanced_value_}}});
    return true;
  }

  void series(Context& ctx, SeriesSink& sink) override {
    // Only the condition of the running stage reports: several stages may each own one, and a
    // column must appear once per row.
    if (!evaluated_ || ctx.stage.index != stage_index_ || ctx.stage.start_step != stage_start_) return;
    sink.put("equilibrium_max_mobilisation", has_mobilisation_ ? max_mob_ : std::numeric_limits<double>::quiet_NaN());
    sink.put("equilibrium_kinetic_energy", kinetic_ratio_value_);
    sink.put("equilibrium_unbalanced_force", unbalanced_value_);
    sink.put("equilibrium_outside_cone",
             has_mobilisation_ && cone_tested_ ? double(outside_cone_) / cone_tested_ : std::numeric_limits<double>::quiet_NaN());
  }

  // The checks passed so far in its stage and the last measured values, so that a resumed
  // stage ends at the same step and reports the same /series/ values.
  std::vector<double> save_state() const override {
    return {2.0, double(passed_in_a_row_), double(stage_index_), double(stage_start_), evaluated_ ? 1.0 : 0.0,
            has_mobilisation_ ? 1.0 : 0.0, max_mob_, kinetic_, kinetic_ratio_value_, unbalanced_value_,
            double(outside_cone_), double(cone_tested_), double(force_carrying_), double(rattlers_)};
  }
  void load_state(std::span<const double> s) override {
    if (s.size() != 14 || s[0] != 2.0)
      throw UsageError(fmt::format("equilibrium: checkpoint state has {} values, expected 14 (version 2)", s.size()));
    passed_in_a_row_ = static_cast<std::int64_t>(s[1]);
    stage_index_ = static_cast<int>(s[2]);
    stage_start_ = static_cast<std::int64_t>(s[3]);
    evaluated_ = s[4] != 0;
    has_mobilisation_ = s[5] != 0;
    max_mob_ = s[6];
    kinetic_ = s[7];
    kinetic_ratio_value_ = s[8];
    unbalanced_value_ = s[9];
    outside_cone_ = static_cast<std::size_t>(s[10]);
    cone_tested_ = static_cast<std::size_t>(s[11]);
    force_carrying_ = static_cast<std::size_t>(s[12]);
    rattlers_ = static_cast<std::size_t>(s[13]);
  }

 private:
  void evaluate(const Context& ctx) {
    const auto& p = ctx.particles;
    // Rattlers (no force-carrying contact) are left out: a sphere drifting through its cage
    // does not load the network, and with frictionless contacts nothing slows it between rare
    // collisions, so its kinetic energy would hold the stage for no mechanical reason.
    in_network_.assign(p.size(), 0);
    has_mobilisation_ = false;
    max_mob_ = 0;
    outside_cone_ = cone_tested_ = 0;
    double elastic = 0, contact_force_sum = 0, elastic_force_sum = 0;
    std::size_t overlapping = 0;
    force_carrying_ = 0;
    for (const ContactTable* t : {&ctx.pairs, &ctx.wall_contacts}) {
      for (std::size_t c = 0; c < t->size(); ++c) {
        if (!t->active[c]) continue;
        const double fe = t->fn_contact[c];
        if (t->gap[c] < 0 && fe > 0) {
          if (stiffness_ > 0) elastic += fe * fe / (2 * stiffness_);
          elastic_force_sum += fe;
          ++overlapping;
        }
        const double f = (-(fe + t->fn_cohesion[c]) * t->normal[c] + t->ft[c]).norm();
        if (!(f > 0)) continue;
        contact_force_sum += f;
        ++force_carrying_;
        in_network_[t->i[c]] = 1;
        if (!t->walls()) in_network_[t->j[c]] = 1;
      }
    }
    // The Coulomb test, over the contacts that carry enough elastic force to matter.
    const double weak = overlapping ? cone_min_force_ * elastic_force_sum / overlapping : 0.0;
    for (const ContactTable* t : {&ctx.pairs, &ctx.wall_contacts}) {
      const int slot = t->find_state(kMobilisationColumn);
      if (slot < 0) continue;
      has_mobilisation_ = true;
      const auto mobilisation = t->state(slot);
      for (std::size_t c = 0; c < t->size(); ++c) {
        if (!t->active[c] || (cone_min_force_ > 0 && !(t->fn_contact[c] >= weak))) continue;
        max_mob_ = std::max(max_mob_, mobilisation[c]);
        ++cone_tested_;
        if (!(mobilisation[c] < max_mobilisation_)) ++outside_cone_;
      }
    }
    kinetic_ = 0;
    double net_force_sum = 0;
    std::size_t network_particles = 0;
    rattlers_ = 0;
    for (std::size_t i = 0; i < p.owned(); ++i) {
      if (p.is_fixed(i)) continue;
      if (!in_network_[i]) {
        ++rattlers_;
        continue;
      }
      kinetic_ += 0.5 * p.mass[i] * p.velocity[i].squaredNorm() + 0.5 * p.inertia[i] * p.angular_velocity[i].squaredNorm();
      net_force_sum += p.force[i].norm();
      ++network_particles;
    }
    const double inf = std::numeric_limits<double>::infinity();
    kinetic_ratio_value_ = elastic > 0 ? kinetic_ / elastic : (kinetic_ > 0 ? inf : 0.0);
    const double mean_net = network_particles ? net_force_sum / network_particles : 0.0;
    const double mean_contact = force_carrying_ ? contact_force_sum / force_carrying_ : 0.0;
    unbalanced_value_ = mean_contact > 0 ? mean_net / mean_contact : (mean_net > 0 ? inf : 0.0);
  }

  bool coulomb_cone_ = true;
  double cone_min_force_ = 0, outside_fraction_ = 0;
  double max_mobilisation_ = 1, kinetic_ratio_ = 1e-4, kinetic_absolute_ = -1, unbalanced_ = 1e-3;
  std::int64_t check_every_ = 100, consecutive_ = 3;
  double stiffness_ = 0;

  bool evaluated_ = false;
  std::int64_t stage_start_ = -1;
  int stage_index_ = -1;
  std::int64_t passed_in_a_row_ = 0;
  bool has_mobilisation_ = false;
  std::size_t force_carrying_ = 0, rattlers_ = 0, outside_cone_ = 0, cone_tested_ = 0;
  std::vector<std::uint8_t> in_network_;  // scratch, kept between checks
  double max_mob_ = 0, kinetic_ = 0, kinetic_ratio_value_ = 0, unbalanced_value_ = 0;
};

}  // namespace
}  // namespace granframe

GRANFRAME_PLUGIN("equilibrium", "0.1.0", [](granframe::Registry& r) {
  r.add<granframe::Equilibrium>("equilibrium", granframe::Kind::condition);
})
