// The timer table: wall time per component and kernel part over a run's steps.
#pragma once
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace granframe {

// Wall time per component and kernel part: printed at the end of a run and stored in
// /profile, so a user sees where the time goes.
struct TimerTable {
  std::vector<std::string> names;
  std::vector<double> seconds;
  std::vector<std::int64_t> calls;
  int slot(const std::string& name) {
    for (std::size_t k = 0; k < names.size(); ++k) if (names[k] == name) return static_cast<int>(k);
    names.push_back(name);
    seconds.push_back(0);
    calls.push_back(0);
    return static_cast<int>(names.size()) - 1;
  }
  void add(int k, double s) {
    seconds[k] += s;
    ++calls[k];
  }
  void reset() {
    std::fill(seconds.begin(), seconds.end(), 0.0);
    std::fill(calls.begin(), calls.end(), 0);
  }
  std::string report(std::int64_t steps, std::size_t particles) const;
};

// Seconds since t0 on the clock the timer table is filled from.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace granframe
