// The dimensionless Laplace-Young table (table_data.inc, written by `granframe_laplace_young
// table`) and its interpolation: force and rupture gap of a bridge without a solve.
#pragma once

#include <optional>
#include <string>

namespace granframe::laplace_young {

// Coordinates of the table: size ratio r = R_large/R_small (as rho = sqrt(log2 r), table_axes.hpp),
// v = V/(R1 R2)^(3/2) (on a log10 axis), contact angle theta, and the gap as xi with D = D_rupture sin^2(pi xi/2): nodes close
// together at contact, where the force falls fastest, and at rupture, where it ends with a
// square root in D (smooth in xi).
// Values: ln of F/(2 pi gamma sqrt(R1 R2)) at each node (smoother than the force itself, which
// falls nearly exponentially with the gap), and D_rupture/V^(1/3) at each (r, v, theta).
class Table {
 public:
  static const Table& shipped();

  // Why (r, v, theta) of this pair and volume is outside the table, or nullopt if inside.
  std::optional<std::string> outside(double radius1, double radius2, double contact_angle, double volume) const;
  // The rupture gap (m if the radii are in m). Inside the table only (throws std::out_of_range).
  double rupture_gap(double radius1, double radius2, double contact_angle, double volume) const;
  // The force over 2 pi gamma (a length, attractive positive) at this gap (<= 0: at contact),
  // 0 beyond the rupture gap. Inside the table only (throws std::out_of_range).
  double force(double radius1, double radius2, double contact_angle, double volume, double gap) const;

  // Cubic interpolation in every coordinate of the table, at the size ratio, log10 v, theta and xi
  // (force_at: the logarithm of the force).
  double force_at(double ratio, double log_volume, double contact_angle, double xi) const;
  double rupture_at(double ratio, double log_volume, double contact_angle) const;
  std::string range() const;
};

// The table against the solver at random points of the paper's range (pairs of 1-2 mm spheres,
// V = 1e-12 ... 1e-10 m^3, theta = 0 ... 40 degrees), none on the nodes: at each, contact and 10
// random gaps up to rupture. Relative errors.
struct TableError {
  int points = 0;
  double force_largest = 0, force_mean = 0, rupture_largest = 0;
};
TableError compare_with_solver(int cases, unsigned seed);

}  // namespace granframe::laplace_young
