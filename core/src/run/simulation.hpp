// One simulation: builds components from a validated scene and runs the step loop by stages.
// The rooms it delegates to: the pair pipeline (forces/), the guards and timers (step/), the
// triggers and the progress line (run/), the results file (io/).
#pragma once
#include "forces/pair_pipeline.hpp"
#include "io/results.hpp"
#include "run/progress.hpp"
#include "run/trigger.hpp"
#include "scene/scene.hpp"
#include "step/guards.hpp"
#include "step/timers.hpp"

#include <granframe/contact_model.hpp>
#include <granframe/detail/neighbour.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <unordered_map>

namespace granframe {

struct RunOptions {
  std::string output_dir;     // empty: out/<scene name>
  int threads = 1;
  bool write_output = true;   // false for check / dry-run / tests that only step
  bool force = false;         // run past a stable time-step bound
  bool progress = true;
  std::string command_line;
  std::string resume;         // checkpoint file to continue from
  std::int64_t stop_at_step = -1;  // stop cleanly there, as if interrupted (tests, batch slots)
  // Tests and experiments: the inner boundaries of the threads' shares as fractions of the
  // spheres (one per boundary, ascending), used when the thread count matches; default equal.
  std::vector<double> thread_split;
  // Tests and experiments: whether the pair loops prefetch sphere j's data (1), do not (0), or
  // decide by the size of the per-sphere arrays against the L2 (-1, the default).
  int prefetch = -1;
};

// Exit statuses of docs/interface.md.
enum ExitStatus { kExitOk = 0, kExitOther = 1, kExitUsage = 2, kExitUnstable = 3, kExitLimit = 4, kExitInterrupted = 130 };

class Simulation {
 public:
  Simulation(Scene scene, Registry& registry, RunOptions options, std::shared_ptr<spdlog::logger> log);
  ~Simulation();

  // Constructs components, generates particles (or restores them from options.resume), sets
  // everything up. No file is written.
  void build();
  // For `granframe analyze`: builds components but takes particles, contacts (with their
  // forces) and walls from a saved snapshot; no step is run.
  void build_from_snapshot(h5::Group& snapshot);
  // The whole state (particles and fields, contacts with law state, walls, component states,
  // stage, RNG), written beside then renamed so a crash never leaves half a checkpoint.
  void write_checkpoint(const std::string& path);
  std::string checkpoint_path() const { return output_dir() + "/checkpoint.h5"; }
  // Runs the observers named (all when empty) on the current state, writing to `results`.
  void analyze(Results& results, const std::vector<std::string>& observers);
  // The compiled schedule and every parameter value (what `check` and --dry-run print).
  std::string schedule_text() const;
  std::vector<TimestepBound> timestep_bounds() const;
  // Refuses (UsageError) a dt above the smallest stability bound unless options.force.
  void check_timestep() const;

  // Runs every stage; returns an exit status. Writes results if options.write_output.
  int run();

  // One step of the published phase order (public for tests).
  void step();
  // Runs the stage loop only (no results file); used by tests.
  int run_stages();

  Context& context() { return *ctx_; }
  ParticleStore& particles() { return particles_; }
  ContactTable& pairs() { return pairs_; }
  // Whether interactions[k] is a law of the composed contact model (contact_model.hpp), which the
  // kernel runs in its one pass per table with the other such laws next to it in the stack.
  bool law_composed(std::size_t k) const { return k < interactions_.size() && composed_[k]; }
  // The pair table's force columns this step's geometry cleared (Interaction::ForceColumn bits).
  unsigned cleared_force_columns() const { return clear_columns_; }
  ContactTable& wall_contacts() { return wall_contacts_; }
  Domain& domain() { return domain_; }
  const Scene& scene() const { return scene_; }
  double kinetic_energy() const;
  const TimerTable& timers() const { return timers_; }
  std::string output_dir() const;
  Component* component(const std::string& name_or_type);

  static std::atomic<int>& interrupt_flag();

