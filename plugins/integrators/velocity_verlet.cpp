// Velocity Verlet (kick-drift-kick) for translation and rotation of spheres.
#include "integrators.hpp"

#include <granframe/simd.hpp>

namespace granframe::integrators {
namespace {

// Velocity-dependent forces (damping, viscous friction) are evaluated between the two half
// kicks. `half_step` hands them v(t + dt/2), as LAMMPS does; `predicted` hands them
// v(t) + dt·a(t), the explicit estimate of v(t + dt): physics.md notes the choice moves small
// restitution coefficients by ~20 %, so it is a parameter.
class VelocityVerlet final : public Integrator {
 public:
  static void declare(Declaration& d) {
    d.summary("Velocity Verlet: half kick, drift, forces, half kick; spheres rotate with I = 2/5 m R^2.")
        .reference("Allen & Tildesley, Computer Simulation of Liquids (1987), sec. 3.2");
    d.real("dt").unit("s").positive().doc("time step");
    d.choice("velocity_estimate", {"half_step", "predicted"})
        .def(std::string("half_step"))
        .doc("velocity seen by velocity-dependent forces: v(t+dt/2) or v(t)+dt*a(t)");
  }
  void configure(const Params& p) override {
    dt_ = p.real("dt");
    predicted_ = p.string("velocity_estimate") == "predicted";
  }
  double dt() const override { return dt_; }
  // tools/integrator_limits.py: predicted velocities feed a viscous force back 1.5-fold.
  double viscous_rate_limit() const override { return predicted_ ? 0.66 : 1.0; }
  double stable_omega_dt(double damping_ratio) const override {
    static constexpr DampedLimits kPredicted{2.0, 1.642, 1.358, 1.137, 0.966, 0.833, 0.728, 0.645, 0.577, 0.522, 0.475};
    return predicted_ ? damped_limit(kPredicted, damping_ratio) : Integrator::stable_omega_dt(damping_ratio);
  }
  // half_step: the damping law's own bound 2/omega0 (sqrt(1 + alpha^2) - alpha) is this scheme's
  // exact limit. predicted feeds back dt·a into the damping force and is less stable: at
  // alpha_n = 0.8 it diverges from omega0·dt = 0.57 on, not 0.96 (docs/numerics.md).
  void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const override {
    if (predicted_) advise_linear_contact(ctx, type(), "velocity Verlet with predicted velocities", 0.47, out);
  }
  PhaseMask phases() const override {
    return phase_bit(Phase::integrate_first) | phase_bit(Phase::integrate_second);
  }
  void run(Phase phase, Context& ctx) override {
    auto& p = ctx.particles;
    const std::size_t n = p.owned();
    const double h = 0.5 * dt_;
    if (!predicted_) {
      kick_drift(p, h, phase == Phase::integrate_first);
      return;
    }
    // Predicted velocities: each sphere is updated on its own, parallel above the kernel's
    // threshold, and the same numbers for any thread count.
    const std::ptrdiff_t count = static_cast<std::ptrdiff_t>(n);
    if (phase == Phase::integrate_first) {
      v_half_.resize(n);
      w_half_.resize(n);
#pragma omp parallel for schedule(static) if (count > 4096)
      for (std::ptrdiff_t k = 0; k < count; ++k) {
        const std::size_t i = static_cast<std::size_t>(k);
        if (!p.is_fixed(i)) {
          p.velocity[i] += (h / p.mass[i]) * p.force[i];
          p.angular_velocity[i] += (h / p.inertia[i]) * p.torque[i];
        }
        p.position[i] += dt_ * p.velocity[i];
        if (!p.is_fixed(i)) {
          v_half_[i] = p.velocity[i];
          w_half_[i] = p.angular_velocity[i];
          p.velocity[i] += (h / p.mass[i]) * p.force[i];
          p.angular_velocity[i] += (h / p.inertia[i]) * p.torque[i];
        }
      }
    } else {
#pragma omp parallel for schedule(static) if (count > 4096)
      for (std::ptrdiff_t k = 0; k < count; ++k) {
        const std::size_t i = static_cast<std::size_t>(k);
        if (p.is_fixed(i)) continue;
        p.velocity[i] = v_half_[i];
        p.angular_velocity[i] = w_half_[i];
        p.velocity[i] += (h / p.mass[i]) * p.force[i];
        p.angular_velocity[i] += (h / p.inertia[i]) * p.torque[i];
      }
    }
  }

