// When a component fires (docs/interface.md): every N steps, every T simulated seconds, at named
// moments of the run (start, stage_end, end) or on an event. Observers own one today; any kind
// of component can, the trigger knows nothing of what it fires.
#pragma once
#include "scene/scene.hpp"

#include <granframe/events.hpp>

#include <algorithm>
#include <cstdint>
#include <string>

namespace granframe {

class TriggerState {
 public:
  explicit TriggerState(const Trigger& spec) : spec_(&spec), next_time_(spec.every_time) {}
  const Trigger& spec() const { return *spec_; }

  // Listens to the events the trigger names; the state must not move afterwards.
  void subscribe(EventBus& events) {
    for (auto& name : spec_->on) events.subscribe(name, [this](const Event&) { event_pending_ = true; });
  }
  // After a step: whether it fires at this step and time (an event since the last step, a step
  // count, a time reached within a round-off of dt); a time trigger then waits for its next time.
  bool after_step(std::int64_t step, double time, double dt) {
    bool fire = event_pending_;
    if (spec_->every > 0 && step % spec_->every == 0) fire = true;
    if (spec_->every_time > 0 && time >= next_time_ - 1e-9 * dt) {
      fire = true;
      while (next_time_ <= time + 1e-9 * dt) next_time_ += spec_->every_time;
    }
    event_pending_ = false;
    return fire;
  }
  // Whether it fires at the named moment of the run.
  bool at(const std::string& moment) const {
    return std::find(spec_->at.begin(), spec_->at.end(), moment) != spec_->at.end();
  }
  // The next simulated time it fires at by `every_time` (saved in checkpoints).
  double next_time() const { return next_time_; }
  void set_next_time(double t) { next_time_ = t; }

 private:
  const Trigger* spec_;
  double next_time_ = 0;
  bool event_pending_ = false;
};

}  // namespace granframe
