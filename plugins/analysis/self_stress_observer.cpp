// Observer self_stress: the load / self-stress split of the contact forces and the paper's
// statistics of each part (docs/analysis.md, `self_stress`).
#include "observers.hpp"

#include <algorithm>
#include <cmath>

namespace granframe::analysis {

namespace {
constexpr const char* kReference =
    "Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006) 359, Sec. 7 (the open question); states of "
    "self-stress as the null space of the equilibrium matrix: Pellegrino, Int. J. Solids Struct. 30 (1993) 3025";

// A part's pdf as bin_centers / density / counts under `prefix`_ (bins with an edge at 0).
void put_pdf(ObserverOutput& out, const std::string& prefix, const std::vector<double>& scaled, double width,
             const std::string& scale, const std::string& what) {
  const Histogram h = signed_histogram(scaled, width);
  put(out, prefix + "_bin_centers", h.centers, scale, "bin centres of the pdf of " + what + ", in units of " + scale);
  put(out, prefix + "_density", h.density, "1/" + scale,
      "probability density of " + what + " per unit of " + scale + "; integrates to 1");
  put(out, prefix + "_counts", h.counts, "-", "samples in each bin of the pdf of " + what);
}

double norm_share(double part, double whole) { return whole > 0 ? std::sqrt(part / whole) : 0.0; }
}  // namespace

void SelfStressObserver::declare(Declaration& d) {
  d.summary("Splits the particle-particle contact forces f (force on i from j) into f_load, the solution of "
            "B f_load = B f (B: every particle's force and torque balance) of least norm sum f W^-1 f, and the "
            "self-equilibrated f_self = f - f_load (B f_self = 0). With uniform weights (uniform kn, the paper's "
            "case) f_load is the plain minimum-norm solution and the two parts are orthogonal. Writes both parts per "
            "contact, each part's particle pressures, self_share = |f_self| / |f|, the solver's residual, and the "
            "pdfs of fn and of the pressures, z+- and the partial pressures p(k+, k-) of each part.")
      .reference(kReference);
  d.choice("weight", {"uniform", "reduced_radius"}).def(std::string("uniform")).doc(
      "contact stiffness the norm weighs by (sum fn^2/kn + |ft|^2/kt, the complementary energy of linear springs): "
      "uniform kn (the paper's linear law) or kn proportional to the reduced radius Ri Rj / (Ri + Rj)");
  d.real("tangential_weight").unit("-").positive().def(1.0).doc(
      "kt / kn of the norm: the weight of the tangential force components relative to the normal one");
  d.real("gap_weight").unit("-").positive().def(1.0).doc(
      "factor on the weight of a contact across a gap (a capillary bridge without overlap, which has no spring): "
      "below 1 the load part avoids the bridges");
  d.real("tolerance").unit("-").positive().max(1e-2).def(1e-10).doc(
      "conjugate gradients stop when |B W B^T lambda - B f| <= tolerance |B f|");
  d.integer("max_iterations").min(0).def(std::int64_t(0)).doc(
      "most conjugate-gradient iterations (0: ten times the number of equations)");
  declare_stress_params(d);
  declare_scale_params(d);
  d.real("zero_force").unit("N").non_negative().def(0.0).doc(
      "a part whose |fn| <= zero_force counts neither compressive nor tensile in the z+- of its network; the "
      "classes (k+, k-) of the partial pressures are those of the snapshot's forces, with the same threshold");
  d.real("bin_width").unit("f0").positive().def(0.1).doc("width of the bins of the fn pdfs of each part, in f0");
  d.real("pressure_bin_width").unit("p0").positive().def(0.1).doc(
      "width of the bins of the particle-pressure pdfs of each part, in p0");
  d.integer("kmax").min(0).def(std::int64_t(0)).doc(
      "smallest kmax of the partial-pressure tables; grown to the largest k found, never truncated");
}

void SelfStressObserver::configure(const Params& p) {
  split_.weight = p.string("weight") == "reduced_radius" ? SplitWeight::reduced_radius : SplitWeight::uniform;
  split_.tangential_weight = p.real("tangential_weight");
  split_.gap_weight = p.real("gap_weight");
  split_.tolerance = p.real("tolerance");
  split_.max_iterations = p.integer("max_iterations");
  stress_ = stress_settings(p);
  scale_ = scale_settings(p);
  zero_force_ = p.real("zero_force");
  bin_width_ = p.real("bin_width");
  pressure_bin_width_ = p.real("pressure_bin_width");
  kmax_ = p.integer("kmax");
}

void SelfStressObserver::observe(Context& ctx, ObserverOutput& out) {
  const SelfStressSplit sp = split_self_stress(ctx, split_);
  if (!sp.converged)
    ctx.log.warn("self_stress: conjugate gradients stopped after {} iterations at residual {:.3g} (tolerance {:.3g})",
                 sp.iterations, sp.residual, split_.tolerance);
  const auto& p = ctx.particles;
  const auto& t = ctx.pairs;
  const std::size_t n = p.owned(), m = sp.rows.size();
  const BondStats bonds = bond_stats(ctx, {false, zero_force_});
  const Scale sc = force_scale(ctx, scale_, bonds.normal_forces);
  const StressField sf = particle_stresses(ctx, stress_);

  // Per contact: ids, both parts, their normal components (compression positive).
  std::vector<std::int64_t> ci(m), cj(m);
  std::vector<double> load(3 * m), self(3 * m), fn(m), fn_load(m), fn_self(m);
  double f2 = 0, s2 = 0, f2_sign[2] = {0, 0}, s2_sign[2] = {0, 0};  // [0] tensile, [1] compressive
  std::vector<Mat3> m_load(n, Mat3::Zero()), m_self(n, Mat3::Zero());
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t c = sp.rows[k];
    ci[k] = p.id[t.i[c]];
    cj[k] = p.id[t.j[c]];
    for (int a = 0; a < 3; ++a) {
      load[3 * k + a] = sp.load[k][a];
      self[3 * k + a] = sp.self[k][a];
    }
    fn[k] = t.normal_force(c);
    fn_load[k] = -sp.load[k].dot(t.normal[c]);
    fn_self[k] = -sp.self[k].dot(t.normal[c]);
    f2 += sp.force[k].squaredNorm();
    s2 += sp.self[k].squaredNorm();
    if (std::abs(fn[k]) > zero_force_) {
      f2_sign[fn[k] > 0] += sp.force[k].squaredNorm();
      s2_sign[fn[k] > 0] += sp.self[k].squaredNorm();
    }
    add_moment(m_load, t, c, sp.load[k], p, stress_.contact_point);
    add_moment(m_self, t, c, sp.self[k], p, stress_.contact_point);
  }
  // Wall forces are the load: all of them go to the load part's moments.
  const auto& wt = ctx.wall_contacts;
  for (std::size_t c = 0; c < wt.size(); ++c)
    if (wt.active[c]) add_moment(m_load, wt, c, -wt.normal_force(c) * wt.normal[c] + wt.ft[c], p, stress_.contact_point);

