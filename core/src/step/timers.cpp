// The timer table's report: the parts sorted by time, per step and in per cent of the total.
#include "step/timers.hpp"

#include <fmt/format.h>

namespace granframe {

std::string TimerTable::report(std::int64_t steps, std::size_t particles) const {
  double total = 0;
  for (double s : seconds) total += s;
  std::vector<std::size_t> order(names.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return seconds[a] > seconds[b]; });
  std::string r = fmt::format("time per part over {} steps ({:.3g} s measured, {:.3g} s per particle-step):\n", steps, total,
                              steps > 0 && particles > 0 ? total / (double(steps) * particles) : 0.0);
  for (auto k : order) {
    if (calls[k] == 0) continue;
    r += fmt::format("  {:>6.1f} %  {:>10.4f} s  {:>9.2f} us/step  {}\n", total > 0 ? 100 * seconds[k] / total : 0.0, seconds[k],
                     steps > 0 ? 1e6 * seconds[k] / steps : 0.0, names[k]);
  }
  return r;
}

}  // namespace granframe
