// Shared computations of the analysis observers (docs/analysis.md gives the equations).
#include "analysis.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace granframe::analysis {

// --- parameters --------------------------------------------------------------------------------
void declare_bond_params(Declaration& d) {
  d.boolean("include_walls").def(false).doc(
      "count particle-wall bonds in k+, k-, z and the force statistics (the paper's z counts particle-particle "
      "bonds only)");
  d.real("zero_force").unit("N").non_negative().def(0.0).doc(
      "a bond with |fn| <= zero_force counts as a zero-force bond: left out of the sign statistics and counted "
      "in n_zero");
}

void declare_stress_params(Declaration& d) {
  d.choice("contact_point", {"midpoint", "radius_weighted"}).def(std::string("midpoint")).doc(
      "where r^ij ends: mid-gap / mid-overlap on the line of centres (the kernel's branch vectors), or the point "
      "dividing the centre distance in the ratio Ri:Rj (on the wall plane for a wall)");
  d.choice("measurement_box", {"walls", "particles"}).def(std::string("walls")).doc(
      "box in which the packing fraction nu and the mean stress are measured: walls = bounded by the axis-aligned "
      "walls, by the domain box where there is none; particles = the bounding box of the particle surfaces along "
      "non-periodic axes (for a free packing whose walls have moved away); spanning clusters touch its faces");
  d.box("box").unit("m").optional().doc(
      "measurement box given explicitly, {box: [[x,y,z],[x,y,z]]}: overrides measurement_box");
}

void declare_scale_params(Declaration& d) {
  d.real("f0").unit("N").optional().positive().doc(
      "force scale f0 (the paper's kappa*Rmax); give f0 or kappa; with neither, the mean compressive bond force "
      "is used and the attribute f0_source says so");
  d.real("kappa").unit("N/m").optional().positive().doc(
      "capillary prefactor kappa of the capillary law: f0 = kappa * Rmax, Rmax the largest particle radius");
  d.validate = [](const Params& p) {
    std::vector<std::string> e;
    if (p.has("f0") && p.has("kappa")) e.push_back("give f0 or kappa, not both (f0 = kappa * Rmax)");
    return e;
  };
}

void declare_fit_params(Declaration& d, const std::string& scale_name) {
  d.choice("fit", {"least_squares", "maximum_likelihood"}).def(std::string("least_squares")).doc(
      "exponential fit of each side: weighted least squares on ln(density) of the bins (weights = counts), or the "
      "maximum-likelihood rate of an exponential truncated at the largest observed value");
  d.integer("fit_min_count").min(1).def(std::int64_t(10)).doc(
      "least squares: bins holding fewer samples are left out of the fit");
  d.real("fit_from").unit(scale_name).non_negative().def(0.0).doc(
      "only values with |x| >= fit_from (in units of " + scale_name + ") enter the fit");
}

BondSettings bond_settings(const Params& p) { return {p.boolean("include_walls"), p.real("zero_force")}; }

StressSettings stress_settings(const Params& p) {
  StressSettings s;
  s.contact_point = p.string("contact_point") == "radius_weighted" ? ContactPoint::radius_weighted : ContactPoint::midpoint;
  s.box_source = p.string("measurement_box") == "particles" ? BoxSource::particles : BoxSource::walls;
  if (p.has("box")) s.box = Box{p.box("box")[0], p.box("box")[1]};
  return s;
}

ScaleSettings scale_settings(const Params& p) {
  ScaleSettings s;
  if (p.has("f0")) s.f0 = p.real("f0");
  if (p.has("kappa")) s.kappa = p.real("kappa");
  return s;
}

FitSettings fit_settings(const Params& p) {
  FitSettings s;
  s.method = p.string("fit") == "maximum_likelihood" ? FitMethod::maximum_likelihood : FitMethod::least_squares;
  s.min_count = p.integer("fit_min_count");
  s.from = p.real("fit_from");
  return s;
}

