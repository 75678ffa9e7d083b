// Laplace-Young pendular bridges by shooting (see solver.hpp and docs/laws.md, "Laplace-Young
// bridges"): lengths are scaled by L = sqrt(R1 R2) inside, so the tolerances are relative.
#include "solver.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace granframe::laplace_young {

namespace {

constexpr double pi = std::numbers::pi;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// State along the meridian, by arc length s: position (x, y), the tangent's angle phi to the
// axis, and W = integral of pi y^2 dx (the solid of revolution under the profile).
using State = std::array<double, 4>;

// The mean curvature is constant: H = cos(phi)/y - dphi/ds (azimuthal minus meridian curvature,
// signed so that a neck is concave); H y^2/2 - y cos(phi) is then constant along the profile.
State slope(const State& u, double pressure) {
  const double c = std::cos(u[2]);
  return {c, std::sin(u[2]), c / u[1] - pressure, pi * u[1] * u[1] * c};
}

// One Dormand-Prince 5(4) step of length h: the fifth-order state, and the error estimate.
// error: the largest component of the error estimate times its weight.
State dormand_prince(const State& u, double h, double pressure, double* error, const State& weight = {1, 1, 1, 1}) {
  static constexpr double a21 = 1.0 / 5, a31 = 3.0 / 40, a32 = 9.0 / 40, a41 = 44.0 / 45, a42 = -56.0 / 15,
                          a43 = 32.0 / 9, a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                          a54 = -212.0 / 729, a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                          a64 = 49.0 / 176, a65 = -5103.0 / 18656, b1 = 35.0 / 384, b3 = 500.0 / 1113,
                          b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
  // b - b* (the embedded fourth-order weights), the seventh stage included (FSAL)
  static constexpr double e1 = b1 - 5179.0 / 57600, e3 = b3 - 7571.0 / 16695, e4 = b4 - 393.0 / 640,
                          e5 = b5 + 92097.0 / 339200, e6 = b6 - 187.0 / 2100, e7 = -1.0 / 40;
  auto at = [&](std::initializer_list<std::pair<double, const State*>> terms) {
    State v = u;
    for (auto [w, k] : terms)
      for (int i = 0; i < 4; ++i) v[i] += h * w * (*k)[i];
    return v;
  };
  const State k1 = slope(u, pressure);
  const State k2 = slope(at({{a21, &k1}}), pressure);
  const State k3 = slope(at({{a31, &k1}, {a32, &k2}}), pressure);
  const State k4 = slope(at({{a41, &k1}, {a42, &k2}, {a43, &k3}}), pressure);
  const State k5 = slope(at({{a51, &k1}, {a52, &k2}, {a53, &k3}, {a54, &k4}}), pressure);
  const State k6 = slope(at({{a61, &k1}, {a62, &k2}, {a63, &k3}, {a64, &k4}, {a65, &k5}}), pressure);
  const State next = at({{b1, &k1}, {b3, &k3}, {b4, &k4}, {b5, &k5}, {b6, &k6}});
  if (error) {
    const State k7 = slope(next, pressure);
    double e = 0;
    for (int i = 0; i < 4; ++i)
      e = std::max(e, weight[i] * std::abs(h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i])));
    *error = e;
  }
  return next;
}

// Brent-Dekker root of f on [a, b] with f(a) f(b) <= 0.
double find_root(const std::function<double(double)>& f, double a, double b, double fa, double fb, double tol) {
  if (fa == 0) return a;
  if (fb == 0) return b;
  double c = a, fc = fa, d = b - a, e = d;
  for (int it = 0; it < 200; ++it) {
    if ((fb > 0) == (fc > 0)) c = a, fc = fa, d = e = b - a;
    if (std::abs(fc) < std::abs(fb)) a = b, b = c, c = a, fa = fb, fb = fc, fc = fa;
    const double m = 0.5 * (c - b), t = 2 * std::numeric_limits<double>::epsilon() * std::abs(b) + tol;
    if (std::abs(m) <= t || fb == 0) return b;
    if (std::abs(e) >= t && std::abs(fa) > std::abs(fb)) {
      double p, q, s = fb / fa;
      if (a == c) {
        p = 2 * m * s, q = 1 - s;
      } else {
        const double qa = fa / fc, r = fb / fc;
        p = s * (2 * m * qa * (qa - r) - (b - a) * (r - 1));
        q = (qa - 1) * (r - 1) * (s - 1);
      }
      if (p > 0) q = -q; else p = -p;
      if (2 * p < std::min(3 * m * q - std::abs(t * q), std::abs(e * q))) e = d, d = p / q;
      else d = m, e = m;
    } else {
      d = m, e = m;
    }
    a = b, fa = fb;
    b += std::abs(d) > t ? d : (m > 0 ? t : -t);
    fb = f(b);
    if (std::isnan(fb)) throw std::runtime_error("laplace_young: root search left the profiles that meet sphere 2");
  }
  return b;
}

