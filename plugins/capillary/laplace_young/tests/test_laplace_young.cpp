// The Laplace-Young solver (plugins/capillary/laplace_young/) against closed forms and its own
// invariants, and the shipped table against the solver at points that are not nodes.
#include <catch2/catch.hpp>

#include <capillary/laplace_young/solver.hpp>
#include <capillary/laplace_young/table.hpp>
#include <capillary/laplace_young/table_axes.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace ly = granframe::laplace_young;

TEST_CASE("Laplace-Young: the force is the same at both contact lines and at the neck, the volume is the target",
          "[laplace_young]") {
  struct Case {
    double r1, r2, theta, volume, gap_fraction;
  };
  // Equal and unequal spheres (either way round), both angles, contact, mid-range and near rupture.
  for (const Case c : {Case{1, 1, 0, 1e-3, 0}, Case{1, 1, 0.2, 1e-2, 0.5}, Case{0.7, 1.4, 0, 0.05, 0.9},
                       Case{1.4, 0.7, 0.1, 0.05, 0.3}, Case{0.5, 1, 0.25, 0.2, 0.98},
                       Case{1, 1, 0.698, 0.5, 0.95}, Case{0.6, 1.1, 0.698, 0.8, 0.6}}) {
    const ly::Pair pair{c.r1, c.r2, c.theta};
    const double gap = c.gap_fraction * ly::rupture_gap(pair, c.volume);
    const auto b = ly::solve(pair, gap, c.volume);
    REQUIRE(b);
    INFO("R1 " << c.r1 << " R2 " << c.r2 << " theta " << c.theta << " V " << c.volume << " D " << gap);
    // The invariant y cos(phi) - H y^2/2 is integrated to 1e-12 per step: agreement to 1e-9 of F.
    CHECK(std::abs(b->force_boundary2 - b->force_boundary1) <= 1e-9 * b->force_boundary1);
    // Every profile here has a neck but the last: large and at 40 degrees, it widens monotonically
    // from the smaller sphere to the larger (no point parallel to the axis, so no gorge).
    CHECK(b->has_gorge == (c.volume < 0.8));
    if (b->has_gorge) CHECK(std::abs(b->force_gorge - b->force_boundary1) <= 1e-9 * b->force_boundary1);
    CHECK(std::abs(b->volume - c.volume) <= 1e-9 * c.volume);
    CHECK(std::abs(b->gap - gap) <= 1e-9 * std::sqrt(c.r1 * c.r2));
    if (c.r1 == c.r2) CHECK(b->filling_angle2 == Approx(b->filling_angle1).epsilon(1e-7));  // symmetric bridge
  }
}

TEST_CASE("Laplace-Young: the contact force of equal spheres tends to 2 pi gamma R cos(theta) as V -> 0",
          "[laplace_young]") {
  // The deficit falls in proportion to the filling angle psi: bounded by a constant times psi
  // (0.45, above what the solver gives at both angles) and falling with the volume.
  for (double theta : {0.0, 0.2}) {
    double previous = 1;
    for (double volume : {1e-2, 1e-4, 1e-6}) {
      const ly::Bridge b = ly::solve_at_contact({1, 1, theta}, volume);
      const double deficit = 1 - b.force() / std::cos(theta);
      INFO("theta " << theta << " V/R^3 " << volume << " psi " << b.filling_angle1 << " deficit " << deficit);
      CHECK(deficit > 0);
      CHECK(deficit <= 0.45 * b.filling_angle1);
      CHECK(deficit < previous);
      previous = deficit;
    }
    CHECK(previous < 0.012);  // V/R^3 = 1e-6
  }
  // Unequal spheres: Derjaguin's 2 pi gamma R' cos(theta), R' = 2 R1 R2/(R1 + R2), in the same limit.
  const ly::Bridge b = ly::solve_at_contact({1, 2, 0.1}, 1e-6 * std::pow(2.0, 1.5));
  CHECK(b.force() / (4.0 / 3 * std::cos(0.1)) == Approx(1).margin(0.013));
}

TEST_CASE("Laplace-Young: the toroidal approximation becomes exact for small bridges", "[laplace_young]") {
  // Gorge force of the circular meridian with the solver's filling angle, equal spheres at contact:
  // the difference falls with the bridge, below 0.4 % at the smallest volume tested.
  double previous = 1;
  for (double volume : {1e-2, 1e-4, 1e-6}) {
    const ly::Bridge b = ly::solve_at_contact({1, 1, 0}, volume);
    const double error = std::abs(ly::toroidal_force(1, 0, b.filling_angle1, 0) / b.force() - 1);
    CHECK(error < previous);
    previous = error;
  }
  CHECK(previous < 0.004);
}