const char* to_string(ContactPoint c) { return c == ContactPoint::midpoint ? "midpoint" : "radius_weighted"; }

// --- bonds -------------------------------------------------------------------------------------
BondStats bond_stats(const Context& ctx, const BondSettings& s) {
  const auto& p = ctx.particles;
  const std::size_t n = p.owned();
  BondStats b;
  b.n_particles = static_cast<std::int64_t>(n);
  b.k_plus.assign(n, 0);
  b.k_minus.assign(n, 0);
  b.k_zero.assign(n, 0);
  auto count = [&](const ContactTable& t) {
    const bool walls = t.walls();
    for (std::size_t c = 0; c < t.size(); ++c) {
      if (!t.active[c]) continue;
      const double fn = t.normal_force(c);
      std::vector<std::int64_t>* k;
      if (fn > s.zero_force) {
        ++b.n_compressive;
        k = &b.k_plus;
      } else if (fn < -s.zero_force) {
        ++b.n_tensile;
        k = &b.k_minus;
      } else {
        ++b.n_zero;
        k = &b.k_zero;
      }
      if (k != &b.k_zero) b.normal_forces.push_back(fn);
      // Each bond counts once for each owned particle it touches.
      if (static_cast<std::size_t>(t.i[c]) < n) ++(*k)[t.i[c]];
      if (!walls && static_cast<std::size_t>(t.j[c]) < n) ++(*k)[t.j[c]];
    }
  };
  count(ctx.pairs);
  if (s.include_walls) count(ctx.wall_contacts);
  return b;
}

// --- scales ------------------------------------------------------------------------------------
Scale force_scale(const Context& ctx, const ScaleSettings& s, std::span<const double> normal_forces) {
  const auto& p = ctx.particles;
  const std::size_t n = p.owned();
  double rmax = 0, dsum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rmax = std::max(rmax, p.radius[i]);
    dsum += 2 * p.radius[i];
  }
  Scale out;
  out.mean_diameter = n ? dsum / n : 0.0;
  if (s.f0) {
    out.f0 = *s.f0;
    out.source = "parameter f0";
  } else if (s.kappa) {
    out.f0 = *s.kappa * rmax;
    out.source = fmt::format("kappa * Rmax = {:g} N/m * {:g} m", *s.kappa, rmax);
  } else {
    double sum = 0, abs_sum = 0;
    std::size_t np = 0;
    for (double f : normal_forces) {
      abs_sum += std::abs(f);
      if (f > 0) {
        sum += f;
        ++np;
      }
    }
    if (np > 0) {
      out.f0 = sum / np;
      out.source = "mean compressive bond force (neither f0 nor kappa given)";
    } else if (!normal_forces.empty()) {
      out.f0 = abs_sum / normal_forces.size();
      out.source = "mean |fn| of the bonds (no compressive bond; neither f0 nor kappa given)";
    } else {
      out.f0 = 1.0;
      out.source = "1 N (no bond force at all; neither f0 nor kappa given)";
    }
  }
  out.p0 = out.mean_diameter > 0 ? out.f0 / (out.mean_diameter * out.mean_diameter) : out.f0;
  return out;
}

// --- particle stresses -------------------------------------------------------------------------
namespace {
constexpr double kAxisTolerance = 1e-9;

// For each axis: the wall bounding the box from below (normal +e_a) and from above (-e_a), if any.
struct AxisWalls {
  std::array<int, 3> lower{-1, -1, -1}, upper{-1, -1, -1};
};
AxisWalls axis_walls(const Context& ctx) {
  AxisWalls aw;
  const auto& walls = ctx.domain.walls;
  for (std::size_t w = 0; w < walls.size(); ++w)
    for (int a = 0; a < 3; ++a) {
      if (ctx.domain.periodic[a]) continue;
      const double na = walls[w].normal[a];
      // Innermost wall wins when several face the same way.
      if (na > 1 - kAxisTolerance && (aw.lower[a] < 0 || walls[w].point[a] > walls[aw.lower[a]].point[a]))
        aw.lower[a] = static_cast<int>(w);
      if (na < -1 + kAxisTolerance && (aw.upper[a] < 0 || walls[w].point[a] < walls[aw.upper[a]].point[a]))
        aw.upper[a] = static_cast<int>(w);
    }
  return aw;
}
}  // namespace