// Volume of a sphere's cap of filling angle psi, 1 - cos(psi) written without cancellation.
double cap_volume(double radius, double psi) {
  const double h = 2 * std::pow(std::sin(0.5 * psi), 2);
  return pi * radius * radius * radius * h * h * (3 - h) / 3;
}

double invariant(double y, double phi, double pressure) { return y * std::cos(phi) - 0.5 * pressure * y * y; }

// The profile in scaled units (lengths over L = sqrt(R1 R2)). It may meet a sphere 2 at the
// contact angle more than once, the roots of G = y - R2 cos(theta + phi): a symmetric and an
// asymmetric bridge between equal spheres exchange their order where they cross. Without a hint
// the first valid root is taken; with one (the psi2 of the branch being followed), of the roots
// close to the first, the one whose psi2 is nearest the hint.
std::optional<Bridge> shoot_scaled(double r1, double r2, double theta, double psi1, double pressure,
                                   double psi2_hint = nan) {
  State u{r1 * std::cos(psi1), r1 * std::sin(psi1), psi1 + theta - 0.5 * pi, 0.0};
  Bridge b;
  b.filling_angle1 = psi1;
  b.pressure = pressure;
  b.force_boundary1 = r1 * std::sin(psi1) * std::sin(psi1 + theta) - 0.5 * pressure * std::pow(r1 * std::sin(psi1), 2);
  constexpr double tol = 1e-12;
  // The volume integral relative to the contact circle's y^2: small bridges' volumes to ~1e-11.
  const State weight{1, 1, 1, 1 / std::max(u[1] * u[1], 1e-4)};
  double s_max = 20 * std::max(r1, r2);
  double h = 1e-3 * std::max(u[1], 1e-3), s = 0;
  auto sphere2 = [&](const State& v) { return v[1] - r2 * std::cos(theta + v[2]); };  // 0 where sphere 2 meets it at theta
  auto sphere2_rate = [&](const State& v) {  // dG/ds
    return std::sin(v[2]) + r2 * std::sin(theta + v[2]) * (std::cos(v[2]) / v[1] - pressure);
  };
  std::optional<Bridge> chosen;
  // A root of G on [0, tau_b] of the step from u: the bridge it ends, if valid.
  auto end_at = [&](double ta, double tb, double ga, double gb) {
    auto g_at = [&](double tau) { return sphere2(dormand_prince(u, tau, pressure, nullptr)); };
    const double tau = find_root(g_at, ta, tb, ga, gb, 1e-15);
    const State e = dormand_prince(u, tau, pressure, nullptr);
    const double psi2 = 0.5 * pi - theta - e[2];
    const double gap = e[0] + r2 * std::cos(psi2) - r2 - r1;
    if (!(psi2 > 0 && psi2 < pi && gap > -0.5 * std::min(r1, r2))) return;
    Bridge c = b;
    c.filling_angle2 = psi2;
    c.gap = gap;
    c.volume = e[3] - cap_volume(r1, psi1) - cap_volume(r2, psi2);
    const double y2 = r2 * std::sin(psi2);
    c.force_boundary2 = y2 * std::sin(psi2 + theta) - 0.5 * pressure * y2 * y2;
    if (!chosen) s_max = std::min(s_max, 1.5 * (s + tau) + 0.05);  // later roots are other bridges
    if (!chosen || std::abs(psi2 - psi2_hint) < std::abs(chosen->filling_angle2 - psi2_hint)) chosen = c;
  };
  double g_prev = sphere2(u), rate_prev = sphere2_rate(u);
  for (int step = 0; step < 100000 && s < s_max; ++step) {
    double error;
    State next = dormand_prince(u, h, pressure, &error, weight);
    if (!(error <= tol)) {  // also for a NaN: the step left the meridian half-plane
      h *= std::isfinite(error) ? std::max(0.2, 0.9 * std::pow(tol / error, 0.2)) : 0.25;
      if (h < 1e-14) return chosen;
      continue;
    }
    if (next[1] <= 0 || std::abs(next[2]) > pi) return chosen;  // reached the axis or curled
    // The point parallel to the axis (the gorge), where phi changes sign: the first one.
    if (!b.has_gorge && (u[2] < 0) != (next[2] < 0)) {
      auto phi_at = [&](double tau) { return dormand_prince(u, tau, pressure, nullptr)[2]; };
      const double tau = find_root(phi_at, 0, h, u[2], next[2], 1e-15);
      const State g = dormand_prince(u, tau, pressure, nullptr);
      b.has_gorge = true;
      b.gorge_radius = g[1];
      b.force_gorge = invariant(g[1], g[2], pressure);
    }
    const double g_next = sphere2(next), rate_next = sphere2_rate(next);
    if ((g_prev <= 0) != (g_next <= 0) || g_prev == 0) {
      end_at(0, h, g_prev, g_next);
    } else if ((rate_prev < 0) != (rate_next < 0)) {
      // G turns inside the step: two roots close together when it crosses zero at its turn.
      auto rate_at = [&](double tau) { return sphere2_rate(dormand_prince(u, tau, pressure, nullptr)); };
      const double turn = find_root(rate_at, 0, h, rate_prev, rate_next, 1e-15);
      const double g_turn = sphere2(dormand_prince(u, turn, pressure, nullptr));
      if ((g_turn <= 0) != (g_prev <= 0)) {
        end_at(0, turn, g_prev, g_turn);
        end_at(turn, h, g_turn, g_next);
      }
    }
    if (chosen && std::isnan(psi2_hint)) return chosen;
    g_prev = g_next, rate_prev = rate_next;
    u = next;
    s += h;
    h *= std::min(5.0, 0.9 * std::pow(tol / std::max(error, 1e-300), 0.2));
    h = std::min(h, 0.05 * std::max(r1, r2));
  }
  return chosen;
}