TEST_CASE("Laplace-Young: the rupture gap is the last gap with a bridge; its ratio to Lian's formula",
          "[laplace_young]") {
  for (double theta : {0.0, 0.35, 0.698})
    for (double ratio : {1.0, 2.0})
      for (double volume : {1e-3, 1e-1}) {
        const ly::Pair pair{1, ratio, theta};
        const double v = volume * std::pow(ratio, 1.5);
        const double end = ly::rupture_gap(pair, v);
        CHECK(ly::solve(pair, 0.999 * end, v));
        CHECK_FALSE(ly::solve(pair, 1.001 * end, v));
        const double lian = (1 + 0.5 * theta) * std::cbrt(v);
        WARN("rupture gap / Lian's (1 + theta/2) V^(1/3), r = " << ratio << ", theta = " << theta
                                                                << ", V/(R1 R2)^(3/2) = " << volume << ": " << end / lian);
        CHECK(end / lian > 0.85);  // a sanity band only: Lian's is a fit, not a bound
        CHECK(end / lian < 1.25);
      }
}

TEST_CASE("Laplace-Young table: the shipped nodes are the solver's", "[laplace_young][table]") {
  // A table out of date with the solver fails here: regenerate it with `granframe_laplace_young table`.
  namespace ax = ly::axes;
  const ly::Table& table = ly::Table::shipped();
  for (auto [i, j, k] : {std::array<int, 3>{0, 0, 0}, {3, 7, 3}, {8, 14, 5}}) {
    const double r = ax::size_ratio_at(i), lv = ax::log_volume.at(j), theta = ax::angle.at(k);
    const ly::Pair pair{1 / std::sqrt(r), std::sqrt(r), theta};
    const double volume = std::pow(10.0, lv), end = ly::rupture_gap(pair, volume);
    CHECK(table.rupture_at(r, lv, theta) == Approx(end / std::cbrt(volume)).epsilon(1e-9));
    const double xi = ax::gap.at(4), gap = end * std::pow(std::sin(0.5 * std::numbers::pi * xi), 2);
    CHECK(std::exp(table.force_at(r, lv, theta, xi)) == Approx(ly::solve(pair, gap, volume)->force()).epsilon(1e-8));
  }
}

TEST_CASE("Laplace-Young table: within 1 % of the solver between its nodes (the largest error reported)",
          "[laplace_young][table]") {
  // The paper's range at random (`granframe_laplace_young check 80` measures 880 points: docs/laws.md).
  const ly::TableError e = ly::compare_with_solver(8, 23);
  WARN("table against the solver at " << e.points << " points: largest force error " << e.force_largest << " (mean "
                                      << e.force_mean << "), rupture gap " << e.rupture_largest);
  CHECK(e.points == 88);
  CHECK(e.force_largest <= 0.01);
  CHECK(e.rupture_largest <= 0.01);
}

TEST_CASE("Laplace-Young table: outside its range it says so and gives no number", "[laplace_young][table]") {
  const ly::Table& table = ly::Table::shipped();
  CHECK_FALSE(table.outside(0.5e-3, 1e-3, 0.1, 1e-11));
  CHECK_FALSE(table.outside(0.5e-3, 0.5e-3, 0.698, 1e-10));  // the paper's range: V/R^3 = 0.8, 40 degrees
  CHECK(table.outside(0.5e-3, 1.5e-3, 0.1, 1e-11));   // size ratio 3
  CHECK(table.outside(0.5e-3, 0.5e-3, 0.1, 2.5e-10)); // V/R^3 = 2
  CHECK(table.outside(1e-3, 1e-3, 0.1, 1e-13));       // V/R^3 = 1e-4
  CHECK(table.outside(0.5e-3, 0.5e-3, 0.8, 1e-11));   // 0.8 rad
  CHECK_THROWS_AS(table.force(0.5e-3, 0.5e-3, 0.8, 1e-11, 0.0), std::out_of_range);
  CHECK_THROWS_AS(table.rupture_gap(0.5e-3, 1.5e-3, 0.1, 1e-11), std::out_of_range);
  // Past the rupture gap the force is exactly zero.
  const double end = table.rupture_gap(0.5e-3, 1e-3, 0.1, 1e-11);
  CHECK(table.force(0.5e-3, 1e-3, 0.1, 1e-11, 1.0001 * end) == 0.0);
  CHECK(table.force(0.5e-3, 1e-3, 0.1, 1e-11, 0.9999 * end) > 0.0);
}
