// The component model: what a plugin implements. A component is constructed by the registry,
// configured with validated parameters, set up once, then called by phase. Laws get batches
// of contacts; nothing is called once per contact through a virtual function.
#pragma once
#include <granframe/contacts.hpp>
#include <granframe/domain.hpp>
#include <granframe/events.hpp>
#include <granframe/params.hpp>
#include <granframe/particles.hpp>

#include <spdlog/logger.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace granframe {

namespace h5 {
class Group;
}

enum class Kind { integrator, interaction, boundary, liquid, observer, generator, condition };
const char* to_string(Kind k);

// The published order of one step (docs/step.md). Phases marked (kernel) are run by the
// kernel itself; the others call the components that declared them, in scene order.
enum class Phase : int {
  pre_step,          // boundary motion and servo control
  integrate_first,   // half kick and drift
  neighbour,         // (kernel) displacement check; rebuild and merge into the contact table
  pre_force,         // forces cleared (kernel), then components
  interaction,       // (kernel) geometry, every law over its contacts, forces to particles
  post_force,        // body forces, global damping
  integrate_second,  // second half kick
  contact_events,    // (kernel detects) made/broken contacts delivered; liquid consumes them
  post_step,         // after the step: stage conditions are evaluated after this
  count
};
const char* to_string(Phase p);
using PhaseMask = std::uint32_t;
constexpr PhaseMask phase_bit(Phase p) { return PhaseMask(1) << static_cast<int>(p); }

struct Material {
  std::string name;
  double density = 0.0;
};

struct StageInfo {
  std::string name;
  int index = 0;
  double start_time = 0.0;
  std::int64_t start_step = 0;
};

// A bound on the time step from one law (or wall), reported by advise_timestep().
struct TimestepBound {
  std::string source;  // component type and name, e.g. "elastic/linear"
  std::string what;    // e.g. "contact oscillation, 1.0 mm - 1.0 mm pair"
  double dt_max = 0.0; // the largest time step for which the update stays stable / resolved
  bool stability = true;  // true: exceeding it blows up; false: only accuracy suffers
};

// A numbered row for /series/: components add (name, value) pairs when the kernel asks.
class SeriesSink {
 public:
  virtual ~SeriesSink() = default;
  virtual void put(const std::string& name, double value) = 0;
};

// Where an observer writes: /observers/<observer name>/ (and <step>/ for repeated firings).
class ObserverOutput {
 public:
  virtual ~ObserverOutput() = default;
  virtual void write(const std::string& name, std::span<const double> data,
                     const std::vector<std::size_t>& dims, const std::string& unit,
                     const std::string& doc) = 0;
  virtual void write(const std::string& name, std::span<const std::int64_t> data,
                     const std::vector<std::size_t>& dims, const std::string& unit,
                     const std::string& doc) = 0;
  void write_scalar(const std::string& name, double v, const std::string& unit, const std::string& doc) {
    write(name, std::span<const double>(&v, 1), {}, unit, doc);
  }
  virtual void attribute(const std::string& name, double value) = 0;
  virtual void attribute(const std::string& name, const std::string& value) = 0;
  // The results file's root group, for observers that write elsewhere than their own group
  // (the snapshot observer); nullptr when there is no results file.
  virtual h5::Group* file_root() { return nullptr; }
};

// Everything a component may see. Who may change what: laws write only their contacts'
// force slots and state columns; only the integrator moves particles; only boundaries move
// walls; observers read.
struct Context {
  ParticleStore& particles;
  ContactTable& pairs;          // particle-particle contacts
  ContactTable& wall_contacts;  // particle-wall contacts (j = wall index)
  Domain& domain;
  EventBus& events;
  spdlog::logger& log;
  const std::vector<Material>& materials;
  std::mt19937_64& rng;
  const StageInfo& stage;
  double time = 0.0;
  double dt = 0.0;
  std::int64_t step = 0;
  int threads = 1;
  std::string scene_dir;  // folder of the scene file: relative paths in a scene start here
  // The scene's contact laws in stack order (a sub-law may look up the ones before it).
  std::span<class Interaction* const> interactions;
  // The scene's integrator: laws that limit themselves to what the scheme can integrate
  // (viscous friction) ask it how (Integrator::viscous_rate_limit).
  const class Integrator* integrator = nullptr;
  // True during the force evaluation at set-up, which gives the first step the forces of the
  // initial state: a law that keeps a history across steps (friction's relaxed update) leaves it.
  bool initial_forces = false;

  int material_index(const std::string& name) const {
    for (std::size_t m = 0; m < materials.size(); ++m)
      if (materials[m].name == name) return static_cast<int>(m);
    return -1;
  }
};