// Scales a scaled bridge back by L.
Bridge unscale(Bridge b, double L) {
  b.gap *= L, b.volume *= L * L * L, b.pressure /= L;
  b.force_boundary1 *= L, b.force_boundary2 *= L, b.force_gorge *= L, b.gorge_radius *= L;
  return b;
}

void check_pair(const Pair& p) {
  if (!(p.radius1 > 0) || !(p.radius2 > 0))
    throw std::invalid_argument("laplace_young: radii must be positive");
  if (!(p.contact_angle >= 0) || !(p.contact_angle < 0.5 * pi))
    throw std::invalid_argument("laplace_young: the contact angle must be in [0, pi/2) rad");
}

// The branch of one volume in the plane (psi1, h), h = H L psi_c^2 (psi_c the contact filling
// angle: both coordinates are then of order psi_c). Traced by pseudo-arclength continuation along
// the contour V(psi1, h) = V: a fold of the gap (the rupture) is then a regular point.
class Tracer {
 public:
  // A point of the branch: its coordinates, its bridge, the gradient of V there (the corrector's
  // direction) and the unit tangent (oriented so that the gap grows from contact).
  struct Point {
    double psi = 0, h = 0;
    Bridge bridge;
    std::array<double, 2> grad{}, dir{};
    double psi2_rate = 0;  // d psi2 / d sigma along dir
  };

  Tracer(const Pair& pair, double volume) : L_(std::sqrt(pair.radius1 * pair.radius2)) {
    check_pair(pair);
    if (!(volume > 0)) throw std::invalid_argument("laplace_young: the volume must be positive");
    r1_ = pair.radius1 / L_, r2_ = pair.radius2 / L_, theta_ = pair.contact_angle;
    volume_ = volume / (L_ * L_ * L_);
    contact_ = contact();
    scale_ = contact_.filling_angle1 * contact_.filling_angle1;
    lian_ = (1 + 0.5 * theta_) * std::cbrt(volume_);
  }

  double length() const { return L_; }
  const Bridge& at_contact() const { return contact_; }

