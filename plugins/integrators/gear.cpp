// Gear predictor-corrector (the classic DEM/MD "Gear 5th order"): a Taylor predictor of position
// and its time derivatives, then one correction from the new forces.
#include "integrators.hpp"

#include <fmt/format.h>

#include <array>

namespace granframe::integrators {
namespace {

// Gear (1971) for x'' = f(x, x'), in unscaled derivatives as in Allen & Tildesley's fiche F.2 so
// that a stage may change dt: with D_0 = x, D_1 = v, D_2 = a, D_3 ... D_order,
//   predict (integrate_first):  D_k += sum_{m>k} D_m h^(m-k)/(m-k)!
//   correct (integrate_second): D_k += c_k (h^2/2) k!/h^k (F/m - D_2_predicted)
// Corrector coefficients c_k (Gear 1971; Allen & Tildesley 1987, appendix E) for forces that
// depend on velocity, as DEM contact forces do (c_0 = 3/16 rather than 3/20 for order 5):
//   order 3: 1/6, 5/6, 1, 1/3
//   order 4: 19/90, 3/4, 1, 1/2, 1/12
//   order 5: 3/16, 251/360, 1, 11/18, 1/6, 1/60
// Forces are evaluated at the predicted positions with the predicted velocities (the kernel
// reads whatever velocity is in the store at force time): that is the method. Rotation uses the
// same scheme on omega (D_1 = omega, D_2 = torque/I, ...; the angle D_0 is not needed), so the
// sliding velocity v + omega x b is integrated consistently. The derivatives D_2..D_order are
// particle fields (gear_translation, gear_rotation) and so survive checkpoints.
constexpr int kMaxOrder = 5;
using Coefficients = std::array<double, kMaxOrder + 1>;
constexpr std::array<Coefficients, 3> kCorrector{{
    {1.0 / 6, 5.0 / 6, 1.0, 1.0 / 3, 0.0, 0.0},
    {19.0 / 90, 3.0 / 4, 1.0, 1.0 / 2, 1.0 / 12, 0.0},
    {3.0 / 16, 251.0 / 360, 1.0, 11.0 / 18, 1.0 / 6, 1.0 / 60},
}};
// Largest stable omega0·dt on a linear spring-dashpot over 0 <= alpha_n <= 1 (worst: alpha_n = 1),
// from the amplification matrix (docs/numerics.md). Undamped, order 4 slowly gains energy at
// every dt and order 5 is stable up to 0.31.
constexpr std::array<double, 3> kStableOmegaDt{0.26, 0.14, 0.08};
// tools/integrator_limits.py: omega0·dt with growth under 1 % per step at alpha_n = 0 ... 1 (the
// contact-stability guard's limit; undamped, order 4 grows slowly at any dt), and the viscous
// rate·dt whose predicted velocity never reverses.
constexpr std::array<DampedLimits, 3> kDampedOmegaDt{{
    {1.419, 1.100, 0.866, 0.697, 0.576, 0.487, 0.419, 0.368, 0.326, 0.293, 0.266},
    {0.940, 0.748, 0.551, 0.424, 0.341, 0.282, 0.240, 0.209, 0.184, 0.165, 0.149},
    {0.806, 0.505, 0.342, 0.251, 0.196, 0.160, 0.135, 0.116, 0.102, 0.091, 0.082},
}};
constexpr std::array<double, 3> kViscousRateLimit{0.36, 0.21, 0.12};

class Gear final : public Integrator {
 public:
  static void declare(Declaration& d) {
    d.summary("Gear predictor-corrector: Taylor prediction of x, v, a and higher derivatives, forces at the "
              "predicted positions and velocities, one correction (coefficients for velocity-dependent forces); "
              "spheres rotate with I = 2/5 m R^2 by the same scheme on omega. The derivatives are particle "
              "fields (gear_translation, gear_rotation) kept in checkpoints. Not symplectic: undamped energy drifts.")
        .reference("Gear, Numerical Initial Value Problems in ODEs (1971); Allen & Tildesley, Computer Simulation "
                   "of Liquids (1987), sec. 3.2 and app. E");
    d.real("dt").unit("s").positive().doc("time step");
    d.integer("order").def(std::int64_t(5)).min(3).max(5).doc(
        "highest time derivative of the position kept (3: 4-value, 4: 5-value, 5: 6-value Gear)");
  }
  void configure(const Params& p) override {
    dt_ = p.real("dt");
    const int order = static_cast<int>(p.integer("order"));
    if (order_ != 0 && order != order_)
      throw UsageError(fmt::format("gear: order cannot change during a run ({} -> {})", order_, order));
    order_ = order;
  }
  double dt() const override { return dt_; }
  double stable_omega_dt(double damping_ratio) const override {
    return damped_limit(kDampedOmegaDt[order_ - 3], damping_ratio);
  }
  double viscous_rate_limit() const override { return kViscousRateLimit[order_ - 3]; }
  void setup(Context& ctx) override {
    auto& p = ctx.particles;
    // Derivatives 2..order of position and 1..order-1 of omega (i.e. 2..order of the angle).
    const int components = 3 * (order_ - 1);
    translation_slot_ = register_derivatives(p, "gear_translation", components);
    rotation_slot_ = register_derivatives(p, "gear_rotation", components);
  }
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override {
    advise_linear_contact(ctx, type(), fmt::format("Gear order {}", order_), kStableOmegaDt[order_ - 3], out);
  }
  std::vector<double> save_state() const override { return {started_ ? 1.0 : 0.0}; }
  void load_state(std::span<const double> s) override {
    if (!s.empty()) started_ = s[0] != 0.0;
  }
  PhaseMask phases() const override {
    return phase_bit(Phase::integrate_first) | phase_bit(Phase::integrate_second);
  }
  void run(Phase phase, Context& ctx) override {
    if (phase == Phase::integrate_first) {
      if (!started_) start(ctx.particles);
      predict(ctx.particles);
    } else {
      correct(ctx.particles);
    }
  }