Box measurement_box(const Context& ctx, const StressSettings& s) {
  if (s.box) return *s.box;
  Box b = ctx.domain.box;
  if (s.box_source == BoxSource::particles) {
    const auto& p = ctx.particles;
    if (p.owned() == 0) return b;
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (std::size_t i = 0; i < p.owned(); ++i) {
      lo = lo.cwiseMin(p.position[i] - Vec3::Constant(p.radius[i]));
      hi = hi.cwiseMax(p.position[i] + Vec3::Constant(p.radius[i]));
    }
    for (int a = 0; a < 3; ++a)
      if (!ctx.domain.periodic[a]) {
        b.lo[a] = lo[a];
        b.hi[a] = hi[a];
      }
    return b;
  }
  const AxisWalls aw = axis_walls(ctx);
  for (int a = 0; a < 3; ++a) {
    if (aw.lower[a] >= 0) b.lo[a] = ctx.domain.walls[aw.lower[a]].point[a];
    if (aw.upper[a] >= 0) b.hi[a] = ctx.domain.walls[aw.upper[a]].point[a];
  }
  return b;
}

Vec3 branch_i(const ContactTable& t, std::size_t c, const ParticleStore& p, ContactPoint cp) {
  const double ri = p.radius[t.i[c]], gap = t.gap[c];
  if (t.walls()) return (cp == ContactPoint::midpoint ? ri + 0.5 * gap : ri + gap) * t.normal[c];
  if (cp == ContactPoint::midpoint) return (ri + 0.5 * gap) * t.normal[c];
  const double rj = p.radius[t.j[c]];
  return (ri + rj + gap) * ri / (ri + rj) * t.normal[c];
}

Vec3 branch_j(const ContactTable& t, std::size_t c, const ParticleStore& p, ContactPoint cp) {
  const double rj = p.radius[t.j[c]], gap = t.gap[c];
  if (cp == ContactPoint::midpoint) return -(rj + 0.5 * gap) * t.normal[c];
  const double ri = p.radius[t.i[c]];
  return -(ri + rj + gap) * rj / (ri + rj) * t.normal[c];
}

Vec3 centre_to_centre(const ContactTable& t, std::size_t c, const ParticleStore& p) {
  return (p.radius[t.i[c]] + p.radius[t.j[c]] + t.gap[c]) * t.normal[c];
}

void add_moment(std::vector<Mat3>& moment, const ContactTable& t, std::size_t c, const Vec3& f_i, const ParticleStore& p,
                ContactPoint cp) {
  const std::size_t n = moment.size();
  if (static_cast<std::size_t>(t.i[c]) < n) moment[t.i[c]] += f_i * branch_i(t, c, p, cp).transpose();
  if (!t.walls() && static_cast<std::size_t>(t.j[c]) < n) moment[t.j[c]] -= f_i * branch_j(t, c, p, cp).transpose();
}

double particle_volume(double radius, double packing_fraction) {
  return 4.0 / 3.0 * std::numbers::pi * std::pow(radius, 3) / packing_fraction;
}