  // Follows the branch from contact. visit(p, sigma, q): q is the next point, sigma along p's
  // tangent; return false to stop there. At the fold visit gets (p, sigma_fold, fold) with
  // fold.bridge the largest gap, and follow returns it; nullopt if visit stopped first.
  std::optional<Bridge> follow(const std::function<bool(const Point&, double, const Point&)>& visit) {
    Point p = oriented(contact_, {0, 0});
    Point before = p;
    double step = 0.05 * contact_.filling_angle1, before_step = 0;
    for (int k = 0; k < 2000; ++k) {
      std::optional<Point> q = advance(p, step);
      if (std::getenv("LY_DEBUG")) std::fprintf(stderr, "k=%d step=%g psi=%g h=%g D=%g dir=%g,%g q=%d\n", k, step, p.psi, p.h, p.bridge.gap, p.dir[0], p.dir[1], q ? 1 : 0);
      if (!q) {
        step *= 0.5;
        if (step < 1e-9 * contact_.filling_angle1) throw std::runtime_error("laplace_young: the branch cannot be followed");
        continue;
      }
      if (q->bridge.gap < p.bridge.gap) {
        // Passed the fold: the largest gap lies between the point before p and q, searched along
        // that point's tangent (its corrector still converges two steps away).
        const Point& from = k > 0 ? before : p;
        const double reach = k > 0 ? 1.2 * (before_step + step) : step;
        double sigma = 0;
        const Point f = fold(from, reach, &sigma);
        visit(from, sigma, f);
        return f.bridge;
      }
      if (!visit(p, step, *q)) return std::nullopt;
      const double moved = q->bridge.gap - p.bridge.gap;
      before = p, before_step = step;
      p = oriented(q->bridge, p.dir);
      // Steps of about 1/30 of Lian's rupture gap, never more than doubling.
      step *= std::clamp(lian_ / 30 / std::max(moved, 1e-300), 0.5, 2.0);
    }
    throw std::runtime_error("laplace_young: the branch did not reach its fold");
  }

  // The bridge at gap D (scaled) on [0, sigma] along p's tangent, where the gap grows from below
  // D to at least D.
  Bridge between(const Point& p, double sigma, double gap) {
    Bridge found = p.bridge;
    auto miss = [&](double s) {
      std::optional<Point> q = advance(p, s);
      if (!q) return nan;
      found = q->bridge;
      return q->bridge.gap - gap;
    };
    const double f1 = miss(sigma);
    if (f1 == 0) return found;
    find_root(miss, 0, sigma, p.bridge.gap - gap, f1, 1e-13 * sigma);
    return found;
  }

 private:
  std::optional<Bridge> at(double psi, double h, double psi2_hint) const {
    return shoot_scaled(r1_, r2_, theta_, psi, h / scale_, psi2_hint);
  }

  // The point at distance sigma along p's tangent, corrected onto the contour by Newton steps
  // along p's gradient of V (the contour's normal there).
  std::optional<Point> advance(const Point& p, double sigma) const {
    double psi = p.psi + sigma * p.dir[0], h = p.h + sigma * p.dir[1];
    const double psi2_hint = p.bridge.filling_angle2 + sigma * p.psi2_rate;
    const double g2 = p.grad[0] * p.grad[0] + p.grad[1] * p.grad[1];
    for (int it = 0; it < 30; ++it) {
      std::optional<Bridge> b = at(psi, h, psi2_hint);
      if (!b) return std::nullopt;
      const double r = b->volume - volume_;
      if (std::abs(r) <= 1e-10 * volume_) return Point{psi, h, *b, {}, {}, 0};
      psi -= r * p.grad[0] / g2, h -= r * p.grad[1] / g2;
    }
    return std::nullopt;
  }

  // The branch point of bridge b with the gradient of V and the unit tangent, oriented along
  // previous (or, from contact, so that the gap grows); by central differences.
  Point oriented(const Bridge& b, const std::array<double, 2>& previous) const {
    Point p{b.filling_angle1, b.pressure * scale_, b, {}, {}, 0};
    const double d = 1e-6 * contact_.filling_angle1;
    auto diff = [&](double dpsi, double dh) {
      const double hint = b.filling_angle2;
      const std::optional<Bridge> u = at(p.psi + dpsi, p.h + dh, hint), v = at(p.psi - dpsi, p.h - dh, hint);
      if (!u || !v) {
        if (std::getenv("LY_DEBUG")) std::fprintf(stderr, "diff fail psi=%.9g h=%.9g H=%.9g d=%g,%g u=%d v=%d hint=%g D=%g\n", p.psi, p.h, p.h / scale_, dpsi, dh, u ? 1 : 0, v ? 1 : 0, hint, b.gap);
        throw std::runtime_error("laplace_young: no profile beside the branch");
      }
      return std::array<double, 3>{(u->volume - v->volume) / (2 * d), (u->gap - v->gap) / (2 * d),
                                   (u->filling_angle2 - v->filling_angle2) / (2 * d)};
    };
    const auto by_psi = diff(d, 0), by_h = diff(0, d);
    p.grad = {by_psi[0], by_h[0]};
    const double n = std::hypot(by_psi[0], by_h[0]);
    p.dir = {-by_h[0] / n, by_psi[0] / n};
    const bool flip = previous[0] == 0 && previous[1] == 0 ? p.dir[0] * by_psi[1] + p.dir[1] * by_h[1] < 0
                                                           : p.dir[0] * previous[0] + p.dir[1] * previous[1] < 0;
    if (flip) p.dir = {-p.dir[0], -p.dir[1]};
    p.psi2_rate = p.dir[0] * by_psi[2] + p.dir[1] * by_h[2];
    return p;
  }

