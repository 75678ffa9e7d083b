// The simulation's construction and its run: components made in scene order, particles
// generated (or restored), the set-up's first force evaluation, the results file, and the
// compiled schedule that `check` prints. The step is in step/, the stages in run/stages.cpp.
#include "run/simulation.hpp"

#include <granframe/lightest_pair.hpp>
#include <granframe/simd.hpp>
#include <granframe/version.hpp>

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace granframe {

void register_builtin_components(Registry&) {}

std::atomic<int>& Simulation::interrupt_flag() {
  static std::atomic<int> flag{0};
  return flag;
}

// ---------------------------------------------------------------------------------------
Simulation::Simulation(Scene scene, Registry& registry, RunOptions options, std::shared_ptr<spdlog::logger> log)
    : scene_(std::move(scene)), registry_(registry), options_(std::move(options)), log_(std::move(log)),
      rng_(scene_.seed), pipeline_(PairPipeline::Options{options_.thread_split, options_.prefetch}),
      guards_(scene_.guards, scene_.has_box, scene_.gravity.has_value()),
      progress_line_(scene_.output.progress_every_s * 5) {
  ctx_.reset(new Context{particles_, pairs_, wall_contacts_, domain_, events_, *log_, scene_.materials, rng_, stage_, 0.0, 0.0, 0, 1, {}, {}});
  ctx_->threads = options_.threads;
  omp_set_num_threads(options_.threads);  // one thread unless asked: results and timings stay comparable
  ctx_->scene_dir = std::filesystem::path(scene_.file).parent_path().string();
}

Simulation::~Simulation() = default;

void Simulation::make_component(const ComponentSpec& spec, std::unique_ptr<Component>& out) {
  out = spec.info->make();
  out->set_identity(spec.type, spec.name);
  out->configure(spec.params);
}

Component* Simulation::component(const std::string& name) {
  for (auto& [n, c] : named_) if (n == name) return c;
  for (auto& c : owned_) if (c->name() == name || c->type() == name) return c.get();
  return nullptr;
}

void Simulation::make_components() {
  // Components in scene order; within a phase they run in this order.
  auto take = [&](const ComponentSpec& spec) -> Component* {
    std::unique_ptr<Component> c;
    make_component(spec, c);
    owned_.push_back(std::move(c));
    return owned_.back().get();
  };
  domain_.periodic = scene_.periodic;
  if (scene_.has_box) domain_.box = scene_.box;
  for (auto& src : scene_.particles)
    if (src.generator) named_.push_back({src.generator->name, take(*src.generator)});
  for (auto& b : scene_.boundaries) {
    boundaries_.push_back(take(b));
    named_.push_back({b.name, boundaries_.back()});
  }
  if (scene_.gravity) {
    ComponentSpec g;
    g.info = registry_.find(kGravityType);
    g.type = g.name = kGravityType;
    g.params.set("acceleration", *scene_.gravity);
    named_.push_back({"gravity", take(g)});
  }
  integrator_ = dynamic_cast<Integrator*>(take(scene_.integrator));
  named_.push_back({"integrator", integrator_});
  for (auto& spec : scene_.interactions) {
    auto* law = dynamic_cast<Interaction*>(take(spec));
    law->acts_on_walls = spec.walls.value_or(law->default_walls());
    if (!spec.between.empty()) {
      const int nm = static_cast<int>(scene_.materials.size());
      law->n_materials = nm;
      law->material_filter.assign(nm * nm, 0);
      const int a = ctx_->material_index(spec.between[0]), b = ctx_->material_index(spec.between[1]);
      if (a < 0 || b < 0) throw UsageError(spec.path + ": between names an unknown material");
      law->material_filter[a * nm + b] = law->material_filter[b * nm + a] = 1;
    }
    interactions_.push_back(law);
    named_.push_back({spec.name, law});
  }
  if (scene_.liquid) {
    liquid_ = take(*scene_.liquid);
    named_.push_back({"liquid", liquid_});
  }
  for (auto& spec : scene_.observers) {
    auto* o = dynamic_cast<Observer*>(take(spec));
    observers_.push_back({o, &spec, TriggerState(spec.trigger)});
    named_.push_back({spec.name, o});
  }
  for (auto& st : scene_.stages) conditions_.push_back(st.condition ? dynamic_cast<Condition*>(take(*st.condition)) : nullptr);

  ctx_->dt = integrator_->dt();
  ctx_->integrator = integrator_;
  ctx_->interactions = std::span<Interaction* const>(interactions_.data(), interactions_.size());
  for (auto& c : owned_) {
    const PhaseMask m = c->phases();
    for (int p = 0; p < static_cast<int>(Phase::count); ++p)
      if (m & (PhaseMask(1) << p)) schedule_[p].push_back(c.get());
  }
  t_neighbour_ = timers_.slot("(kernel) neighbour check and rebuild");
  t_geometry_ = timers_.slot("(kernel) contact geometry");
  t_assembly_ = timers_.slot("(kernel) force assembly");
  t_events_ = timers_.slot("(kernel) contact events");
  t_reset_ = timers_.slot("(kernel) force and contact reset");
  t_output_ = timers_.slot("(kernel) series, checks, flushes, checkpoints, progress");
  // The laws of the contact model run in one pass: one row for them all.
  std::vector<std::string> composed;
  composed_.assign(interactions_.size(), 0);
  for (std::size_t k = 0; k < interactions_.size(); ++k)
    if (auto* law = dynamic_cast<ContactLaw*>(interactions_[k])) {
      composed_[k] = 1;
      composed_laws_.push_back(law);
      composed.push_back(law->type());
    }
  if (!composed.empty()) t_contact_laws_ = timers_.slot(fmt::format("(kernel) contact laws: {}", fmt::join(composed, " + ")));
  // The stack as the interaction phase runs it: consecutive laws of the contact model in one run.
  for (std::size_t k = 0; k < interactions_.size(); ++k) {
    if (!composed_[k]) {
      law_runs_.push_back({{}, interactions_[k]});
      continue;
    }
    if (law_runs_.empty() || law_runs_.back().classic) law_runs_.push_back({});
    law_runs_.back().laws.push_back(static_cast<ContactLaw*>(interactions_[k]));
  }
  for (auto& c : owned_)
    if (!dynamic_cast<ContactLaw*>(c.get()))
      timer_of_[c.get()] = timers_.slot(c->type() + (c->name() != c->type() ? " '" + c->name() + "'" : ""));
  for (auto& slot : observers_) slot.trigger.subscribe(events_);  // observers_ is complete: no slot moves
}

void Simulation::default_box() {
  if (scene_.has_box || particles_.size() == 0) return;
  Box b{particles_.position[0], particles_.position[0]};
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    b.lo = b.lo.cwiseMin(particles_.position[i] - Vec3::Constant(particles_.radius[i]));
    b.hi = b.hi.cwiseMax(particles_.position[i] + Vec3::Constant(particles_.radius[i]));
  }
  domain_.box = b;
}