class Component {
 public:
  virtual ~Component() = default;
  // Called with validated parameters at construction, and again when a stage's `set:`
  // changes them: cache what you need here.
  virtual void configure(const Params& params) {}
  // Once, after every component exists and particles are generated, before the first step.
  virtual void setup(Context& ctx) {}
  // Phases this component runs in, and the call for each.
  virtual PhaseMask phases() const { return 0; }
  virtual void run(Phase phase, Context& ctx) {}
  // Named actions a stage may trigger (`actions: [liquid.distribute]`).
  virtual std::vector<std::string> actions() const { return {}; }
  virtual void action(const std::string& name, Context& ctx) {}
  // Values for /series/ and the progress line, sampled on the series schedule.
  virtual void series(Context& ctx, SeriesSink& sink) {}
  // Bounds on the time step this component imposes.
  virtual void advise_timestep(const Context& ctx, std::vector<TimestepBound>& out) const {}
  // Component state beyond parameters and particle/contact columns (e.g. a servo's
  // integral), for checkpoints: a flat list of numbers the component itself interprets.
  virtual std::vector<double> save_state() const { return {}; }
  virtual void load_state(std::span<const double> state) {}

  const std::string& name() const { return name_; }
  const std::string& type() const { return type_; }
  void set_identity(std::string type, std::string name) { type_ = std::move(type); name_ = std::move(name); }

 private:
  std::string type_, name_;
};

class Integrator : public Component {
 public:
  virtual double dt() const = 0;
  // Largest omega0·dt of a linear spring-dashpot contact (damping ratio alpha_n) this scheme
  // integrates without growth (spectral radius under 1.01 per step): the kernel's
  // contact-stability guard stops a run whose actual contacts go beyond it (docs/guards.md).
  // Default: half-step velocity Verlet's exact limit 2 (sqrt(1 + alpha^2) - alpha).
  virtual double stable_omega_dt(double damping_ratio) const {
    return 2.0 * (std::sqrt(1.0 + damping_ratio * damping_ratio) - damping_ratio);
  }
  // Largest rate·dt of a viscous force F = -m·rate·v for which the velocity the next force
  // evaluation sees decays without reversing (and fastest): 1 for half-step Verlet and
  // symplectic Euler, less for schemes that feed the force back through predicted velocities.
  // Viscous friction caps itself at it (tools/integrator_limits.py derives the values).
  virtual double viscous_rate_limit() const { return 1.0; }
};

// A contact law or sub-law. The kernel fills the geometry columns, then runs the laws in stack
// order on the particle-particle table and (those that act on walls) on the wall table: the laws
// of the contact model (ContactLaw, contact_model.hpp) composed into one pass, any other through
// compute().
class Interaction : public Component {
 public:
  // Largest distance beyond contact at which this law may act (capillary bridges). The
  // neighbour search covers it; it may grow during a run (the kernel rebuilds).
  virtual double range(const Context& ctx) const { return 0.0; }
  // The linear normal stiffness this law contributes (N/m), 0 if none: damping laws and
  // time-step advice read it from the laws before them in the stack.
  virtual double normal_stiffness() const { return 0.0; }
  // The fraction of critical damping this law adds to the normal contact (0 if none): the
  // contact-stability guard asks the integrator for its limit at this damping.
  virtual double normal_damping_ratio() const { return 0.0; }
  // Whether this law acts on particle-wall contacts by default (`walls:` overrides).
  virtual bool default_walls() const { return true; }
  // Liquid-bridge laws only: the gap (m) beyond which a bridge holding `volume` (m^3) between
  // spheres of radii ri, rj ruptures; negative for laws that hold no bridges. The liquid
  // component distributes its water with it (docs/laws.md); it must grow with `volume`.
  virtual double bridge_rupture_distance(double volume, double ri, double rj) const { return -1.0; }
  virtual void compute(Context& ctx, ContactBatch& batch) = 0;

  // The pair table's force columns, as bits of a mask.
  enum ForceColumn : unsigned { fn_contact_column = 1, fn_cohesion_column = 2, ft_column = 4, all_force_columns = 7 };
  // With the columns in ContactLaw::writes(): the law may hold pairs beyond overlap (acting).
  static constexpr unsigned acting_flag = 8;
  // Which force columns this law's compute() may write (a law outside the contact model,
  // contact_model.hpp, whose laws say it by ContactLaw::writes): the kernel clears those before
  // the laws; a column no law writes is cleared once after each rebuild and then left at 0.
  // Default: all of them, always safe.
  virtual unsigned force_columns() const { return all_force_columns; }

  // Set by the kernel from the common keys `between:` and `walls:`.
  bool acts_on_walls = true;
  // material_filter[mi * n_materials + mj] != 0 when the law applies to that pair; empty = all.
  std::vector<std::uint8_t> material_filter;
  int n_materials = 0;
  bool applies(const Context& ctx, const ContactBatch& b, std::size_t c) const {
    if (material_filter.empty()) return true;
    const int mi = ctx.particles.material[b.table.i[c]];
    if (b.walls) return material_filter[mi * n_materials + mi] != 0;
    const int mj = ctx.particles.material[b.table.j[c]];
    return material_filter[mi * n_materials + mj] != 0;
  }
};

// A particle source (`particles:` list item): adds particles to the store before setup.
class Generator : public Component {
 public:
  virtual void generate(Context& ctx) = 0;
};

class Observer : public Component {
 public:
  virtual void observe(Context& ctx, ObserverOutput& out) = 0;
};

// A stage-ending criterion (`until: {equilibrium: {...}}`), evaluated after each step.
class Condition : public Component {
 public:
  virtual bool satisfied(Context& ctx) = 0;
};

}  // namespace granframe