StressField particle_stresses(const Context& ctx, const StressSettings& s) {
  const auto& p = ctx.particles;
  const std::size_t n = p.owned();
  StressField out;
  out.moment.assign(n, Mat3::Zero());
  auto accumulate = [&](const ContactTable& t) {
    for (std::size_t c = 0; c < t.size(); ++c) {
      const double fn = t.normal_force(c);
      if (fn == 0.0 && t.ft[c].isZero(0.0)) continue;
      // The force on i, exactly as the kernel applies it (assemble_forces).
      add_moment(out.moment, t, c, -fn * t.normal[c] + t.ft[c], p, s.contact_point);
    }
  };
  accumulate(ctx.pairs);
  accumulate(ctx.wall_contacts);

  out.box = measurement_box(ctx, s);
  out.volume = out.box.volume();
  double solid = 0;
  for (std::size_t i = 0; i < n; ++i) solid += 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius[i], 3);
  out.packing_fraction = out.volume > 0 ? solid / out.volume : 0.0;

  out.stress.resize(n);
  out.pressure.resize(n);
  Mat3 total = Mat3::Zero();
  double psum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double vi = particle_volume(p.radius[i], out.packing_fraction);
    out.stress[i] = out.packing_fraction > 0 ? Mat3(out.moment[i] / vi) : Mat3::Zero();
    out.pressure[i] = -out.stress[i].trace() / 3.0;
    total += out.moment[i];
    psum += out.pressure[i];
  }
  out.mean_stress = out.volume > 0 ? Mat3(total / out.volume) : Mat3::Zero();
  out.mean_pressure = -out.mean_stress.trace() / 3.0;
  out.mean_particle_pressure = n ? psum / n : 0.0;

  // The stress the walls carry, independently of the particle moments: the normal force the
  // particles push each wall with, over the face of the measurement box it bounds.
  const AxisWalls aw = axis_walls(ctx);
  std::vector<double> push(ctx.domain.walls.size(), 0.0);
  const auto& wt = ctx.wall_contacts;
  for (std::size_t c = 0; c < wt.size(); ++c) push[wt.j[c]] += wt.normal_force(c);
  const Vec3 L = out.box.length();
  for (int a = 0; a < 3; ++a) {
    const double area = L[(a + 1) % 3] * L[(a + 2) % 3];
    double sum = 0;
    int count = 0;
    for (int w : {aw.lower[a], aw.upper[a]})
      if (w >= 0) {
        sum += push[w];
        ++count;
      }
    if (count > 0 && area > 0) out.wall_normal_stress[a] = sum / count / area;
  }
  return out;
}

// --- histograms and fits -----------------------------------------------------------------------
Histogram signed_histogram(std::span<const double> values, double width) {
  Histogram h;
  h.width = width;
  // An infinite or NaN value has no bin (and floor() of it cast to an integer is undefined):
  // it is counted apart, never binned.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    if (!std::isfinite(v)) {
      ++h.non_finite;
      continue;
    }
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  h.total = static_cast<std::int64_t>(values.size()) - h.non_finite;
  if (h.total == 0) return h;
  // A handful of huge outliers must not make millions of bins: widen instead (the attribute
  // bin_width reports the width actually used).
  constexpr double kMaxBins = 20000;
  while ((std::floor(hi / h.width) - std::floor(lo / h.width) + 1) > kMaxBins) h.width *= 2;
  h.first_bin = static_cast<std::int64_t>(std::floor(lo / h.width));
  const auto last = static_cast<std::int64_t>(std::floor(hi / h.width));
  const std::size_t nb = static_cast<std::size_t>(last - h.first_bin + 1);
  h.counts.assign(nb, 0);
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    auto k = static_cast<std::int64_t>(std::floor(v / h.width)) - h.first_bin;
    k = std::clamp<std::int64_t>(k, 0, static_cast<std::int64_t>(nb) - 1);
    ++h.counts[k];
  }
  h.centers.resize(nb);
  h.density.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    h.centers[k] = (h.first_bin + static_cast<std::int64_t>(k) + 0.5) * h.width;
    h.density[k] = static_cast<double>(h.counts[k]) / (static_cast<double>(h.total) * h.width);
  }
  return h;
}