void Simulation::build() {
  make_components();
  const bool resuming = !options_.resume.empty();
  if (resuming) load_checkpoint_particles(options_.resume);
  else generate_particles();
  default_box();
  // A resumed run keeps the checkpoint's order: it continues bit for bit.
  if (!resuming) sort_particles_spatially();
  for (auto& c : owned_) c->setup(*ctx_);
  if (resuming) load_checkpoint_state(options_.resume);
  if (scene_.skin < 0) {
    double rmin = std::numeric_limits<double>::infinity();
    for (double r : particles_.radius) rmin = std::min(rmin, r);
    neighbours_.set_skin(std::isfinite(rmin) ? 0.2 * rmin : 0.0);
  } else {
    neighbours_.set_skin(scene_.skin);
  }
  neighbour_phase(true);
  // The first integrate_first reads "the previous step's forces": give it those of the initial
  // state (a checkpoint restores its own). With F = 0 there, every scheme misses a kick and any
  // loaded start (gravity, initial overlaps, damping on initial velocities) is first order in
  // dt (docs/numerics.md, plugins/integrators/tests/test_integrators.cpp).
  if (!resuming) {
    ctx_->initial_forces = true;
    particles_.clear_forces();
    run_phase(Phase::pre_force);
    interaction_phase();
    run_phase(Phase::post_force);
    ctx_->initial_forces = false;
  }
  guards_.set_lightest_reduced_mass(lightest_pair(particles_).reduced_mass);
  guards_.reset_energy(kinetic_energy());
  // The timer table times the steps only (LAMMPS's loop time likewise excludes its set-up, which
  // computes the first forces): this first evaluation faults in every contact column and would
  // weigh far more than a step.
  for (double t : timers_.seconds) setup_seconds_ += t;
  timers_.reset();
  timed_from_step_ = ctx_->step;
  built_ = true;
}

