// The progress line of a run: on a terminal one line that updates, else plain periodic lines
// (docs/interface.md). It names the stage, how far the stage is and, where the stage ends at a
// known time or step count (or has a limit), the time left.
#pragma once
#include "scene/scene.hpp"

#include <granframe/component.hpp>

#include <chrono>
#include <cstdint>
#include <string>

namespace granframe {

// How far a stage is, from its end condition: `fraction` of its `time:`/`steps:` end, or of its
// limit when it waits for a condition or an event (`bounded_by_limit`); negative when neither
// is known.
struct StageProgress {
  double fraction = -1;
  bool bounded_by_limit = false;
  // Steps left to the end (or to the limit); negative when unknown.
  double steps_left = -1;
};
StageProgress stage_progress(const StageSpec& stage, const StageInfo& info, std::int64_t step, double time, double dt);

class ProgressLine {
 public:
  // `every_s`: wall seconds between plain lines when stderr is not a terminal.
  explicit ProgressLine(double every_s);
  bool on_terminal() const { return tty_; }
  // From here (the run's first step) the rates and the elapsed time are counted.
  void start(std::int64_t step);
  // Whether a line is due now (always for the final one).
  bool due(bool final) const;
  // Prints the line; `kinetic_energy` and `contacts` of the current state.
  void print(const StageSpec& stage, std::size_t stage_count, const StageInfo& info, const Context& ctx,
             std::size_t particles, double kinetic_energy, std::size_t contacts, bool final);

 private:
  using Clock = std::chrono::steady_clock;
  bool tty_ = false;
  double period_s_;
  Clock::time_point start_, last_;
  std::int64_t last_step_ = 0;
};

}  // namespace granframe
