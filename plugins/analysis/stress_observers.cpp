// Observers of particle stresses: particle_stress, pressure_pdf, partial_pressure (paper Secs. 5-6).
#include "observers.hpp"

#include <algorithm>
#include <cmath>

namespace granframe::analysis {

namespace {
constexpr const char* kReference = "Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006) 359, Secs. 5-6, eq. (10)";

void write_stress_attributes(ObserverOutput& out, const StressField& sf, const StressSettings& s) {
  out.attribute("contact_point", to_string(s.contact_point));
  out.attribute("measurement_box", s.box ? "box" : s.box_source == BoxSource::walls ? "walls" : "particles");
  out.attribute("packing_fraction", sf.packing_fraction);
}
}  // namespace

// --- particle_stress ---------------------------------------------------------------------------
void ParticleStressObserver::declare(Declaration& d) {
  d.summary("Particle moment tensors M_i = sum_j f^ij (x) r^ij (f^ij the force on i, r^ij from i's centre to the "
            "contact point, walls included), stresses sigma_i = M_i / V_i with V_i = pi d_i^3 / (6 nu), pressures "
            "p_i = -tr(sigma_i)/3 (compression positive), and the mean stress sum_i M_i / V of the measurement box.")
      .reference(kReference);
  declare_stress_params(d);
}

void ParticleStressObserver::configure(const Params& p) { stress_ = stress_settings(p); }

void ParticleStressObserver::observe(Context& ctx, ObserverOutput& out) {
  const StressField sf = particle_stresses(ctx, stress_);
  const std::size_t n = sf.pressure.size();
  const auto& ids = ctx.particles.id;
  tag(out, ctx, "particle_stress");
  write_stress_attributes(out, sf, stress_);
  put(out, "id", std::vector<std::int64_t>(ids.begin(), ids.begin() + n), "-", "particle ids, in the order of the other arrays");
  put(out, "pressure", sf.pressure, "Pa", "particle pressure p_i = -tr(sigma_i)/3, compression positive");
  put(out, "stress", flatten(sf.stress), "Pa",
      "particle stress sigma_i = M_i / V_i, N x 3 x 3 [i][a][b] = sum_j f_a r_b / V_i; tension positive "
      "(continuum sign: compression has a negative trace)",
      {n, 3, 3});
  put(out, "moment", flatten(sf.moment), "N m", "internal moment tensor M_i = sum_j f^ij (x) r^ij, N x 3 x 3", {n, 3, 3});
  out.write_scalar("packing_fraction", sf.packing_fraction, "-",
                   "nu = sum of sphere volumes / volume of the measurement box");
  out.write_scalar("mean_pressure", sf.mean_pressure, "Pa",
                   "-tr(sum_i M_i / V)/3, the pressure of the packing, compression positive");
  put(out, "mean_stress", flatten(sf.mean_stress), "Pa", "sum_i M_i / V, 3 x 3, tension positive", {3, 3});
  out.write_scalar("mean_particle_pressure", sf.mean_particle_pressure, "Pa",
                   "(1/N) sum_i p_i, the paper's p_m = sum of the partial pressures");
  out.write_scalar("volume", sf.volume, "m^3", "volume V of the measurement box");
  put(out, "box", std::vector<double>{sf.box.lo[0], sf.box.lo[1], sf.box.lo[2], sf.box.hi[0], sf.box.hi[1], sf.box.hi[2]},
      "m", "measurement box [lo, hi]", {2, 3});
  put(out, "wall_normal_stress", std::vector<double>(sf.wall_normal_stress.data(), sf.wall_normal_stress.data() + 3), "Pa",
      "per axis: normal force the particles push the bounding walls with, over the box face, averaged over the "
      "walls of that axis; compression positive; NaN where no wall bounds the box; compare -mean_stress[a][a]");
}

// --- pressure_pdf ------------------------------------------------------------------------------
void PressurePdfObserver::declare(Declaration& d) {
  d.summary("Probability density of particle pressures p_i/p0, p0 = f0 / <d>^2 (<d> the number-mean diameter), "
            "normalised to 1 over both signs (exactly-zero pressures, e.g. particles without force, left out), "
            "with the exponential decay rate of each side.")
      .reference(kReference);
  declare_stress_params(d);
  declare_scale_params(d);
  d.real("bin_width").unit("p0").positive().def(0.1).doc("width of the pdf bins, in units of p0");
  declare_fit_params(d, "p0");
}

void PressurePdfObserver::configure(const Params& p) {
  stress_ = stress_settings(p);
  scale_ = scale_settings(p);
  fit_ = fit_settings(p);
  bin_width_ = p.real("bin_width");
}

void PressurePdfObserver::observe(Context& ctx, ObserverOutput& out) {
  const StressField sf = particle_stresses(ctx, stress_);
  const Scale sc = force_scale(ctx, scale_, bond_stats(ctx, {}).normal_forces);
  std::vector<double> x;
  std::int64_t n_zero = 0;
  for (double p : sf.pressure) {
    if (p == 0.0) ++n_zero;
    else x.push_back(p / sc.p0);
  }
  tag(out, ctx, "pressure_pdf");
  write_stress_attributes(out, sf, stress_);
  out.attribute("f0", sc.f0);
  out.attribute("f0_source", sc.source);
  out.attribute("p0", sc.p0);
  out.attribute("mean_diameter", sc.mean_diameter);
  write_signed_pdf(out, x, bin_width_, fit_, {"negative", "positive", "p0"});
  put_count(out, "n_zero", n_zero, "particles with exactly zero pressure, left out of the pdf");
  out.write_scalar("mean_particle_pressure", sf.mean_particle_pressure / sc.p0, "p0", "(1/N) sum_i p_i / p0");
}

// --- partial_pressure --------------------------------------------------------------------------
void PartialPressureObserver::declare(Declaration& d) {
  d.summary("Partial pressures p(k+, k-) = (1/N) sum of p_i over the particles with k+ compressive and k- tensile "
            "bonds (their sum is the mean particle pressure), and the mean numbers of compressive and tensile "
            "bonds per particle in bins of particle pressure, z+(p) and z-(p).")
      .reference(kReference);
  declare_bond_params(d);
  declare_stress_params(d);
  declare_scale_params(d);
  d.integer("kmax").min(0).def(std::int64_t(0)).doc(
      "smallest kmax of the table ((kmax+1) x (kmax+1)); grown to the largest k found, never truncated");
  d.real("zp_bin_width").unit("p0").positive().def(0.25).doc("width of the pressure bins of z+-(p), in units of p0");
}

void PartialPressureObserver::configure(const Params& p) {
  bonds_ = bond_settings(p);
  stress_ = stress_settings(p);
  scale_ = scale_settings(p);
  kmax_ = p.integer("kmax");
  zp_bin_width_ = p.real("zp_bin_width");
}

void PartialPressureObserver::observe(Context& ctx, ObserverOutput& out) {
  const BondStats b = bond_stats(ctx, bonds_);
  const StressField sf = particle_stresses(ctx, stress_);
  const Scale sc = force_scale(ctx, scale_, b.normal_forces);
  const std::size_t n = sf.pressure.size();
  const double inv_n = 1.0 / static_cast<double>(std::max<std::size_t>(n, 1));

  std::int64_t kmax = kmax_;
  for (std::size_t i = 0; i < n; ++i) kmax = std::max({kmax, b.k_plus[i], b.k_minus[i]});
  const std::size_t m = static_cast<std::size_t>(kmax + 1);
  std::vector<double> partial(m * m, 0.0);
  for (std::size_t i = 0; i < n; ++i) partial[b.k_plus[i] * m + b.k_minus[i]] += sf.pressure[i] * inv_n;

  // z+-(p): the same bins as a pdf of p/p0 (edge at 0); exactly-zero pressures left out.
  std::vector<double> x;
  std::vector<std::size_t> who;
  for (std::size_t i = 0; i < n; ++i)
    if (sf.pressure[i] != 0.0) {
      x.push_back(sf.pressure[i] / sc.p0);
      who.push_back(i);
    }
  const Histogram h = signed_histogram(x, zp_bin_width_);
  std::vector<double> zp(h.counts.size(), 0.0), zm(h.counts.size(), 0.0), z(h.counts.size(), 0.0);
  for (std::size_t s = 0; s < x.size(); ++s) {
    if (!std::isfinite(x[s])) continue;  // left out of the histogram too (Histogram::non_finite)
    auto k = static_cast<std::int64_t>(std::floor(x[s] / h.width)) - h.first_bin;
    k = std::clamp<std::int64_t>(k, 0, static_cast<std::int64_t>(h.counts.size()) - 1);
    zp[k] += b.k_plus[who[s]];
    zm[k] += b.k_minus[who[s]];
  }
  for (std::size_t k = 0; k < h.counts.size(); ++k) {
    const double c = static_cast<double>(h.counts[k]);
    zp[k] = c > 0 ? zp[k] / c : std::numeric_limits<double>::quiet_NaN();
    zm[k] = c > 0 ? zm[k] / c : std::numeric_limits<double>::quiet_NaN();
    z[k] = zp[k] + zm[k];
  }

  tag(out, ctx, "partial_pressure");
  write_stress_attributes(out, sf, stress_);
  out.attribute("include_walls", bonds_.include_walls ? "true" : "false");
  out.attribute("zero_force", bonds_.zero_force);
  out.attribute("f0", sc.f0);
  out.attribute("f0_source", sc.source);
  out.attribute("p0", sc.p0);
  out.attribute("kmax", static_cast<double>(kmax));
  out.attribute("zp_bin_width", h.width);
  put(out, "p", partial, "Pa",
      "partial pressure p(k+, k-) = (1/N) sum of p_i over particles with k+ compressive and k- tensile bonds, "
      "index [k+][k-]; sums to the mean particle pressure",
      {m, m});
  out.write_scalar("mean_particle_pressure", sf.mean_particle_pressure, "Pa", "(1/N) sum_i p_i = sum of p(k+, k-)");
  put(out, "zp_bin_centers", h.centers, "p0", "centres of the pressure bins of z+-(p), in units of p0");
  put(out, "z_plus_of_p", zp, "-", "mean number of compressive bonds of the particles in each pressure bin (NaN: empty)");
  put(out, "z_minus_of_p", zm, "-", "mean number of tensile bonds of the particles in each pressure bin (NaN: empty)");
  put(out, "z_of_p", z, "-", "z_plus_of_p + z_minus_of_p");
  put(out, "n_of_p", h.counts, "-", "particles in each pressure bin");
}

}  // namespace granframe::analysis