  std::vector<double> p_load(n, 0.0), p_self(n, 0.0), radius(p.radius.begin(), p.radius.begin() + n);
  Mat3 total_load = Mat3::Zero(), total_self = Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (sf.packing_fraction > 0) {
      const double vi = particle_volume(p.radius[i], sf.packing_fraction);
      p_load[i] = -m_load[i].trace() / (3 * vi);
      p_self[i] = -m_self[i].trace() / (3 * vi);
    }
    total_load += m_load[i];
    total_self += m_self[i];
  }

  tag(out, ctx, "self_stress");
  out.attribute("weight", split_.weight == SplitWeight::uniform ? "uniform" : "reduced_radius");
  out.attribute("tangential_weight", split_.tangential_weight);
  out.attribute("gap_weight", split_.gap_weight);
  out.attribute("tolerance", split_.tolerance);
  out.attribute("solver", "conjugate gradients on B W B^T (torques / length_scale), residual measured on B f_load");
  out.attribute("contact_point", to_string(stress_.contact_point));
  out.attribute("packing_fraction", sf.packing_fraction);
  out.attribute("f0", sc.f0);
  out.attribute("f0_source", sc.source);
  out.attribute("p0", sc.p0);
  out.attribute("zero_force", zero_force_);

  put(out, "i", ci, "-", "id of sphere i of each split contact (active particle-particle contacts)");
  put(out, "j", cj, "-", "id of sphere j of each split contact");
  put(out, "force_load", load, "N", "load part of the force on i from j, n x 3; force_load + force_self = the contact force",
      {m, 3});
  put(out, "force_self", self, "N", "self-equilibrated part of the force on i from j, n x 3 (B force_self = 0)", {m, 3});
  put(out, "normal_force", fn, "N", "the snapshot's normal force fn of each contact, compression positive");
  put(out, "normal_force_load", fn_load, "N", "normal component of force_load, compression positive");
  put(out, "normal_force_self", fn_self, "N", "normal component of force_self, compression positive");
  put(out, "id", std::vector<std::int64_t>(p.id.begin(), p.id.begin() + n), "-", "particle ids, order of the per-particle arrays");
  put(out, "radius", radius, "m", "particle radii");
  put(out, "pressure_load", p_load, "Pa",
      "particle pressure -tr(sigma_i)/3 of the load part and the wall forces, compression positive");
  put(out, "pressure_self", p_self, "Pa",
      "particle pressure -tr(sigma_i)/3 of the self part, compression positive; pressure_load + pressure_self = the "
      "particle_stress pressure");
  out.write_scalar("self_share", norm_share(s2, f2), "-", "|f_self| / |f|, 2-norms over all split contacts");
  out.write_scalar("self_share_tensile", norm_share(s2_sign[0], f2_sign[0]), "-",
                   "|f_self| / |f| over the contacts whose snapshot fn < -zero_force");
  out.write_scalar("self_share_compressive", norm_share(s2_sign[1], f2_sign[1]), "-",
                   "|f_self| / |f| over the contacts whose snapshot fn > zero_force");
  out.write_scalar("residual", sp.residual, "-", "|B f_load - B f| / |B f| after the solve (0 when B f = 0)");
  out.write_scalar("self_residual", sp.self_residual, "-",
                   "largest over particles of |net force and torque/l of f_self| / (mean |f| of a contact)");
  put_count(out, "iterations", sp.iterations, "conjugate-gradient iterations");
  put_count(out, "converged", sp.converged ? 1 : 0, "1 if the solver met the tolerance");
  put_count(out, "n_contacts", static_cast<std::int64_t>(m), "contacts split");
  put_count(out, "n_equations", sp.n_equations, "rows of B: 6 per particle with a split contact");
  put_count(out, "n_rattlers", sp.n_rattlers, "particles without a particle-particle contact (no rows)");
  out.write_scalar("length_scale", sp.length_scale, "m", "l, the mean radius torques are divided by in B");
  out.write_scalar("rhs_norm", sp.rhs_norm, "N", "|B f|: the net contact forces and torques / l the load part carries");
  out.write_scalar("external_norm", sp.external_norm, "N", "|F_ext|: the wall forces and torques / l on the same rows");
  out.write_scalar("unbalanced_norm", sp.unbalanced_norm, "N",
                   "|B f + F_ext|: net force not balanced by the walls (inertia, body forces), carried by f_load too");
  const double volume = sf.volume > 0 ? sf.volume : 1.0;
  out.write_scalar("mean_pressure_load", -total_load.trace() / (3 * volume), "Pa",
                   "-tr(sum_i M_load_i / V)/3: the load part's pressure (walls included)");
  out.write_scalar("mean_pressure_self", -total_self.trace() / (3 * volume), "Pa",
                   "-tr(sum_i M_self_i / V)/3 = sum V_i p_self_i / V: 0 without periodic axes");

  // pdfs of each part.
  std::vector<double> x_load(m), x_self(m), q_load(n), q_self(n);
  for (std::size_t k = 0; k < m; ++k) {
    x_load[k] = fn_load[k] / sc.f0;
    x_self[k] = fn_self[k] / sc.f0;
  }
  for (std::size_t i = 0; i < n; ++i) {
    q_load[i] = p_load[i] / sc.p0;
    q_self[i] = p_self[i] / sc.p0;
  }
  put_pdf(out, "fn_load", x_load, bin_width_, "f0", "normal_force_load / f0");
  put_pdf(out, "fn_self", x_self, bin_width_, "f0", "normal_force_self / f0");
  put_pdf(out, "pressure_load", q_load, pressure_bin_width_, "p0", "pressure_load / p0");
  put_pdf(out, "pressure_self", q_self, pressure_bin_width_, "p0", "pressure_self / p0");

  // z+- of each network: its contacts signed by that part's fn.
  const double inv_n = 1.0 / static_cast<double>(std::max<std::size_t>(n, 1));
  auto z_of = [&](const std::vector<double>& f, int sign) {
    double count = 0;
    for (double v : f) count += sign > 0 ? v > zero_force_ : v < -zero_force_;
    return 2 * count * inv_n;
  };
  out.write_scalar("z_plus_load", z_of(fn_load, 1), "-", "compressive bonds of the load network per particle");
  out.write_scalar("z_minus_load", z_of(fn_load, -1), "-", "tensile bonds of the load network per particle");
  out.write_scalar("z_plus_self", z_of(fn_self, 1), "-", "compressive bonds of the self network per particle");
  out.write_scalar("z_minus_self", z_of(fn_self, -1), "-", "tensile bonds of the self network per particle");

  // Partial pressures of each part over the snapshot's classes (k+, k-): they add up to p(k+, k-).
  std::int64_t kmax = kmax_;
  for (std::size_t i = 0; i < n; ++i) kmax = std::max({kmax, bonds.k_plus[i], bonds.k_minus[i]});
  const std::size_t mk = static_cast<std::size_t>(kmax + 1);
  std::vector<double> pp_load(mk * mk, 0.0), pp_self(mk * mk, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    pp_load[bonds.k_plus[i] * mk + bonds.k_minus[i]] += p_load[i] * inv_n;
    pp_self[bonds.k_plus[i] * mk + bonds.k_minus[i]] += p_self[i] * inv_n;
  }
  out.attribute("kmax", static_cast<double>(kmax));
  put(out, "partial_pressure_load", pp_load, "Pa",
      "(1/N) sum of pressure_load over the particles with k+ compressive and k- tensile bonds (the snapshot's "
      "signs), index [k+][k-]",
      {mk, mk});
  put(out, "partial_pressure_self", pp_self, "Pa",
      "(1/N) sum of pressure_self over the same classes; partial_pressure_load + partial_pressure_self = the "
      "partial_pressure observer's p",
      {mk, mk});
}

}  // namespace granframe::analysis
