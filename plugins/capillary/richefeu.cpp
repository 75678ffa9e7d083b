// capillary/richefeu: the paper's bridge law (Richefeu, Radjai, El Youssoufi 2006, eqs. 4-7):
// f = -kappa R (overlap), -kappa R exp(-gap/lambda) up to the debonding gap, 0 beyond.
#include "bridge_law.hpp"
#include "exponential.hpp"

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

void Richefeu::compute(Context& ctx, ContactBatch& b) { compute_bridges(*this, ctx, b); }

BridgeShape Richefeu::shape_of(double volume, double ri, double rj) const {
  const double R = std::sqrt(ri * rj);                 // geometric mean, eq. (4)
  const double R_harmonic = 2.0 * ri * rj / (ri + rj);  // R' of eq. (7)
  const double ratio = ri > rj ? ri / rj : rj / ri;     // r >= 1
  // eq. (7) with h(r) = r^(-1/2): lambda = c sqrt(Vb / (R' r))
  const double lambda = lambda_c_ * std::sqrt(volume / (R_harmonic * ratio));
  return {kappa_ * R, 1.0 / lambda, rupture_bound(volume)};
}

double Richefeu::attraction(const BridgeShape& s, double gap) const {
  return s.force_at_contact * exponential(-gap * s.decay);
}

namespace {
#if GRANFRAME_SIMD_ROWS
// out[q] = scale[q] exp(x[q]) for q < n rounded down to eights; returns that count.
__attribute__((target("avx512f,avx512dq,avx512vl"))) std::size_t scaled_exponentials_avx512(
    const double* scale, const double* x, double* out, std::size_t n) {
  std::size_t q = 0;
  for (; q + 8 <= n; q += 8)
    _mm512_store_pd(out + q, _mm512_mul_pd(_mm512_load_pd(scale + q), exponential_avx512(_mm512_load_pd(x + q))));
  return q;
}
#endif
}  // namespace

void Richefeu::attractions(const double* at_contact, const double* decay, const double* gap, const std::uint32_t* open,
                           std::size_t n_open, std::size_t block, double* take, bool wide) const {
  // The open rows' values staged contiguously by plain loads (this function is compiled for the
  // baseline, so not into gathers, which this CPU microcodes), the exponentials eight at a time,
  // the results stored back row by row.
  constexpr std::size_t chunk = 256;
  alignas(64) double scale[chunk], x[chunk], out[chunk];
  for (std::size_t from = 0; from < n_open; from += chunk) {
    const std::size_t n = std::min(chunk, n_open - from);
    const std::uint32_t* rows = open + from;
    for (std::size_t q = 0; q < n; ++q) {
      const std::size_t c = block + rows[q];
      scale[q] = at_contact[c];
      x[q] = -gap[c] * decay[c];  // as attraction() rounds it
    }
    std::size_t q = 0;
#if GRANFRAME_SIMD_ROWS
    if (wide) q = scaled_exponentials_avx512(scale, x, out, n);
#else
    (void)wide;
#endif
    for (; q < n; ++q) out[q] = scale[q] * exponential(x[q]);
    for (q = 0; q < n; ++q) take[rows[q]] = out[q];
  }
}

// eq. (6): independent of the radii, so the bound is the gap itself.
double Richefeu::rupture_bound(double volume) const {
  return debonding_factor_ * (1.0 + 0.5 * contact_angle_) * std::cbrt(volume);
}

}  // namespace granframe::capillary
