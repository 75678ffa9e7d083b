// The axisymmetric, zero-gravity pendular bridge between two spheres (Laplace-Young equation):
// shooting on the meridian profile from the contact line on sphere 1 to sphere 2, and the
// branch of bridges of one volume traced from contact to its stability limit (rupture).
// Plain C++; lengths in any unit (the results in the same unit), angles in radians.
#pragma once

#include <optional>
#include <vector>

namespace granframe::laplace_young {

// The two spheres and the wetting: radii (> 0) and the contact angle theta in [0, pi/2).
struct Pair {
  double radius1 = 1, radius2 = 1;
  double contact_angle = 0;
};

// One bridge. Forces are F/(2 pi gamma) (a length): multiply by 2 pi gamma for newtons,
// positive = attractive. The three evaluations are the same invariant of the profile,
// y cos(phi) - H y^2/2, at three places: their spread measures the numerical error.
struct Bridge {
  double gap = 0;              // D between the spheres' surfaces
  double volume = 0;           // liquid volume (profile's solid of revolution minus the two caps)
  double filling_angle1 = 0;   // psi1: half-angle of the wetted cap on sphere 1, from the line of centres
  double filling_angle2 = 0;   // psi2: the same on sphere 2
  double pressure = 0;         // H = (p_liquid - p_gas)/gamma (1/length), negative for suction
  double force_boundary1 = 0;  // at the contact line on sphere 1: R1 sin psi1 sin(psi1 + theta) - H (R1 sin psi1)^2/2
  double force_boundary2 = 0;  // at the contact line on sphere 2, from the psi2 the profile ends at
  double force_gorge = 0;      // at the neck (or bulge), where the profile is parallel to the axis
  bool has_gorge = false;      // false when the profile has no point parallel to the axis
  double gorge_radius = 0;     // y there (0 if none)
  double arc_length = 0;       // length of the meridian profile from sphere 1 to sphere 2
  double end_mismatch = 0;     // y - R2 cos(theta + phi) at the end: 0 for a bridge (to round-off)
  // The gorge value, or where the profile has no gorge the boundary one.
  double force() const { return has_gorge ? force_gorge : force_boundary1; }
};

// Integrates the profile that leaves sphere 1 (centre at the origin) at filling angle psi1 with
// pressure H, and ends where it meets sphere 2 at the contact angle: the position of sphere 2
// (hence the gap) and the volume are results. nullopt when the profile reaches the axis or
// curls before meeting a sphere 2 with a gap above -min(R1, R2)/2.
std::optional<Bridge> shoot(const Pair& pair, double psi1, double pressure);

// The bridge of volume V at gap D >= 0 on the branch that holds at contact, nullopt when D is
// beyond the rupture gap of V.
std::optional<Bridge> solve(const Pair& pair, double gap, double volume);

// The bridges of volume V at several gaps, from one trace of the branch (nullopt beyond rupture).
std::vector<std::optional<Bridge>> solve_at_gaps(const Pair& pair, double volume, const std::vector<double>& gaps);

// The bridge of volume V at contact (D = 0).
Bridge solve_at_contact(const Pair& pair, double volume);

// The branch of volume V from contact to its end, the rupture gap: the largest gap with a
// solution (the fold of the branch, where the stable bridge meets the unstable one) or, between
// equal spheres, an earlier branch point where asymmetric bridges split off the symmetric ones.
struct Branch {
  std::vector<Bridge> points;  // contact first, gaps increasing, the last at the end
  double rupture_gap = 0;
};
Branch trace(const Pair& pair, double volume);
double rupture_gap(const Pair& pair, double volume);

// The toroidal (circular meridian) approximation between equal spheres of radius R at gap D
// and filling angle psi (Fisher 1926; Lian, Thornton, Adams 1993): the force by the gorge
// method over 2 pi gamma. Exact in the limit of small bridges.
double toroidal_force(double radius, double gap, double psi, double contact_angle);

}  // namespace granframe::laplace_young