// Particles in Morton (Z-curve) order of a grid one largest diameter wide, once before the
// first step: spatial neighbours become memory neighbours, so the pair loops find particle j
// in cache (docs/performance.md, "Spatial order and the neighbour list"). Only for large
// systems: small scenes keep the order in which their particles were listed, which tests and
// users index by.
void Simulation::sort_particles_spatially() {
  constexpr std::size_t kSortMinParticles = 4096;
  auto& p = particles_;
  const std::size_t n = p.size();
  if (n < kSortMinParticles || p.owned() != n) return;
  Vec3 lo = p.position[0], hi = lo;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    lo = lo.cwiseMin(p.position[i]);
    hi = hi.cwiseMax(p.position[i]);
    rmax = std::max(rmax, p.radius[i]);
  }
  if (!lo.allFinite() || !hi.allFinite() || !(rmax > 0)) return;
  constexpr int kBits = 21;  // 3 x 21 bits in one 64-bit code
  const double cell = std::max(2.0 * rmax, (hi - lo).maxCoeff() / double((1 << kBits) - 1));
  auto spread = [](std::uint64_t v) {  // bit k of v goes to bit 3k
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  std::vector<std::pair<std::uint64_t, Index>> code(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t m = 0;
    for (int a = 0; a < 3; ++a) m |= spread(static_cast<std::uint64_t>((p.position[i][a] - lo[a]) / cell)) << a;
    code[i] = {m, static_cast<Index>(i)};
  }
  std::sort(code.begin(), code.end());
  std::vector<Index> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = code[k].second;
  p.permute(order);
}

void Simulation::generate_particles() {
  std::size_t g = 0;
  for (auto& src : scene_.particles) {
    if (src.add) {
      const auto& a = *src.add;
      const int m = ctx_->material_index(a.material);
      particles_.add(a.position, a.radius, scene_.materials[m].density, m, a.velocity, a.angular_velocity,
                     a.fixed ? kFixed : 0);
    } else {
      // Generators are the first components made, in the order of the particle list.
      auto* gen = dynamic_cast<Generator*>(owned_[g++].get());
      gen->generate(*ctx_);
    }
  }
  if (particles_.size() == 0) throw UsageError(scene_.file + ": particles: the sources produced no particle");
}

std::string Simulation::output_dir() const {
  return options_.output_dir.empty() ? "out/" + scene_.name : options_.output_dir;
}