 private:
  // The half-step scheme's kick (and drift): spheres in blocks (simd.hpp), so that the two
  // divisions per sphere run vectorised, which bound the per-sphere loop; a fixed sphere keeps
  // its velocities by a select, not a branch. The arithmetic is the per-sphere loop's.
  void kick_drift(ParticleStore& p, double h, bool drift) const {
    const double dt = dt_;
    double* __restrict x = reinterpret_cast<double*>(p.position.data());
    double* __restrict v = reinterpret_cast<double*>(p.velocity.data());
    double* __restrict w = reinterpret_cast<double*>(p.angular_velocity.data());
    const double* __restrict f = reinterpret_cast<const double*>(p.force.data());
    const double* __restrict q = reinterpret_cast<const double*>(p.torque.data());
    const double* __restrict mass = p.mass.data();
    const double* __restrict inertia = p.inertia.data();
    const std::uint8_t* __restrict flags = p.flags.data();
    const simd::Level level = simd::level();
    if (level == simd::Level::baseline) {
      // Without AVX2 the block's staging costs more than two-wide divisions save: per sphere.
      const std::ptrdiff_t count = static_cast<std::ptrdiff_t>(p.owned());
#pragma omp parallel for schedule(static) if (count > 4096)
      for (std::ptrdiff_t k = 0; k < count; ++k) {
        const std::size_t i = static_cast<std::size_t>(k);
        const bool free = !(flags[i] & kFixed);
        const double a = h / mass[i], alpha = h / inertia[i];
        for (int d = 0; d < 3; ++d) {
          const double vd = v[3 * i + d] + a * f[3 * i + d], wd = w[3 * i + d] + alpha * q[3 * i + d];
          v[3 * i + d] = free ? vd : v[3 * i + d];
          w[3 * i + d] = free ? wd : w[3 * i + d];
          if (drift) x[3 * i + d] += dt * v[3 * i + d];
        }
      }
      return;
    }
    simd::for_blocks(level, 0, p.owned(), 4096, [=](std::size_t b, std::size_t e) {
      constexpr std::size_t B = simd::kBlock;
      // Per sphere h/m and h/I, then the kick over the block's 3 (e - b) contiguous components,
      // each with its sphere's factor (repeated three times so that the loop is plain).
      double a[B], alpha[B], a3[3 * B], alpha3[3 * B], free3[3 * B];
      const std::size_t m = e - b;
      for (std::size_t k = 0; k < m; ++k) {
        a[k] = h / mass[b + k];
        alpha[k] = h / inertia[b + k];
      }
      for (std::size_t k = 0; k < m; ++k)
        for (int d = 0; d < 3; ++d) {
          a3[3 * k + d] = a[k];
          alpha3[3 * k + d] = alpha[k];
          free3[3 * k + d] = flags[b + k] & kFixed ? 0.0 : 1.0;
        }
      double* __restrict vb = v + 3 * b;
      double* __restrict wb = w + 3 * b;
      double* __restrict xb = x + 3 * b;
      const double* __restrict fb = f + 3 * b;
      const double* __restrict qb = q + 3 * b;
      for (std::size_t t = 0; t < 3 * m; ++t) {
        const double vt = vb[t] + a3[t] * fb[t], wt = wb[t] + alpha3[t] * qb[t];
        vb[t] = free3[t] != 0.0 ? vt : vb[t];
        wb[t] = free3[t] != 0.0 ? wt : wb[t];
      }
      if (drift)
        for (std::size_t t = 0; t < 3 * m; ++t) xb[t] += dt * vb[t];
    });
  }

  double dt_ = 0;
  bool predicted_ = false;
  std::vector<Vec3> v_half_, w_half_;  // kept between calls: no allocation per step
};

}  // namespace

void register_velocity_verlet(Registry& r) { r.add<VelocityVerlet>("velocity_verlet", Kind::integrator); }

}  // namespace granframe::integrators
