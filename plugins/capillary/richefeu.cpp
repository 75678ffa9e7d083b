// capillary/richefeu: the paper's bridge law (Richefeu, Radjai, El Youssoufi 2006, eqs. 4-7):
// f = -kappa R (overlap), -kappa R exp(-gap/lambda) up to the debonding gap, 0 beyond.
#include "bridge_law.hpp"
#include <granframe/simd_math.hpp>

#include <algorithm>
#include <cmath>

namespace granframe::capillary {

void Richefeu::declare(Declaration& d) {
  d.summary("Capillary bridge: f = -kappa R for gap < 0, -kappa R exp(-gap/lambda) for 0 <= gap <= "
            "delta_max, 0 beyond (the bridge ruptures); R = sqrt(Ri Rj), lambda = c r^(-1/2) sqrt(Vb/R'), "
            "R' = 2 Ri Rj/(Ri + Rj), r = max(Ri/Rj, Rj/Ri), delta_max = (1 + theta/2) Vb^(1/3). Acts on pairs "
            "whose bridge_volume > 0 (set by the liquid component).")
      .reference("Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006) 359, eqs. (4)-(7); debonding gap "
                 "after Lian, Thornton, Adams, J. Colloid Interface Sci. 161 (1993) 138");
  declare_common(d);
  d.real("lambda_c").unit("-").def(0.9).positive().doc("prefactor c of the decay length lambda (the paper fits 0.9)");
  d.real("debonding_factor").unit("-").def(1.0).positive().doc(
      "multiplies the debonding gap (1 + theta/2) Vb^(1/3); 1 is the paper's formula");
}

void Richefeu::configure(const Params& p) {
  BridgeLaw::configure(p);
  lambda_c_ = p.real("lambda_c");
  debonding_factor_ = p.real("debonding_factor");
}

BridgeShape Richefeu::shape_of(double volume, double ri, double rj) const {
  const double R = std::sqrt(ri * rj);                 // geometric mean, eq. (4)
  const double R_harmonic = 2.0 * ri * rj / (ri + rj);  // R' of eq. (7)
  const double ratio = ri > rj ? ri / rj : rj / ri;     // r >= 1
  // eq. (7) with h(r) = r^(-1/2): lambda = c sqrt(Vb / (R' r))
  const double lambda = lambda_c_ * std::sqrt(volume / (R_harmonic * ratio));
  return {kappa_ * R, 1.0 / lambda, rupture_bound(volume)};
}

double Richefeu::attraction(const BridgeShape& s, double gap) const {
  return s.force_at_contact * simd::exponential(-gap * s.decay);
}

// The listed rows' values staged contiguously, the exponentials over them (vectorised), scaled.
void Richefeu::attractions(const double* at_contact, const double* decay, const double* gap, const std::uint32_t* rows,
                           std::size_t n, double* out) const {
  alignas(64) double x[ContactRows::kRows], scale[ContactRows::kRows];
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t k = rows[q];
    x[q] = -gap[k] * decay[k];  // as attraction() rounds it
    scale[q] = at_contact[k];
  }
  simd::exponentials(x, out, n);
  for (std::size_t q = 0; q < n; ++q) out[q] = scale[q] * out[q];
}

// eq. (6): independent of the radii, so the bound is the gap itself.
double Richefeu::rupture_bound(double volume) const {
  return debonding_factor_ * (1.0 + 0.5 * contact_angle_) * std::cbrt(volume);
}

}  // namespace granframe::capillary