int Simulation::run() {
  if (!built_) build();
  check_timestep();
  // /meta names the scene as run, so that `granframe analyze` and readers need nothing else; a
  // resumed run continuing a file keeps the first run's.
  const auto write_meta = [&] {
    std::string plugins;
    for (auto& l : scene_.libraries_loaded) plugins += (plugins.empty() ? "" : ", ") + l;
    results_->set_meta({{"granframe_version", GRANFRAME_VERSION},
                        {"scene_yaml", scene_.text_as_run},
                        {"scene_file", scene_.file},
                        {"plugins", plugins},
                        {"command_line", options_.command_line},
                        {"resumed_from", options_.resume},
                        {"build", GRANFRAME_BUILD_FINGERPRINT},
                        {"vector_level", simd::name(simd::level())}},
                       {{"seed", static_cast<std::int64_t>(scene_.seed)}, {"threads", options_.threads},
                        {"n_particles", static_cast<std::int64_t>(particles_.owned())}});
  };
  if (options_.write_output && resumed_) {
    std::filesystem::create_directories(output_dir());
    open_results_for_resume();
    if (!results_->root().exists("meta")) write_meta();
  } else if (options_.write_output) {
    std::filesystem::create_directories(output_dir());
    results_ = std::make_unique<Results>(output_dir() + "/results.h5");
    write_meta();
    record_series();
  }
  // Readable from the first step on: a SIGKILL before the first scheduled flush leaves a file too.
  if (results_) results_->flush();
  int status = kExitOk;
  try {
    status = run_stages();
  } catch (const NumericalError& e) {
    if (options_.progress && progress_line_.on_terminal()) fmt::print(stderr, "\n");
    log_->error("the simulation was stopped: {}\n{}", e.what(), e.diagnosis);
    if (results_) {
      results_->diagnostics(e.what(), e.diagnosis, ctx_->step, ctx_->time);
      results_->close();
    }
    return kExitUnstable;
  }
  if (results_) {
    if (status == kExitLimit)
      results_->diagnostics("stage limit reached", "stage '" + stage_.name + "' reached its limit before its end condition", ctx_->step, ctx_->time);
    if (status == kExitInterrupted)
      results_->diagnostics("interrupted", "interrupted by a signal", ctx_->step, ctx_->time);
    h5::Group prof = results_->root().group("profile");
    prof.set_attr("report", timers_.report(ctx_->step - timed_from_step_, particles_.owned()));
    std::vector<double> secs = timers_.seconds;
    prof.write("seconds", std::span<const double>(secs), {secs.size()});
    std::string names;
    for (auto& n : timers_.names) names += n + "\n";
    prof.write_string("names", names);
    results_->close();
    log_->info("results written to {}/results.h5", output_dir());
  }
  const auto& ns = neighbours_.stats();
  log_->info("neighbour search: {} builds, {} candidate pairs ({:.2f} per particle), {} interacting pairs, {} wall contacts",
             ns.builds, pairs_.size(), 2.0 * pairs_.size() / std::max<std::size_t>(1, particles_.owned()),
             pairs_.active_count(), wall_contacts_.active_count());
  if (pipeline_.shares() > 1)  // what the threads exchange each step: a speed detail, for --verbose
    log_->debug("thread shares: {}, {} pair rows naming another share's sphere (force hand-overs), {} ghost spheres",
                pipeline_.shares(), pipeline_.handover_rows(), pipeline_.ghost_spheres());
  log_->info("{}", timers_.report(ctx_->step - timed_from_step_, particles_.owned()));
  log_->info("set-up (first force evaluation, not in the table): {:.3g} s", setup_seconds_);
  return status;
}

// ---------------------------------------------------------------------------------------
std::vector<TimestepBound> Simulation::timestep_bounds() const {
  std::vector<TimestepBound> out;
  for (auto& c : owned_) c->advise_timestep(*ctx_, out);
  return out;
}

void Simulation::check_timestep() const {
  const auto bounds = timestep_bounds();
  const TimestepBound* worst = nullptr;
  for (auto& b : bounds)
    if (b.stability && (!worst || b.dt_max < worst->dt_max)) worst = &b;
  if (!worst || ctx_->dt <= worst->dt_max) return;
  const std::string msg = fmt::format(
      "dt = {:g} s exceeds the stable bound {:.3g} s of {} ({}); use dt <= {:.3g} s or --force", ctx_->dt,
      worst->dt_max, worst->source, worst->what, worst->dt_max);
  if (options_.force) log_->warn("{} (continuing: --force)", msg);
  else throw UsageError(msg);
}