  // The gap's maximum along p's tangent over [0, step] (golden section: the gap is smooth with
  // one maximum there); its sigma in *at.
  Point fold(const Point& p, double step, double* at_sigma) const {
    auto gap_at = [&](double sigma) {
      std::optional<Point> q = advance(p, sigma);
      return q ? q->bridge.gap : -std::numeric_limits<double>::infinity();
    };
    const double golden = 0.5 * (std::sqrt(5.0) - 1);
    double a = 0, b = step, c = a + (1 - golden) * (b - a), d = a + golden * (b - a);
    double fc = gap_at(c), fd = gap_at(d);
    while (b - a > 1e-10 * step) {
      if (fc > fd) b = d, d = c, fd = fc, c = a + (1 - golden) * (b - a), fc = gap_at(c);
      else a = c, c = d, fc = fd, d = a + golden * (b - a), fd = gap_at(d);
    }
    *at_sigma = 0.5 * (a + b);
    std::optional<Point> best = advance(p, *at_sigma);
    return best ? *best : p;
  }

  // The contact solution: for a filling angle psi1 the pressure that closes the gap (on the side
  // where the gap grows with H), then psi1 such that the volume is V (it grows with psi1).
  Bridge contact() const {
    const double r_star = r1_ * r2_ / (r1_ + r2_);
    // The wedge between the spheres near contact holds pi a^4/(4 R*) inside a wetted radius a.
    const double psi_guess = std::asin(std::min(0.9, std::pow(4 * r_star * volume_ / pi, 0.25) / r1_));
    Bridge last{};
    auto volume_miss = [&](double psi) {
      const std::optional<Bridge> b = closing(psi);
      if (!b) return nan;
      last = *b;
      return b->volume - volume_;
    };
    // psi1 + theta may pass pi/2 on the smaller sphere of a large bridge (the profile leaves it outwards).
    const double psi_max = std::min(pi - theta_, 2.2);
    double lo = psi_guess / 1.5, hi = std::min(psi_guess * 1.5, 0.5 * (psi_guess + psi_max));
    double flo = volume_miss(lo), fhi = volume_miss(hi);
    for (int k = 0; k < 60 && !(flo < 0); ++k) lo /= 1.5, flo = volume_miss(lo);
    // Up towards psi_max while the volume is short; back when no profile closes.
    for (int k = 0; k < 60 && !(fhi > 0); ++k) {
      hi = std::isnan(fhi) ? 0.5 * (hi + std::max(lo, psi_guess)) : 0.5 * (hi + psi_max);
      fhi = volume_miss(hi);
      if (fhi < 0) lo = hi, flo = fhi;
    }
    if (!(flo < 0) || !(fhi > 0)) throw std::runtime_error("laplace_young: no contact bridge of this volume found");
    const double psi = find_root(volume_miss, lo, hi, flo, fhi, 1e-15);
    volume_miss(psi);
    return last;
  }

