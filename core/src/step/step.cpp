// One step in the published phase order (docs/step.md): one call per phase, the kernel's own
// parts (neighbour search, pair pipeline, events) timed in their slots of the timer table.
#include "run/simulation.hpp"
#include "step/kinetic_energy.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace granframe {

double Simulation::interaction_range() const {
  double r = 0;
  for (auto* law : interactions_) r = std::max(r, law->range(*ctx_));
  return r;
}

void Simulation::neighbour_phase(bool force_rebuild) {
  const double range = interaction_range();
  range_ = range;
  if (!force_rebuild && !neighbours_.needs_rebuild(particles_, domain_, range)) return;
  // Wrap into the periodic box only here, so image shifts stay valid between builds.
  const Vec3 L = domain_.box.length();
  for (int a = 0; a < 3; ++a) {
    if (!domain_.periodic[a]) continue;
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      double& x = particles_.position[i][a];
      x -= L[a] * std::floor((x - domain_.box.lo[a]) / L[a]);
      if (x >= domain_.box.hi[a]) x -= L[a];
    }
  }
  neighbours_.build(particles_, domain_, range, candidates_, wall_candidates_);
  pairs_.rebuild(candidates_, particles_);
  wall_contacts_.rebuild(wall_candidates_, particles_);
  pipeline_.plan(particles_, pairs_);
}

void Simulation::interaction_phase() {
  // The pair table's force slots are cleared by the pipeline's geometry, in its pass, those that
  // a law adds to rather than the contact model's pass setting them (plan_force_columns).
  auto t0 = std::chrono::steady_clock::now();
  wall_contacts_.begin_step();
  timers_.add(t_reset_, seconds_since(t0));
  for (auto& w : domain_.walls) w.force.setZero();
  t0 = std::chrono::steady_clock::now();
  // A component may rebuild the table between neighbour builds (the liquid adds its bonds).
  if (!pipeline_.planned_for(pairs_)) pipeline_.plan(particles_, pairs_);
  plan_force_columns();
  pipeline_.geometry(particles_, domain_, pairs_, clear_columns_);
  PairPipeline::wall_geometry(particles_, domain_, wall_contacts_);
  timers_.add(t_geometry_, seconds_since(t0));
  t0 = std::chrono::steady_clock::now();
  for (ContactLaw* law : composed_laws_) law->prepare(*ctx_);
  for (const LawRun& run : law_runs_) {
    if (run.classic) {
      if (t_contact_laws_ >= 0) timers_.add(t_contact_laws_, seconds_since(t0));
      t0 = std::chrono::steady_clock::now();
      ContactBatch b{pairs_, 0, pairs_.size(), false};
      run.classic->compute(*ctx_, b);
      if (run.classic->acts_on_walls && wall_contacts_.size() > 0) {
        ContactBatch bw{wall_contacts_, 0, wall_contacts_.size(), true};
        run.classic->compute(*ctx_, bw);
      }
      timers_.add(timer_of_[run.classic], seconds_since(t0));
      t0 = std::chrono::steady_clock::now();
      continue;
    }
    run_contact_laws(*ctx_, pairs_, false, 0, pairs_.size(), run.laws, pass_sets_, run.writes);
    if (run.walls && wall_contacts_.size() > 0)
      run_contact_laws(*ctx_, wall_contacts_, true, 0, wall_contacts_.size(), run.laws, 0u, run.writes);
  }
  if (t_contact_laws_ >= 0) timers_.add(t_contact_laws_, seconds_since(t0));
  t0 = std::chrono::steady_clock::now();
  pipeline_.scatter(particles_, pairs_, (zero_columns_ & Interaction::fn_cohesion_column) != 0, scatter_sets_forces_,
                    capture_events_);
  PairPipeline::scatter_walls(particles_, wall_contacts_, domain_);
  timers_.add(t_assembly_, seconds_since(t0));
}