std::string Simulation::schedule_text() const {
  std::string s = fmt::format("scene '{}' ({} particles, dt = {:g} s, skin = {:g} m, range beyond contact = {:g} m)\n",
                              scene_.name, particles_.owned(), ctx_->dt, neighbours_.skin(), interaction_range());
  s += "libraries loaded: " + (scene_.libraries_loaded.empty() ? std::string("none") : fmt::format("{}", fmt::join(scene_.libraries_loaded, ", "))) + "\n";
  s += "step schedule:\n";
  int k = 1;
  for (int p = 0; p < static_cast<int>(Phase::count); ++p) {
    const Phase ph = static_cast<Phase>(p);
    std::vector<std::string> who;
    for (auto* c : schedule_[p]) who.push_back(c->type() + (c->name() != c->type() ? " '" + c->name() + "'" : ""));
    if (ph == Phase::neighbour) who.push_back("(kernel) displacement check, cell list rebuild, contact table merge");
    if (ph == Phase::pre_force) who.insert(who.begin(), "(kernel) clear forces");
    if (ph == Phase::interaction) {
      who.push_back("(kernel) contact geometry");
      for (std::size_t l = 0; l < interactions_.size(); ++l) {
        const Interaction* law = interactions_[l];
        const std::string pairs = composed_[l] ? "pairs in the contact model's pass" : "pairs";
        who.push_back(law->type() + " [" + pairs + (law->acts_on_walls ? ", walls]" : "]"));
      }
      who.push_back("(kernel) forces and torques to particles and walls");
    }
    if (ph == Phase::contact_events) who.insert(who.begin(), "(kernel) detect made/broken contacts");
    if (who.empty()) continue;  // a phase with no component costs nothing
    s += fmt::format("  {}. {}: {}\n", k++, to_string(ph), fmt::format("{}", fmt::join(who, "; ")));
  }
  s += fmt::format("  {}. observers: ", k);
  std::vector<std::string> obs;
  for (auto& o : observers_) {
    std::vector<std::string> when;
    const auto& t = o.spec->trigger;
    if (t.every) when.push_back(fmt::format("every {} steps", t.every));
    if (t.every_time > 0) when.push_back(fmt::format("every {:g} s", t.every_time));
    for (auto& a : t.at) when.push_back("at " + a);
    for (auto& e : t.on) when.push_back("on " + e);
    obs.push_back(fmt::format("{} ({})", o.spec->name, fmt::join(when, ", ")));
  }
  s += (obs.empty() ? std::string("none") : fmt::format("{}", fmt::join(obs, "; "))) + "\n";
  s += "stages:\n";
  for (auto& st : scene_.stages) {
    std::vector<std::string> ends;
    if (st.time > 0) ends.push_back(fmt::format("time {:g} s", st.time));
    if (st.steps > 0) ends.push_back(fmt::format("{} steps", st.steps));
    if (!st.event.empty()) ends.push_back("event " + st.event);
    if (st.condition) ends.push_back("condition " + st.condition->type);
    if (st.max_time > 0) ends.push_back(fmt::format("limit {:g} s", st.max_time));
    if (st.max_steps > 0) ends.push_back(fmt::format("limit {} steps", st.max_steps));
    s += fmt::format("  - {}: until {}", st.name, fmt::join(ends, ", "));
    for (auto& o : st.set) s += fmt::format("; set {}", o.path);
    for (auto& a : st.actions) s += "; action " + a;
    s += "\n";
  }
  s += "components and parameters (defaults filled in):\n";
  auto describe = [&](const ComponentSpec& c) {
    s += fmt::format("  {} {} ({}, plugin {})\n", c.path, c.name != c.type ? "'" + c.name + "'" : "", c.type, c.info->plugin);
    for (auto& spec : c.info->declaration.params()) {
      if (!c.params.has(spec.name)) continue;
      s += fmt::format("      {} = {} {}\n", spec.name, spec.value_text(c.params.value(spec.name)), spec.unit == "-" ? "" : spec.unit);
    }
  };
  for (auto& src : scene_.particles) if (src.generator) describe(*src.generator);
  describe(scene_.integrator);
  for (auto& c : scene_.interactions) describe(c);
  if (scene_.liquid) describe(*scene_.liquid);
  for (auto& c : scene_.boundaries) describe(c);
  for (auto& c : scene_.observers) describe(c);
  for (auto& st : scene_.stages) if (st.condition) describe(*st.condition);
  s += "time-step bounds:\n";
  auto bounds = timestep_bounds();
  if (bounds.empty()) s += "  none declared\n";
  for (auto& b : bounds)
    s += fmt::format("  {:.3g} s  {} — {} ({}){}\n", b.dt_max, b.source, b.what, b.stability ? "stability" : "accuracy",
                     b.stability && ctx_->dt > b.dt_max ? "  <-- dt exceeds it" : "");
  return s;
}

}  // namespace granframe
