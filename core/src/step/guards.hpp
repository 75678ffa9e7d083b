// Run-time guards (docs/guards.md): each throws NumericalError with a diagnosis naming the step,
// the particles and contact involved, the values, the likely cause and a time step.
#pragma once
#include "forces/pair_pipeline.hpp"
#include "scene/scene.hpp"

#include <granframe/component.hpp>

#include <functional>
#include <vector>

namespace granframe {

class Guards {
 public:
  // `has_box`: the scene gives a domain box (particles may leave it); `body_force`: a body force
  // acts, so a growing kinetic energy has a source.
  Guards(const GuardSpec& spec, bool has_box, bool body_force) : spec_(spec), has_box_(has_box), body_force_(body_force) {}

  const GuardSpec& spec() const { return spec_; }
  // The energy the growth check starts from (at the start of a run or a resumed run).
  void reset_energy(double kinetic_energy) { last_guard_kinetic_energy_ = peak_kinetic_energy_ = kinetic_energy; }
  // Of any possible pair (lightest_pair): below it no contact can exist.
  void set_lightest_reduced_mass(double m) { lightest_reduced_mass_ = m; }

  // Non-finite state, overlaps beyond the guard, particles out of the box, kinetic energy growing
  // without a source; every spec().check_every steps. Each thread scans the spheres and rows of
  // its share of `plan`. `suggested_dt` is asked only for a diagnosis.
  void check(const Context& ctx, const PairPipeline& plan, const std::function<double()>& suggested_dt);
  // A contact beyond the integrator's stability limit (every step when spec().contact_stability).
  void check_contact_stability(const Context& ctx, const std::function<double()>& suggested_dt) const;

 private:
  GuardSpec spec_;
  bool has_box_, body_force_;
  double last_guard_kinetic_energy_ = 0, peak_kinetic_energy_ = 0;
  double lightest_reduced_mass_ = 0;
  std::vector<double> chunks_;  // the kinetic energy's partial sums
};

}  // namespace granframe