// What each run of the stack writes this step (LawRun), and which of the pair table's force columns
// the geometry clears: with only laws of the contact model, none (their one pass sets every row of
// the columns they write); with other laws, every column some law writes. A column no law writes
// is cleared once after each rebuild and then left at 0. Asked every step: a stage may change
// what the laws write.
void Simulation::plan_force_columns() {
  unsigned written = 0;
  bool classic = false;
  for (LawRun& run : law_runs_) {
    if (run.classic) {
      run.writes = run.classic->force_columns() & Interaction::all_force_columns;
      run.walls = run.classic->acts_on_walls;
      classic = true;
    } else {
      run.writes = 0;
      run.walls = false;
      for (const ContactLaw* law : run.laws) {
        run.writes |= law->writes() & (Interaction::all_force_columns | Interaction::acting_flag);
        run.walls |= law->acts_on_walls;
      }
    }
    written |= run.writes & Interaction::all_force_columns;
  }
  unsigned clear = classic ? written : 0u;
  pass_sets_ = classic ? 0u : written;
  const unsigned unwritten = Interaction::all_force_columns & ~written;
  if (zero_generation_ != pairs_.generation()) zero_columns_ = 0;
  zero_columns_ &= unwritten;  // a column some law writes now no longer holds 0
  clear |= unwritten & ~zero_columns_;
  zero_columns_ |= unwritten;  // cleared by this step's geometry, or already
  zero_generation_ = pairs_.generation();
  clear_columns_ = clear;
}

void Simulation::run_phase(Phase phase) {
  for (auto* c : schedule_[static_cast<int>(phase)]) {
    const auto t0 = std::chrono::steady_clock::now();
    c->run(phase, *ctx_);
    timers_.add(timer_of_[c], seconds_since(t0));
  }
}

// One step, in the order published in docs/step.md.
void Simulation::step() {
  run_phase(Phase::pre_step);
  run_phase(Phase::integrate_first);
  auto t0 = std::chrono::steady_clock::now();
  neighbour_phase();
  timers_.add(t_neighbour_, seconds_since(t0));
  t0 = std::chrono::steady_clock::now();
  // With nothing in pre_force, the scatter is the first to write the spheres' forces: it sets
  // them instead of adding to cleared ones (PairPipeline::scatter).
  // Both flags hold for this step's interaction phase only, even if a law throws in it: an
  // interaction phase outside a step (the set-up's) clears the forces and leaves the events to
  // the table's own comparison.
  struct StepFlags {
    bool &capture, &set;
    ~StepFlags() { capture = set = false; }
  } step_flags{capture_events_, scatter_sets_forces_};
  scatter_sets_forces_ = schedule_[static_cast<int>(Phase::pre_force)].empty();
  if (!scatter_sets_forces_) particles_.clear_forces();
  timers_.add(t_reset_, seconds_since(t0));
  run_phase(Phase::pre_force);
  capture_events_ = true;
  interaction_phase();
  capture_events_ = scatter_sets_forces_ = false;
  run_phase(Phase::post_force);
  run_phase(Phase::integrate_second);
  t0 = std::chrono::steady_clock::now();
  pipeline_.detect_events(pairs_);
  wall_contacts_.detect_events();
  timers_.add(t_events_, seconds_since(t0));
  run_phase(Phase::contact_events);
  t0 = std::chrono::steady_clock::now();
  pipeline_.end_step(pairs_);
  wall_contacts_.end_step();
  timers_.add(t_events_, seconds_since(t0));
  run_phase(Phase::post_step);
  ctx_->time += ctx_->dt;
  ctx_->step += 1;
  t0 = std::chrono::steady_clock::now();
  const double observed_before = observed_seconds_;
  after_step();
  // The observers fired in it have their own slots (fire_observer).
  timers_.add(t_output_, seconds_since(t0) - (observed_seconds_ - observed_before));
}

double Simulation::kinetic_energy() const { return kinetic::total(particles_, kinetic_chunks_); }

// Half the tightest stability bound (a margin for the largest pair) or the tightest accuracy
// bound, whichever is smaller.
double Simulation::suggested_dt() const {
  double bound = std::numeric_limits<double>::infinity();
  for (auto& b : timestep_bounds()) bound = std::min(bound, b.stability ? 0.5 * b.dt_max : b.dt_max);
  return std::isfinite(bound) ? bound : 0.5 * ctx_->dt;
}

}  // namespace granframe