namespace {
ExponentialFit least_squares(const Histogram& h, Side side, const FitSettings& s) {
  // ln(density) = a - alpha |x|; the bin average of an exponential is exponential in the bin
  // centre, so this is unbiased for an exact exponential. var(ln n) ~ 1/n: weights = counts.
  double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
  std::vector<std::array<double, 3>> used;
  for (std::size_t k = 0; k < h.counts.size(); ++k) {
    const std::int64_t bin = h.first_bin + static_cast<std::int64_t>(k);
    const bool positive = bin >= 0;
    if (positive != (side == Side::positive) || h.counts[k] < s.min_count) continue;
    const double inner_edge = positive ? bin * h.width : -(bin + 1) * h.width;
    if (inner_edge < s.from - 1e-12 * h.width) continue;
    const double x = std::abs(h.centers[k]), y = std::log(h.density[k]), w = static_cast<double>(h.counts[k]);
    S += w;
    Sx += w * x;
    Sy += w * y;
    Sxx += w * x * x;
    Sxy += w * x * y;
    used.push_back({x, y, w});
  }
  ExponentialFit f;
  f.used = static_cast<std::int64_t>(used.size());
  const double delta = S * Sxx - Sx * Sx;
  if (used.size() < 3 || !(delta > 0)) return f;
  const double slope = (S * Sxy - Sx * Sy) / delta, intercept = (Sxx * Sy - Sx * Sxy) / delta;
  double chi2 = 0;
  for (auto& [x, y, w] : used) chi2 += w * std::pow(y - intercept - slope * x, 2);
  // Poisson errors alone understate the spread when the pdf is not exactly exponential.
  const double inflate = std::max(1.0, chi2 / static_cast<double>(used.size() - 2));
  f.rate = -slope;
  f.error = std::sqrt(S / delta * inflate);
  return f;
}

// Mean of y/c for y ~ exp(-t y / c) on [0, c]: 1/t - 1/(e^t - 1), decreasing from 1 to 0.
double truncated_mean(double t) {
  if (std::abs(t) < 1e-3) return 0.5 - t / 12.0 + t * t * t / 720.0;
  return 1.0 / t - 1.0 / std::expm1(t);
}
// Variance of y/c under the same law (the Fisher information per sample, over c^2).
double truncated_variance(double t) {
  if (std::abs(t) < 1e-3) return 1.0 / 12.0 - t * t / 240.0;
  const double em1 = std::expm1(t);
  return 1.0 / (t * t) - std::exp(t) / (em1 * em1);
}

ExponentialFit maximum_likelihood(std::span<const double> values, Side side, const FitSettings& s) {
  std::vector<double> y;
  for (double v : values) {
    if ((side == Side::positive) != (v > 0) || v == 0) continue;
    const double x = std::abs(v);
    if (x >= s.from) y.push_back(x - s.from);
  }
  ExponentialFit f;
  f.used = static_cast<std::int64_t>(y.size());
  if (y.size() < 2) return f;
  const double c = *std::max_element(y.begin(), y.end());
  const double mean = std::accumulate(y.begin(), y.end(), 0.0) / y.size();
  if (!(c > 0)) return f;
  const double r = mean / c;
  // Solve truncated_mean(t) = r by bisection (monotone); t = alpha c.
  double lo = -700, hi = 700;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (truncated_mean(mid) > r ? lo : hi) = mid;
  }
  const double t = 0.5 * (lo + hi);
  f.rate = t / c;
  f.error = 1.0 / (c * std::sqrt(static_cast<double>(y.size()) * truncated_variance(t)));
  return f;
}
}  // namespace

ExponentialFit fit_exponential(const Histogram& h, std::span<const double> values, Side side, const FitSettings& s) {
  return s.method == FitMethod::least_squares ? least_squares(h, side, s) : maximum_likelihood(values, side, s);
}

