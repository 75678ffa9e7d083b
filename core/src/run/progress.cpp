// The progress line: stage, its progress and time left, step, simulated time, rates, energy.
#include "run/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace granframe {

StageProgress stage_progress(const StageSpec& st, const StageInfo& info, std::int64_t step, double time, double dt) {
  const double t_stage = time - info.start_time, n_stage = double(step - info.start_step);
  StageProgress p;
  auto consider = [&](double fraction, double steps_left) {
    if (fraction > p.fraction) p.fraction = fraction, p.steps_left = steps_left;
  };
  // A stage that ends at a known time or step count ends at the nearer of the two.
  if (st.time > 0) consider(t_stage / st.time, (st.time - t_stage) / dt);
  if (st.steps > 0) consider(n_stage / double(st.steps), double(st.steps) - n_stage);
  // One that waits for a condition or an event ends at the latest at its limit.
  if (p.fraction < 0) {
    if (st.max_time > 0) consider(t_stage / st.max_time, (st.max_time - t_stage) / dt);
    if (st.max_steps > 0) consider(n_stage / double(st.max_steps), double(st.max_steps) - n_stage);
    p.bounded_by_limit = p.fraction >= 0;
  }
  if (p.fraction >= 0) {
    p.fraction = std::min(p.fraction, 1.0);
    p.steps_left = std::max(p.steps_left, 0.0);
  }
  return p;
}

ProgressLine::ProgressLine(double every_s) : tty_(isatty(fileno(stderr)) != 0), period_s_(tty_ ? 0.5 : every_s) {
  start(0);
}

void ProgressLine::start(std::int64_t step) {
  start_ = last_ = Clock::now();
  last_step_ = step;
}

bool ProgressLine::due(bool final) const {
  return final || std::chrono::duration<double>(Clock::now() - last_).count() >= period_s_;
}

void ProgressLine::print(const StageSpec& st, std::size_t stage_count, const StageInfo& info, const Context& ctx,
                         std::size_t particles, double kinetic_energy, std::size_t contacts, bool final) {
  const auto now = Clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = since > 0 ? double(ctx.step - last_step_) / since : 0;
  const StageProgress sp = stage_progress(st, info, ctx.step, ctx.time, ctx.dt);
  // "[compact 1/3, 45 %]" or, for a stage waiting for a condition, "[compact 1/3, 45 % of its limit]";
  // the run's final line, after its last stage ended, has neither a fraction nor a time left.
  std::string where = fmt::format("{} {}/{}", info.name, info.index + 1, stage_count);
  if (sp.fraction >= 0 && !final)
    where += fmt::format(", {:.0f} %{}", 100 * sp.fraction, sp.bounded_by_limit ? " of its limit" : "");
  std::string eta;
  if (rate > 0 && sp.steps_left >= 0 && !final)
    eta = fmt::format("  ETA {}{:.0f} s", sp.bounded_by_limit ? "<= " : "", sp.steps_left / rate);
  const std::string line =
      fmt::format("[{}] step {} t={:.4g} s  {:.0f} steps/s  {:.3g} particle-steps/s{}  Ek={:.3e} J  contacts={}  wall {:.0f} s",
                  where, ctx.step, ctx.time, rate, rate * double(particles), eta, kinetic_energy, contacts, elapsed);
  if (tty_) fmt::print(stderr, "\r\033[K{}{}", line, final ? "\n" : "");
  else fmt::print(stderr, "{}\n", line);
  std::fflush(stderr);
  last_ = now;
  last_step_ = ctx.step;
}

}  // namespace granframe
