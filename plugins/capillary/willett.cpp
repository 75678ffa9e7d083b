// capillary/willett: the closed-form bridge force of Willett et al. (2000), eq. (12), with the
// Derjaguin radius for unequal spheres, and their rupture gap, eq. (15).
#include "bridge_law.hpp"

#include <cmath>

namespace granframe::capillary {

void Willett::declare(Declaration& d) {
  d.summary("Capillary bridge after Willett et al.: f = -kappa R' for gap < 0, -kappa R' / (1 + 2.1 s + 10 s^2) "
            "with s = (gap/2) sqrt(R'/Vb) up to the rupture gap, 0 beyond; R' = 2 Ri Rj/(Ri + Rj) (Derjaguin). "
            "Rupture gap (1 + theta/2)(Vb^(1/3) + 0.1 Vb^(2/3)/R'). Acts on pairs whose bridge_volume > 0.")
      .reference("Willett, Adams, Johnson, Seville, Langmuir 16 (2000) 9396, eqs. (12) and (15)");
  declare_common(d);
  d.choice("rupture_gap", {"willett", "lian"})
      .def(std::string("willett"))
      .doc("rupture gap: willett = (1 + theta/2)(V^(1/3) + 0.1 V^(2/3)/R'); lian = (1 + theta/2) V^(1/3) "
           "(the one capillary/richefeu uses)");
}

void Willett::configure(const Params& p) {
  BridgeLaw::configure(p);
  willett_rupture_ = p.string("rupture_gap") == "willett";
}

BridgeShape Willett::shape_of(double volume, double ri, double rj) const {
  const double R = 2.0 * ri * rj / (ri + rj);
  const double v13 = std::cbrt(volume);
  // Willett's S is the half-separation: s = S sqrt(R/V) = (gap/2) sqrt(R/V) = gap * decay.
  const double decay = 0.5 * std::sqrt(R / volume);
  const double rupture = (1.0 + 0.5 * contact_angle_) * (willett_rupture_ ? v13 + 0.1 * v13 * v13 / R : v13);
  return {kappa_ * R, decay, rupture};
}

double Willett::attraction(const BridgeShape& s, double gap) const {
  const double x = gap * s.decay;
  return s.force_at_contact / (1.0 + 2.1 * x + 10.0 * x * x);
}

// The rupture gap falls with R', and R' is never below the smallest radius present.
double Willett::rupture_bound(double volume) const {
  const double v13 = std::cbrt(volume);
  return (1.0 + 0.5 * contact_angle_) * (willett_rupture_ ? v13 + 0.1 * v13 * v13 / smallest_radius_ : v13);
}

}  // namespace granframe::capillary