// --- clusters ----------------------------------------------------------------------------------
Clusters phase_clusters(const Context& ctx, std::span<const double> pressure, int phase_sign, const Box& box,
                        double span_margin) {
  const auto& p = ctx.particles;
  const std::size_t n = p.owned();
  auto in_phase = [&](std::size_t i) { return phase_sign > 0 ? pressure[i] > 0 : pressure[i] < 0; };
  // Adjacency (CSR) over bonds inside the phase; each edge carries the centre-to-centre vector.
  const auto& t = ctx.pairs;
  std::vector<std::size_t> degree(n + 1, 0);
  for (std::size_t c = 0; c < t.size(); ++c) {
    const std::size_t i = t.i[c], j = t.j[c];
    if (t.active[c] && i < n && j < n && in_phase(i) && in_phase(j)) {
      ++degree[i + 1];
      ++degree[j + 1];
    }
  }
  std::partial_sum(degree.begin(), degree.end(), degree.begin());
  std::vector<std::size_t> fill(degree.begin(), degree.end() - 1);
  std::vector<std::size_t> neighbour(degree[n]);
  std::vector<Vec3> step(degree[n]);
  for (std::size_t c = 0; c < t.size(); ++c) {
    const std::size_t i = t.i[c], j = t.j[c];
    if (!(t.active[c] && i < n && j < n && in_phase(i) && in_phase(j))) continue;
    const Vec3 d = centre_to_centre(t, c, p);
    neighbour[fill[i]] = j;
    step[fill[i]++] = d;
    neighbour[fill[j]] = i;
    step[fill[j]++] = -d;
  }

  // Breadth-first search with unwrapped positions: reaching a particle again at a position
  // that differs by a period means the cluster joins its own periodic image — it spans.
  const Vec3 period = ctx.domain.box.length();
  std::vector<std::int64_t> raw(n, -1);
  std::vector<Vec3> unwrapped(n);
  std::vector<std::int64_t> sizes;
  std::vector<std::array<std::int64_t, 3>> spans;
  std::vector<std::size_t> queue;
  for (std::size_t root = 0; root < n; ++root) {
    if (!in_phase(root) || raw[root] >= 0) continue;
    const auto id = static_cast<std::int64_t>(sizes.size());
    std::array<bool, 3> wraps{false, false, false};
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    queue.assign(1, root);
    raw[root] = id;
    unwrapped[root] = p.position[root];
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::size_t i = queue[q];
      lo = lo.cwiseMin(p.position[i] - Vec3::Constant(p.radius[i]));
      hi = hi.cwiseMax(p.position[i] + Vec3::Constant(p.radius[i]));
      for (std::size_t e = degree[i]; e < degree[i + 1]; ++e) {
        const std::size_t j = neighbour[e];
        const Vec3 u = unwrapped[i] + step[e];
        if (raw[j] < 0) {
          raw[j] = id;
          unwrapped[j] = u;
          queue.push_back(j);
        } else {
          for (int a = 0; a < 3; ++a)
            if (ctx.domain.periodic[a] && std::abs(u[a] - unwrapped[j][a]) > 0.5 * period[a]) wraps[a] = true;
        }
      }
    }
    std::array<std::int64_t, 3> span{0, 0, 0};
    for (int a = 0; a < 3; ++a)
      span[a] = ctx.domain.periodic[a] ? wraps[a]
                                       : (lo[a] <= box.lo[a] + span_margin && hi[a] >= box.hi[a] - span_margin);
    sizes.push_back(static_cast<std::int64_t>(queue.size()));
    spans.push_back(span);
  }

  // Relabel by decreasing size (ties: order of discovery) so cluster 0 is the largest.
  std::vector<std::size_t> order(sizes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return sizes[a] > sizes[b]; });
  std::vector<std::int64_t> rank(sizes.size());
  for (std::size_t k = 0; k < order.size(); ++k) rank[order[k]] = static_cast<std::int64_t>(k);
  Clusters out;
  out.label.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (raw[i] >= 0) out.label[i] = rank[raw[i]];
  for (std::size_t k : order) {
    out.sizes.push_back(sizes[k]);
    out.spans.push_back(spans[k]);
  }
  return out;
}