  // The profile from filling angle psi1 that meets sphere 2 at zero gap, nullopt if none.
  std::optional<Bridge> closing(double psi1) const {
    const double y1 = r1_ * std::sin(psi1);
    const double rho = r1_ * (1 - std::cos(psi1)) / std::max(std::cos(psi1 + theta_), 0.05);
    const double guess = 1 / y1 - 1 / rho, spread = std::abs(guess) + 1;
    std::optional<Bridge> found;
    auto gap_miss = [&](double pressure) {
      found = shoot_scaled(r1_, r2_, theta_, psi1, pressure);
      return found ? found->gap : nan;
    };
    // Upwards from a pressure low enough for an overlap, until the gap opens. Below some pressure
    // the profile meets no sphere 2 (NaN): then the last profile that meets one is searched by
    // bisection, as the overlapping end of the bracket.
    double lo = guess - 2 * spread, flo = gap_miss(lo);
    double hi = lo, fhi = flo;
    for (int k = 0; k < 400 && !(fhi >= 0); ++k) {
      lo = hi, flo = fhi;
      hi += 0.1 * spread;
      fhi = gap_miss(hi);
      if (std::isnan(fhi) && !std::isnan(flo)) return std::nullopt;  // the profiles end before the gap opens
    }
    if (!(fhi >= 0)) return std::nullopt;
    for (int k = 0; k < 60 && std::isnan(flo); ++k) {
      const double mid = 0.5 * (lo + hi), fmid = gap_miss(mid);
      if (std::isnan(fmid)) lo = mid;
      else if (fmid < 0) lo = mid, flo = fmid;
      else hi = mid, fhi = fmid;
    }
    if (!(flo < 0)) return std::nullopt;  // the profiles that meet sphere 2 all leave a gap
    const double pressure = find_root(gap_miss, lo, hi, flo, fhi, 1e-14 * spread);
    gap_miss(pressure);
    return found;
  }

  double L_, r1_ = 1, r2_ = 1, theta_ = 0, volume_ = 0;
  Bridge contact_;
  double scale_ = 1, lian_ = 1;
};

}  // namespace

std::optional<Bridge> shoot(const Pair& pair, double psi1, double pressure) {
  check_pair(pair);
  const double L = std::sqrt(pair.radius1 * pair.radius2);
  std::optional<Bridge> b = shoot_scaled(pair.radius1 / L, pair.radius2 / L, pair.contact_angle, psi1, pressure * L);
  if (!b) return b;
  return unscale(*b, L);
}

Bridge solve_at_contact(const Pair& pair, double volume) {
  Tracer t(pair, volume);
  return unscale(t.at_contact(), t.length());
}

Branch trace(const Pair& pair, double volume) {
  Tracer t(pair, volume);
  Branch out;
  out.points.push_back(unscale(t.at_contact(), t.length()));
  t.follow([&](const Tracer::Point&, double, const Tracer::Point& q) {
    out.points.push_back(unscale(q.bridge, t.length()));
    return true;
  });
  out.rupture_gap = out.points.back().gap;
  return out;
}

double rupture_gap(const Pair& pair, double volume) {
  Tracer t(pair, volume);
  return t.follow([](const Tracer::Point&, double, const Tracer::Point&) { return true; })->gap * t.length();
}

std::optional<Bridge> solve(const Pair& pair, double gap, double volume) {
  if (!(gap >= 0)) throw std::invalid_argument("laplace_young: solve needs a gap >= 0 (in overlap, the contact bridge)");
  Tracer t(pair, volume);
  const double L = t.length(), target = gap / L;
  if (gap == 0) return unscale(t.at_contact(), L);
  std::optional<Bridge> found;
  // The step of the branch that reaches the gap, searched again for it (the fold's step too: the
  // gap grows up to the fold).
  t.follow([&](const Tracer::Point& p, double sigma, const Tracer::Point& q) {
    if (q.bridge.gap < target) return true;
    found = t.between(p, sigma, target);
    return false;
  });
  if (!found) return std::nullopt;  // beyond the rupture gap
  return unscale(*found, L);
}

std::vector<std::optional<Bridge>> solve_at_gaps(const Pair& pair, double volume, const std::vector<double>& gaps) {
  Tracer t(pair, volume);
  const double L = t.length();
  std::vector<std::optional<Bridge>> out(gaps.size());
  for (std::size_t k = 0; k < gaps.size(); ++k)
    if (gaps[k] <= 0) out[k] = unscale(t.at_contact(), L);
  t.follow([&](const Tracer::Point& p, double sigma, const Tracer::Point& q) {
    for (std::size_t k = 0; k < gaps.size(); ++k) {
      const double target = gaps[k] / L;
      if (!out[k] && target > p.bridge.gap && target <= q.bridge.gap) out[k] = unscale(t.between(p, sigma, target), L);
    }
    return true;
  });
  return out;
}

double toroidal_force(double radius, double gap, double psi, double contact_angle) {
  const double rho = (radius * (1 - std::cos(psi)) + 0.5 * gap) / std::cos(psi + contact_angle);
  const double neck = radius * std::sin(psi) - rho * (1 - std::sin(psi + contact_angle));
  return 0.5 * neck * (1 + neck / rho);  // pi gamma y0 (1 + y0/rho) over 2 pi gamma
}

}  // namespace granframe::laplace_young
