// The stage runner: each stage's `set:` and actions, its end (a time, a step count, an event, a
// condition, a limit), and what runs between steps: guards, series, observer triggers, flushes,
// checkpoints and the progress line.
#include "run/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <memory>

namespace granframe {

void Simulation::after_step() {
  events_.clear_emitted();
  auto suggest = [this] { return suggested_dt(); };
  if (guards_.spec().contact_stability) guards_.check_contact_stability(*ctx_, suggest);
  if (ctx_->step % guards_.spec().check_every == 0) guards_.check(*ctx_, pipeline_, suggest);
  if (results_ && ctx_->step % scene_.output.series_every == 0) record_series();
  for (auto& s : observers_)
    if (s.trigger.after_step(ctx_->step, ctx_->time, ctx_->dt)) fire_observer(s);
  const auto now = std::chrono::steady_clock::now();
  const bool flush_due = (scene_.output.flush_every > 0 && ctx_->step % scene_.output.flush_every == 0) ||
                         std::chrono::duration<double>(now - last_flush_).count() > scene_.output.flush_every_s;
  if (results_ && flush_due) {
    results_->flush();
    last_flush_ = now;
  }
  if (results_ && std::chrono::duration<double>(now - last_checkpoint_).count() > scene_.output.checkpoint_every_s) {
    write_checkpoint(checkpoint_path());
    last_checkpoint_ = now;
  }
  if (options_.progress) progress();
}

namespace {
class RowSink final : public SeriesSink {
 public:
  std::vector<std::pair<std::string, double>> row;
  void put(const std::string& name, double v) override { row.emplace_back(name, v); }
};
}  // namespace

void Simulation::record_series() {
  RowSink sink;
  sink.put("time", ctx_->time);
  sink.put("step", static_cast<double>(ctx_->step));
  sink.put("kinetic_energy", kinetic_energy());
  const double n_active = static_cast<double>(pairs_.active_count());
  sink.put("n_contacts", n_active);
  sink.put("coordination", particles_.owned() ? 2.0 * n_active / particles_.owned() : 0.0);
  sink.put("n_wall_contacts", static_cast<double>(wall_contacts_.active_count()));
  for (auto& c : owned_) c->series(*ctx_, sink);
  results_->append_series(sink.row);
}

void Simulation::fire_observer(ObserverSlot& s) {
  if (!results_) return;
  const auto t0 = std::chrono::steady_clock::now();
  auto out = results_->observer_output(s.spec->name, ctx_->step);
  s.observer->observe(*ctx_, *out);
  const double seconds = seconds_since(t0);
  timers_.add(timer_of_[s.observer], seconds);
  observed_seconds_ += seconds;
}

void Simulation::fire_observers(const std::string& at) {
  for (auto& s : observers_)
    if (s.trigger.at(at)) fire_observer(s);
}

void Simulation::progress(bool final) {
  if (!progress_line_.due(final)) return;
  progress_line_.print(scene_.stages[stage_.index], scene_.stages.size(), stage_, *ctx_, particles_.owned(), kinetic_energy(),
                       pairs_.active_count(), final);
}

ComponentSpec* Simulation::spec_for(const ParamOverride& o) {
  if (o.section == "integrator") return &scene_.integrator;
  if (o.section == "liquid") return scene_.liquid ? &*scene_.liquid : nullptr;
  if (o.section == "interactions") return &scene_.interactions[o.index];
  if (o.section == "boundaries") return &scene_.boundaries[o.index];
  if (o.section == "observers") return &scene_.observers[o.index];
  return nullptr;
}

Component* Simulation::instance_for(const ParamOverride& o) {
  if (o.section == "integrator") return integrator_;
  if (o.section == "liquid") return liquid_;
  if (o.section == "interactions") return interactions_[o.index];
  if (o.section == "observers") return observers_[o.index].observer;
  if (o.section == "boundaries") return boundaries_[o.index];
  return nullptr;
}

// A stage's `set:` lasts for the stage: values are swapped in at its start and back at its end.
void Simulation::apply_overrides(const std::vector<ParamOverride>& set, bool restoring) {
  for (auto& o : set) {
    ComponentSpec* spec = spec_for(o);
    Component* c = instance_for(o);
    if (!spec || !c) continue;
    spec->params.set(o.param, o.value);
    c->configure(spec->params);
    const std::string value = spec->info->declaration.find(o.param)->value_text(o.value);
    if (restoring) log_->info("stage '{}' ends: {} back to {}", stage_.name, o.path, value);
    else log_->info("stage '{}': {} = {}", stage_.name, o.path, value);
  }
  // A stage may `set: {integrator.dt: ...}`: the clock and every law reading ctx.dt follow.
  ctx_->dt = integrator_->dt();
}

int Simulation::run_stage(std::size_t k) {
  StageSpec& st = scene_.stages[k];
  // A resumed stage keeps its start (from the checkpoint) and does not repeat its actions.
  const bool continuing = resumed_ && k == resume_stage_ && resume_stage_started_;
  stage_started_ = true;
  stage_.name = st.name;
  stage_.index = static_cast<int>(k);
  if (!continuing) {
    stage_.start_time = ctx_->time;
    stage_.start_step = ctx_->step;
  }
  // Remember what `set:` replaces so the stage's values last only for the stage.
  std::vector<ParamOverride> saved;
  for (auto& o : st.set) {
    ParamOverride back = o;
    back.value = spec_for(o)->params.value(o.param);
    saved.push_back(back);
  }
  apply_overrides(st.set);
  for (auto& act : continuing ? std::vector<std::string>{} : st.actions) {
    const std::string who = act.substr(0, act.rfind('.')), what = act.substr(act.rfind('.') + 1);
    Component* c = component(who);
    if (!c) throw UsageError("action '" + act + "': no component '" + who + "'");
    auto names = c->actions();
    if (std::find(names.begin(), names.end(), what) == names.end())
      throw UsageError(fmt::format("action '{}': {} has no action '{}' (it has: {})", act, c->type(), what,
                                   names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", "))));
    log_->info("stage '{}': action {}", st.name, act);
    c->action(what, *ctx_);
  }
  log_->info("stage '{}' begins at step {} (t = {:g} s)", st.name, ctx_->step, ctx_->time);
  events_.emit(Event{"stage_start", {{"stage", double(k)}}});
  Condition* cond = conditions_[k];
  // Shared with the handler, which outlives the stage (the bus keeps its handlers).
  auto event_seen = std::make_shared<bool>(false);
  if (!st.event.empty()) events_.subscribe(st.event, [event_seen](const Event&) { *event_seen = true; });
  const double tol = 1e-9 * ctx_->dt;
  int status = kExitOk;
  while (true) {
    const double t_stage = ctx_->time - stage_.start_time;
    const std::int64_t n_stage = ctx_->step - stage_.start_step;
    if (st.time > 0 && t_stage >= st.time - tol) break;
    if (st.steps > 0 && n_stage >= st.steps) break;
    if (*event_seen) break;
    if (cond && n_stage > 0 && cond->satisfied(*ctx_)) {
      log_->info("stage '{}': condition {} met at step {} (t = {:g} s)", st.name, cond->type(), ctx_->step, ctx_->time);
      break;
    }
    if ((st.max_time > 0 && t_stage >= st.max_time - tol) || (st.max_steps > 0 && n_stage >= st.max_steps)) {
      const std::string limit = st.max_time > 0 ? fmt::format("max_time = {:g} s", st.max_time) : fmt::format("max_steps = {}", st.max_steps);
      if (st.continue_at_limit) {
        // The scene accepts the state at the limit: note it where the results are read, and go on.
        log_->warn("stage '{}' reached its limit ({}) before its end condition was met; on_limit: continue, so the run goes on", st.name, limit);
        if (results_) results_->stage_limit_note(st.name, limit, ctx_->step, ctx_->time);
        break;
      }
      log_->error("stage '{}' reached its limit ({}) before its end condition was met", st.name, limit);
      status = kExitLimit;
      break;
    }
    if (interrupt_flag().load() || ctx_->step == options_.stop_at_step) {
      status = kExitInterrupted;
      break;
    }
    step();
  }
  if (status != kExitInterrupted) {
    fire_observers("stage_end");
    events_.emit(Event{"stage_end", {{"stage", double(k)}}});
  }
  // A checkpoint at every stage end (and on interruption): the place to resume or branch from.
  if (results_) {
    const StageInfo current = stage_;
    if (status == kExitOk && k + 1 < scene_.stages.size()) {
      // Resuming from here starts the next stage afresh, actions included.
      stage_ = StageInfo{scene_.stages[k + 1].name, static_cast<int>(k + 1), ctx_->time, ctx_->step};
      stage_started_ = false;
    }
    write_checkpoint(checkpoint_path());
    stage_ = current;
    stage_started_ = true;
  }
  apply_overrides(saved, true);
  return status;
}

int Simulation::run_stages() {
  if (!built_) build();
  last_flush_ = last_checkpoint_ = std::chrono::steady_clock::now();
  progress_line_.start(ctx_->step);
  guards_.reset_energy(kinetic_energy());
  if (!resumed_) fire_observers("start");
  int status = kExitOk;
  for (std::size_t k = resume_stage_; k < scene_.stages.size() && status == kExitOk; ++k) status = run_stage(k);
  if (status == kExitOk) fire_observers("end");
  if (options_.progress) progress(true);
  return status;
}

}  // namespace granframe