// --- writing -----------------------------------------------------------------------------------
void put(ObserverOutput& out, const std::string& name, const std::vector<double>& v, const std::string& unit,
         const std::string& doc, std::vector<std::size_t> dims) {
  if (dims.empty()) dims = {v.size()};
  out.write(name, std::span<const double>(v), dims, unit, doc);
}

void put(ObserverOutput& out, const std::string& name, const std::vector<std::int64_t>& v, const std::string& unit,
         const std::string& doc, std::vector<std::size_t> dims) {
  if (dims.empty()) dims = {v.size()};
  out.write(name, std::span<const std::int64_t>(v), dims, unit, doc);
}

void put_count(ObserverOutput& out, const std::string& name, std::int64_t v, const std::string& doc) {
  out.write(name, std::span<const std::int64_t>(&v, 1), {}, "-", doc);
}

void tag(ObserverOutput& out, const Context& ctx, const std::string& type) {
  out.attribute("observer_type", type);
  out.attribute("step", static_cast<double>(ctx.step));
  out.attribute("time", ctx.time);
}

std::vector<double> flatten(const std::vector<Mat3>& m) {
  std::vector<double> v;
  v.reserve(9 * m.size());
  for (const auto& x : m)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) v.push_back(x(a, b));
  return v;
}

std::vector<double> flatten(const Mat3& m) { return flatten(std::vector<Mat3>{m}); }

}  // namespace granframe::analysis

namespace granframe::analysis {

void write_signed_pdf(ObserverOutput& out, std::span<const double> scaled, double width, const FitSettings& fit,
                      const SideNames& names) {
  const Histogram h = signed_histogram(scaled, width);
  const std::string in = "in units of " + names.scale;
  put(out, "bin_centers", h.centers, names.scale,
      "bin centres (" + in + "); bins of equal width with an edge at 0, bin k covers [k w, (k+1) w)");
  put(out, "density", h.density, "1/" + names.scale,
      "probability density per unit of x = value/" + names.scale + "; integrates to 1 over both signs");
  put(out, "counts", h.counts, "-", "samples in each bin");
  put_count(out, "n_samples", h.total, "samples in the pdf (exactly-zero values are left out)");
  out.attribute("bin_width", h.width);
  out.attribute("fit", fit.method == FitMethod::least_squares
                           ? "weighted least squares on ln(density), weights = bin counts, bins with >= fit_min_count"
                           : "maximum likelihood, exponential truncated at the largest observed |x|");
  out.attribute("fit_from", fit.from);
  for (Side side : {Side::negative, Side::positive}) {
    const std::string& nm = side == Side::negative ? names.negative : names.positive;
    const ExponentialFit f = fit_exponential(h, scaled, side, fit);
    out.write_scalar("decay_rate_" + nm, f.rate, "-",
                     "alpha of P ~ exp(-alpha |x|) fitted to the " + nm + " side, x " + in + " (NaN: too few data)");
    out.write_scalar("decay_rate_" + nm + "_error", f.error, "-", "one standard deviation of decay_rate_" + nm);
    put_count(out, "fit_used_" + nm, f.used,
              fit.method == FitMethod::least_squares ? "bins used by the fit" : "samples used by the fit");
    double extreme = std::numeric_limits<double>::quiet_NaN();
    for (double v : scaled)
      if (side == Side::positive ? v > 0 && !(v <= extreme) : v < 0 && !(v >= extreme)) extreme = v;
    out.write_scalar("largest_" + nm, extreme, names.scale,
                     "the " + nm + " value of largest magnitude, signed, " + in + " (NaN: none)");
  }
}

}  // namespace granframe::analysis