 private:
  struct ObserverSlot {
    Observer* observer;
    const ComponentSpec* spec;
    TriggerState trigger;
  };
  // Construction and set-up (simulation.cpp).
  void make_components();
  void default_box();
  void make_component(const ComponentSpec& spec, std::unique_ptr<Component>& out);
  void generate_particles();
  void sort_particles_spatially();
  // Checkpoints (io/checkpoint.cpp).
  void load_checkpoint_particles(const std::string& path);
  void load_checkpoint_state(const std::string& path);
  void open_results_for_resume();
  // The phases of a step (step/step.cpp).
  void run_phase(Phase p);
  void neighbour_phase(bool force_rebuild = false);
  void interaction_phase();
  void plan_force_columns();
  double interaction_range() const;
  double suggested_dt() const;
  // Between steps: guards, series, observers, flushes, checkpoints, progress (run/stages.cpp).
  void after_step();
  void record_series();
  void fire_observers(const std::string& at);
  void fire_observer(ObserverSlot& s);
  void progress(bool final = false);
  // Stages (run/stages.cpp).
  // `restoring`: the values a stage's `set:` replaced, put back at its end.
  void apply_overrides(const std::vector<ParamOverride>& set, bool restoring = false);
  ComponentSpec* spec_for(const ParamOverride& o);
  Component* instance_for(const ParamOverride& o);
  int run_stage(std::size_t k);

  Scene scene_;
  Registry& registry_;
  RunOptions options_;
  // The step the timer table starts from: the end of build(), whose first force evaluation (the
  // first touch of every contact column) is set-up, not a step; a resumed run times its own steps.
  std::int64_t timed_from_step_ = 0;
  double setup_seconds_ = 0;  // that evaluation's time
  double observed_seconds_ = 0;  // time in observers, each timed in its own slot
  std::shared_ptr<spdlog::logger> log_;

  ParticleStore particles_;
  ContactTable pairs_{false};
  ContactTable wall_contacts_{true};
  Domain domain_;
  EventBus events_;
  std::mt19937_64 rng_;
  StageInfo stage_;
  std::unique_ptr<Context> ctx_;
  NeighbourSearch neighbours_;
  std::vector<PairCandidate> candidates_, wall_candidates_;
  double range_ = 0;  // largest law range at this step
  PairPipeline pipeline_;
  Guards guards_;
  mutable std::vector<double> kinetic_chunks_;  // kinetic_energy()'s partial sums
  std::vector<std::unique_ptr<Component>> owned_;
  Integrator* integrator_ = nullptr;
  std::vector<Interaction*> interactions_;
  // The stack as the interaction phase runs it, made once at set-up: consecutive laws of the
  // contact model form one pass (`laws`); any other law runs alone through its compute(). What
  // each run writes and whether it acts on walls: this step's (plan_force_columns).
  struct LawRun {
    std::vector<ContactLaw*> laws;  // empty: `classic` alone
    Interaction* classic = nullptr;
    unsigned writes = 0;
    bool walls = false;  // some law of the run acts on walls
  };
  std::vector<LawRun> law_runs_;
  std::vector<ContactLaw*> composed_laws_;
  std::vector<std::uint8_t> composed_;  // per interactions_[k]: a law of the contact model
  // The pair table's force columns (Interaction::ForceColumn bits) the geometry clears this
  // step and those the contact model's pass sets from 0 (plan_force_columns); those known to
  // hold 0 since the clear after the table's generation `zero_generation_`, no law writing them.
  unsigned clear_columns_ = Interaction::all_force_columns, pass_sets_ = 0, zero_columns_ = 0;
  // In this step's interaction phase (not the set-up's): the scatter captures the pair table's
  // made and broken rows (`capture_events_`) and, with nothing in pre_force, sets the spheres'
  // forces instead of adding to cleared ones (`scatter_sets_forces_`).
  bool capture_events_ = false, scatter_sets_forces_ = false;
  std::uint64_t zero_generation_ = ~std::uint64_t{0};
  std::vector<Component*> boundaries_;
  Component* liquid_ = nullptr;
  std::vector<ObserverSlot> observers_;
  std::vector<Condition*> conditions_;  // one per stage (nullptr when none)
  std::vector<Component*> schedule_[static_cast<int>(Phase::count)];
  std::vector<std::pair<std::string, Component*>> named_;  // lookups by name and section

  std::unique_ptr<Results> results_;
  TimerTable timers_;
  std::unordered_map<const Component*, int> timer_of_;
  int t_contact_laws_ = -1;  // the contact model's passes (none without such laws)
  int t_neighbour_ = 0, t_geometry_ = 0, t_assembly_ = 0, t_events_ = 0, t_reset_ = 0, t_output_ = 0, t_integrity_ = 0;
  ProgressLine progress_line_;
  std::chrono::steady_clock::time_point last_flush_, last_checkpoint_;
  std::size_t resume_stage_ = 0;  // first stage to run (its actions already ran before the checkpoint)
  bool resumed_ = false;
  bool stage_started_ = false;         // the current stage's actions have run
  bool resume_stage_started_ = false;  // from the checkpoint
  bool built_ = false;
};

}  // namespace granframe
