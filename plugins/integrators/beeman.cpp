// Beeman's scheme with a predicted velocity for velocity-dependent forces: Verlet's positions,
// velocities from a three-point acceleration history, one force evaluation per step.
#include "integrators.hpp"

#include <fmt/format.h>

namespace granframe::integrators {
namespace {

// With h the step and a_{n-1}, a_n, a_{n+1} the accelerations of three successive steps
// (Beeman 1976, eqs. 9-10; the predicted velocity is the Adams-Bashforth estimate used when
// forces depend on velocity, e.g. Refson's Moldy):
//   x_{n+1} = x_n + h v_n + h^2 (4 a_n - a_{n-1}) / 6
//   v_pred  = v_n + h (3 a_n - a_{n-1}) / 2          (what damping and friction see)
//   v_{n+1} = v_n + h (2 a_{n+1} + 5 a_n - a_{n-1}) / 6
// Written with j = (a_n - a_{n-1}) / h_prev so that a stage may change dt: with h_prev = h
// these are the formulas above. a_{n-1} lives in a particle field (checkpointed with the
// store); the first step takes a_{-1} = a_0.
class Beeman final : public Integrator {
 public:
  static void declare(Declaration& d) {
    d.summary("Beeman's scheme: Verlet positions x += h v + h^2 (4 a - a_prev)/6, forces evaluated with the "
              "predicted velocity v + h (3 a - a_prev)/2, then v += h (2 a_new + 5 a - a_prev)/6; spheres rotate "
              "with I = 2/5 m R^2 by the same formulas. The previous accelerations are particle fields "
              "(beeman_acceleration, beeman_angular_acceleration) kept in checkpoints.")
        .reference("Beeman, J. Comput. Phys. 20 (1976) 130; Refson, Comput. Phys. Commun. 126 (2000) 310 (Moldy)");
    d.real("dt").unit("s").positive().doc("time step");
  }
  void configure(const Params& p) override { dt_ = p.real("dt"); }
  double dt() const override { return dt_; }
  // tools/integrator_limits.py: the predicted velocity sees a new force 11/6-fold.
  double viscous_rate_limit() const override { return 0.39; }
  double stable_omega_dt(double damping_ratio) const override {
    static constexpr DampedLimits kLimits{2.0, 1.447, 1.077, 0.835, 0.672, 0.559, 0.477, 0.415, 0.366, 0.328, 0.297};
    return damped_limit(kLimits, damping_ratio);  // tools/integrator_limits.py
  }
  void setup(Context& ctx) override {
    auto& p = ctx.particles;
    acceleration_slot_ = register_vector_field(p, "beeman_acceleration");
    angular_slot_ = register_vector_field(p, "beeman_angular_acceleration");
  }
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override {
    advise_linear_contact(ctx, type(), "Beeman with predicted velocities", 0.29, out);
  }
  std::vector<double> save_state() const override { return {started_ ? 1.0 : 0.0, previous_dt_}; }
  void load_state(std::span<const double> s) override {
    if (s.size() < 2) return;
    started_ = s[0] != 0.0;
    previous_dt_ = s[1];
  }
  PhaseMask phases() const override {
    return phase_bit(Phase::integrate_first) | phase_bit(Phase::integrate_second);
  }
  void run(Phase phase, Context& ctx) override {
    auto& p = ctx.particles;
    const std::size_t n = p.owned();
    const double h = dt_;
    auto previous = p.field(acceleration_slot_);
    auto previous_angular = p.field(angular_slot_);
    if (phase == Phase::integrate_first) {
      base_velocity_.resize(n);
      base_angular_.resize(n);
      const double hp = started_ ? previous_dt_ : h;
      for (std::size_t i = 0; i < n; ++i) {
        if (p.is_fixed(static_cast<Index>(i))) {
          p.position[i] += h * p.velocity[i];
          continue;
        }
        const Vec3 a = p.force[i] / p.mass[i], alpha = p.torque[i] / p.inertia[i];
        Vec3 a_prev = Vec3::Map(&previous[3 * i]), alpha_prev = Vec3::Map(&previous_angular[3 * i]);
        if (!started_) {
          a_prev = a;
          alpha_prev = alpha;
        }
        const Vec3 jerk = (a - a_prev) / hp, angular_jerk = (alpha - alpha_prev) / hp;
        const Vec3 v = p.velocity[i], w = p.angular_velocity[i];
        p.position[i] += h * v + h * h * (0.5 * a + (h / 6.0) * jerk);
        // What the corrector adds to h a_{n+1}/3 once the new forces are known.
        base_velocity_[i] = v + h * (2.0 / 3.0) * a + (h * h / 6.0) * jerk;
        base_angular_[i] = w + h * (2.0 / 3.0) * alpha + (h * h / 6.0) * angular_jerk;
        p.velocity[i] = v + h * a + (0.5 * h * h) * jerk;
        p.angular_velocity[i] = w + h * alpha + (0.5 * h * h) * angular_jerk;
        Vec3::Map(&previous[3 * i]) = a;
        Vec3::Map(&previous_angular[3 * i]) = alpha;
      }
      started_ = true;
      previous_dt_ = h;
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        if (p.is_fixed(static_cast<Index>(i))) continue;
        p.velocity[i] = base_velocity_[i] + (h / 3.0 / p.mass[i]) * p.force[i];
        p.angular_velocity[i] = base_angular_[i] + (h / 3.0 / p.inertia[i]) * p.torque[i];
      }
    }
  }

 private:
  static int register_vector_field(ParticleStore& p, const std::string& name) {
    const int slot = p.register_field(name, 3, 0.0);
    if (p.fields()[slot].components != 3)
      throw UsageError(fmt::format("beeman: the particle field '{}' exists with {} components, expected 3", name,
                                   p.fields()[slot].components));
    return slot;
  }

  double dt_ = 0;
  bool started_ = false;    // false until the first step: a_{-1} is then taken as a_0
  double previous_dt_ = 0;  // the h of the step that wrote the stored accelerations
  int acceleration_slot_ = -1, angular_slot_ = -1;
  std::vector<Vec3> base_velocity_, base_angular_;  // within one step only: no checkpoint needed
};

}  // namespace

void register_beeman(Registry& r) { r.add<Beeman>("beeman", Kind::integrator); }

}  // namespace granframe::integrators
