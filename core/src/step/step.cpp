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
  // a law writes and does not take whole (plan_force_columns).
  auto t0 = std::chrono::steady_clock::now();
  wall_contacts_.begin_step();
  timers_.add(t_reset_, seconds_since(t0));
  for (auto& w : domain_.walls) w.force.setZero();
  t0 = std::chrono::steady_clock::now();
  // A component may rebuild the table between neighbour builds (the liquid adds its bonds).
  if (!pipeline_.planned_for(pairs_)) pipeline_.plan(particles_, pairs_);
  absorb_laws();
  plan_force_columns();
  pipeline_.geometry(particles_, domain_, pairs_, clear_columns_);
  PairPipeline::wall_geometry(particles_, domain_, wall_contacts_);
  timers_.add(t_geometry_, seconds_since(t0));
  for (std::size_t k = 0; k < interactions_.size(); ++k) {
    Interaction* law = interactions_[k];
    t0 = std::chrono::steady_clock::now();
    ContactBatch b{pairs_, 0, pairs_.size(), false};
    if (!absorbed_[k]) law->compute(*ctx_, b);
    if (law->acts_on_walls && wall_contacts_.size() > 0) {
      ContactBatch bw{wall_contacts_, 0, wall_contacts_.size(), true};
      law->compute(*ctx_, bw);
    }
    timers_.add(timer_of_[law], seconds_since(t0));
  }
  t0 = std::chrono::steady_clock::now();
  pipeline_.scatter(particles_, pairs_, (zero_columns_ & Interaction::fn_cohesion_column) != 0, scatter_sets_forces_,
                    capture_events_);
  PairPipeline::scatter_walls(particles_, wall_contacts_, domain_);
  timers_.add(t_assembly_, seconds_since(t0));
}

// Which laws a later law computes in its own pass over the pair table this step
// (Interaction::absorb); asked every step, as a stage may change what the laws say.
void Simulation::absorb_laws() {
  const std::size_t n = interactions_.size();
  absorbs_.assign(n, 0);
  absorbed_.assign(n, 0);
  absorbs_logged_.resize(n, 0);
  for (std::size_t k = 1; k < n && k < 64; ++k) {
    const std::uint64_t mask = interactions_[k]->absorb(*ctx_, std::span<Interaction* const>(interactions_.data(), k)) &
                               ((std::uint64_t{1} << k) - 1);
    absorbs_[k] = mask;
    for (std::size_t e = 0; e < k; ++e)
      if (mask >> e & 1) absorbed_[e] = 1;
    if (mask == absorbs_logged_[k]) continue;
    absorbs_logged_[k] = mask;
    std::string who;
    for (std::size_t e = 0; e < k; ++e)
      if (mask >> e & 1) {
        if (!who.empty()) who += ", ";
        who += interactions_[e]->type();
      }
    // How the laws' passes are fused changes no force: a speed detail, for --verbose.
    if (mask) log_->debug("{} computes {} in its own pass over the pair table (the same forces; their rows of the timer table count only wall contacts)", interactions_[k]->type(), who);
    else log_->debug("{} no longer computes the laws before it in its own pass", interactions_[k]->type());
  }
  // A law absorbed by one that is itself absorbed would not run at all.
  for (std::size_t k = 0; k < n; ++k)
    if (absorbed_[k] && absorbs_[k]) throw std::logic_error(interactions_[k]->type() + " both absorbs earlier laws and is absorbed");
}

// Which of the pair table's force columns the geometry clears this step: those whose first
// writer among the laws that run (in stack order) does not take them whole
// (Interaction::take_force_columns), and, once after each rebuild, those that no law writes.
// Clearing is a pass of stores over 40 bytes a row; a law that sets every row anyway saves it.
void Simulation::plan_force_columns() {
  unsigned written = 0, clear = 0;
  for (std::size_t k = 0; k < interactions_.size(); ++k) {
    if (absorbed_[k]) continue;  // its absorber's force_columns() speaks for it
    Interaction* law = interactions_[k];
    const unsigned writes = law->force_columns() & Interaction::all_force_columns;
    const unsigned first = writes & ~written;
    const unsigned taken = first ? law->take_force_columns(*ctx_, first) & first : 0u;
    clear |= first & ~taken;
    written |= writes;
  }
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
