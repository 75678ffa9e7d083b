// The pair with the smallest reduced mass present: the one that sets the time-step bounds (the
// contact laws' and integrators' advice, the kernel's contact-stability guard).
#pragma once
#include <granframe/particles.hpp>

#include <fmt/format.h>

#include <limits>
#include <string>

namespace granframe {

struct LightestPair {
  double reduced_mass = 0;
  std::string label;  // "1 mm - 1 mm pair" (diameters)
};

inline LightestPair lightest_pair(const ParticleStore& p) {
  // The two smallest masses give the smallest m_i m_j / (m_i + m_j).
  std::size_t a = 0, b = 0;
  double ma = std::numeric_limits<double>::infinity(), mb = ma;
  for (std::size_t i = 0; i < p.owned(); ++i) {
    if (p.mass[i] < ma) {
      mb = ma;
      b = a;
      ma = p.mass[i];
      a = i;
    } else if (p.mass[i] < mb) {
      mb = p.mass[i];
      b = i;
    }
  }
  LightestPair lp;
  if (p.owned() == 0) return lp;
  if (p.owned() == 1) {
    lp.reduced_mass = ma;  // against a wall
    lp.label = fmt::format("{:.3g} mm sphere - wall", 2e3 * p.radius[a]);
    return lp;
  }
  lp.reduced_mass = ma * mb / (ma + mb);
  lp.label = fmt::format("{:.3g} mm - {:.3g} mm pair", 2e3 * p.radius[a], 2e3 * p.radius[b]);
  return lp;
}

}  // namespace granframe