 private:
  static int register_derivatives(ParticleStore& p, const std::string& name, int components) {
    const int slot = p.register_field(name, components, 0.0);
    if (p.fields()[slot].components != components)
      throw UsageError(fmt::format("gear: the particle field '{}' has {} components (a checkpoint of another order?), "
                                   "order {} needs {}", name, p.fields()[slot].components, components / 3 + 1, components));
    return slot;
  }

  // The acceleration is the one known derivative at the start (the forces present: none before
  // the first step, since the kernel computes them within it); higher ones start at 0.
  void start(ParticleStore& p) {
    auto tr = p.field(translation_slot_), rot = p.field(rotation_slot_);
    const std::size_t stride = 3 * static_cast<std::size_t>(order_ - 1);
    for (std::size_t i = 0; i < p.owned(); ++i) {
      std::fill(tr.begin() + i * stride, tr.begin() + (i + 1) * stride, 0.0);
      std::fill(rot.begin() + i * stride, rot.begin() + (i + 1) * stride, 0.0);
      if (p.is_fixed(static_cast<Index>(i))) continue;
      Vec3::Map(&tr[i * stride]) = p.force[i] / p.mass[i];
      Vec3::Map(&rot[i * stride]) = p.torque[i] / p.inertia[i];
    }
    started_ = true;
  }

  // D[0] = x (or nothing for rotation), D[1] = v (omega), D[2..order] from the field.
  void predict(ParticleStore& p) const {
    auto tr = p.field(translation_slot_), rot = p.field(rotation_slot_);
    const std::size_t stride = 3 * static_cast<std::size_t>(order_ - 1);
    std::array<double, kMaxOrder + 1> taylor{};  // h^m / m!
    taylor[0] = 1.0;
    for (int m = 1; m <= order_; ++m) taylor[m] = taylor[m - 1] * dt_ / m;
    std::array<Vec3, kMaxOrder + 1> D;
    for (std::size_t i = 0; i < p.owned(); ++i) {
      if (p.is_fixed(static_cast<Index>(i))) {
        p.position[i] += dt_ * p.velocity[i];
        continue;
      }
      // Translation: k = 0 .. order, each from the unpredicted higher ones (ascending k).
      D[0] = p.position[i];
      D[1] = p.velocity[i];
      for (int m = 2; m <= order_; ++m) D[m] = Vec3::Map(&tr[i * stride + 3 * (m - 2)]);
      for (int k = 0; k < order_; ++k)
        for (int m = k + 1; m <= order_; ++m) D[k] += taylor[m - k] * D[m];
      p.position[i] = D[0];
      p.velocity[i] = D[1];
      for (int m = 2; m <= order_; ++m) Vec3::Map(&tr[i * stride + 3 * (m - 2)]) = D[m];
      // Rotation: k = 1 .. order.
      D[1] = p.angular_velocity[i];
      for (int m = 2; m <= order_; ++m) D[m] = Vec3::Map(&rot[i * stride + 3 * (m - 2)]);
      for (int k = 1; k < order_; ++k)
        for (int m = k + 1; m <= order_; ++m) D[k] += taylor[m - k] * D[m];
      p.angular_velocity[i] = D[1];
      for (int m = 2; m <= order_; ++m) Vec3::Map(&rot[i * stride + 3 * (m - 2)]) = D[m];
    }
  }

  void correct(ParticleStore& p) const {
    auto tr = p.field(translation_slot_), rot = p.field(rotation_slot_);
    const std::size_t stride = 3 * static_cast<std::size_t>(order_ - 1);
    const Coefficients& c = kCorrector[order_ - 3];
    // gain[k] = c_k (h^2/2) k!/h^k: what the acceleration error adds to D_k.
    std::array<double, kMaxOrder + 1> gain{};
    double factorial = 1.0, h_power = 1.0;
    for (int k = 0; k <= order_; ++k) {
      if (k > 0) {
        factorial *= k;
        h_power *= dt_;
      }
      gain[k] = c[k] * 0.5 * dt_ * dt_ * factorial / h_power;
    }
    for (std::size_t i = 0; i < p.owned(); ++i) {
      if (p.is_fixed(static_cast<Index>(i))) continue;
      double* t = &tr[i * stride];
      const Vec3 error = p.force[i] / p.mass[i] - Vec3::Map(t);
      p.position[i] += gain[0] * error;
      p.velocity[i] += gain[1] * error;
      for (int m = 2; m <= order_; ++m) Vec3::Map(t + 3 * (m - 2)) += gain[m] * error;
      double* r = &rot[i * stride];
      const Vec3 angular_error = p.torque[i] / p.inertia[i] - Vec3::Map(r);
      p.angular_velocity[i] += gain[1] * angular_error;
      for (int m = 2; m <= order_; ++m) Vec3::Map(r + 3 * (m - 2)) += gain[m] * angular_error;
    }
  }

  double dt_ = 0;
  int order_ = 0;
  bool started_ = false;
  int translation_slot_ = -1, rotation_slot_ = -1;
};

}  // namespace

void register_gear(Registry& r) { r.add<Gear>("gear", Kind::integrator); }

}  // namespace granframe::integrators
