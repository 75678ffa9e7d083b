// The template's test: reads the results of scenes/pair.yaml and checks, in every snapshot,
// the bridge force against the law and the gap against the exact motion it implies.
#include <granframe/hdf5.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <numbers>
#include <string>

namespace {

// The values of scenes/pair.yaml (change both together).
constexpr double kappa = 0.4;            // N/m
constexpr double rupture_factor = 1.0;   // -
constexpr double bridge_volume = 1e-12;  // m^3
constexpr double radius = 5e-4;          // m, both spheres
constexpr double density = 2700;         // kg/m^3
constexpr double initial_gap = 2e-5;     // m: centres 1.02 mm apart

int failures = 0;
void expect_close(const char* what, double step, double found, double expected, double tolerance) {
  const bool ok = std::abs(found - expected) <= tolerance;
  std::printf("%s step %.0f: %s %.9g, expected %.9g (tolerance %.2g)\n", ok ? "ok  " : "FAIL", step, what, found,
              expected, tolerance);
  if (!ok) ++failures;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: check_pair RESULTS.h5\n");
    return 2;
  }
  // Derivation, independent of the plugin's code. Two equal spheres of mass m, reduced mass
  // mu = m/2, joined by the bridge: F0 = kappa sqrt(R R) = kappa R, d = c V^(1/3). For
  // 0 <= gap < d the attraction is F0 (1 - gap/d), so gap'' = -F0 (1 - gap/d) / mu; with
  // u = d - gap, u'' = (F0 / (mu d)) u, from rest: gap(t) = d - (d - gap0) cosh(omega t),
  // omega^2 = F0 / (mu d). Here F0 = 2e-4 N, d = 100 um, omega = 1682 1/s: over 0.3 ms the
  // gap closes from 20 um to about 9.6 um, without contact.
  const double mass = density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  const double mu = mass / 2;
  const double f0 = kappa * radius;
  const double d = rupture_factor * std::cbrt(bridge_volume);
  const double omega = std::sqrt(f0 / (mu * d));
  try {
    granframe::h5::silence_library_errors();
    auto file = granframe::h5::File::open(argv[1], false);
    auto snapshots = file.root().open_group("snapshots");
    const auto steps = snapshots.children();
    if (steps.size() < 3) {
      std::printf("FAIL: %zu snapshots, expected at least 3\n", steps.size());
      return 1;
    }
    for (const auto& name : steps) {
      auto snapshot = snapshots.open_group(name);
      const double step = static_cast<double>(snapshot.attr_int64("step"));
      const double time = snapshot.attr_double("time");
      auto contacts = snapshot.open_group("contacts");
      const auto gap = contacts.read_double("gap");
      const auto cohesive = contacts.read_double("normal_force_cohesive");
      const auto volume = contacts.read_double("bridge_volume");
      if (gap.size() != 1 || volume[0] != bridge_volume) {
        std::printf("FAIL step %.0f: expected one bridge of %g m^3, found %zu contacts\n", step, bridge_volume,
                    gap.size());
        ++failures;
        continue;
      }
      // The law itself, to rounding: the force the plugin added for the gap the kernel measured.
      const double law = -f0 * (1.0 - gap[0] / d);
      expect_close("cohesive force (N)", step, cohesive[0], law, 1e-12 * f0);
      // The motion it causes: velocity Verlet at omega dt = 1.7e-4 is off by ~(omega dt)^2 of
      // the distance travelled, 3e-14 m measured here; 1e-10 m (1e-5 of the 10 um travelled)
      // leaves margin and still catches a force off by 0.01% (1e-9 m) or a wrong mass.
      const double exact_gap = d - (d - initial_gap) * std::cosh(omega * time);
      expect_close("gap (m)", step, gap[0], exact_gap, 1e-10);
    }
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", failures ? "FAILED" : "all checks passed");
  return failures ? 1 : 0;
}
