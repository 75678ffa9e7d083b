// Laplace-Young pendular bridges by shooting (see solver.hpp and docs/laws.md, "Laplace-Young
// bridges"): lengths are scaled by L = sqrt(R1 R2) inside, so the tolerances are relative.
#include "solver.hpp"

#include <algorithm>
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

// The profile in scaled units (lengths over L = sqrt(R1 R2)) from the contact line on sphere 1
// (centre at the origin) at filling angle psi1 with pressure H.
class Profile {
 public:
  Profile(double r1, double r2, double theta, double psi1, double pressure)
      : r1_(r1), r2_(r2), theta_(theta), psi1_(psi1), pressure_(pressure),
        start_{r1 * std::cos(psi1), r1 * std::sin(psi1), psi1 + theta - 0.5 * pi, 0.0},
        // The volume integral relative to the contact circle's y^2: small bridges' volumes to ~1e-11.
        weight_{1, 1, 1, 1 / std::max(start_[1] * start_[1], 1e-4)} {
    start_bridge_.filling_angle1 = psi1;
    start_bridge_.pressure = pressure;
    start_bridge_.force_boundary1 = invariant(start_[1], start_[2], pressure);
  }

  // Adaptive steps from the contact line up to arc length s_end (the last one ends there) or
  // until on_step(u, next, h, s) returns false; the first gorge is recorded on the way. False if
  // the profile reached the axis, curled, or the steps collapsed.
  template <class OnStep>
  bool integrate(double s_end, Bridge& b, OnStep on_step) const {
    constexpr double tol = 1e-12;
    State u = start_;
    double h = 1e-3 * std::max(u[1], 1e-3), s = 0;
    for (int step = 0; step < 100000 && s < s_end; ++step) {
      const bool last = s + h >= s_end;
      const double taken = last ? s_end - s : h;
      double error;
      State next = dormand_prince(u, taken, pressure_, &error, weight_);
      if (!(error <= tol)) {  // also for a NaN: the step left the meridian half-plane
        h = taken * (std::isfinite(error) ? std::max(0.2, 0.9 * std::pow(tol / error, 0.2)) : 0.25);
        if (h < 1e-14) return false;
        continue;
      }
      if (next[1] <= 0 || std::abs(next[2]) > pi) return false;  // reached the axis or curled
      // The point parallel to the axis (the gorge), where phi changes sign: the first one.
      if (!b.has_gorge && (u[2] < 0) != (next[2] < 0)) {
        auto phi_at = [&](double tau) { return step_from(u, tau)[2]; };
        const State g = step_from(u, find_root(phi_at, 0, taken, u[2], next[2], 1e-15));
        b.has_gorge = true;
        b.gorge_radius = g[1];
        b.force_gorge = invariant(g[1], g[2], pressure_);
      }
      if (!on_step(u, next, taken, s)) return true;
      u = next;
      s += taken;
      if (last) break;
      h = std::min(taken * std::min(5.0, 0.9 * std::pow(tol / std::max(error, 1e-300), 0.2)), 0.05 * std::max(r1_, r2_));
    }
    return true;
  }

  State step_from(const State& u, double tau) const { return dormand_prince(u, tau, pressure_, nullptr); }

  // The bridge that ends at state e (arc length s) on the sphere 2 that meets the profile there
  // at the contact angle, whether or not its radius fits (G(e) = 0 says it does).
  Bridge ending(const Bridge& so_far, const State& e, double s) const {
    Bridge c = so_far;
    const double psi2 = 0.5 * pi - theta_ - e[2];
    c.filling_angle2 = psi2;
    c.gap = e[0] + r2_ * std::cos(psi2) - r2_ - r1_;
    c.volume = e[3] - cap_volume(r1_, psi1_) - cap_volume(r2_, psi2);
    const double y2 = r2_ * std::sin(psi2);
    c.force_boundary2 = y2 * std::sin(psi2 + theta_) - 0.5 * pressure_ * y2 * y2;
    c.arc_length = s;
    c.end_mismatch = e[1] - r2_ * std::cos(theta_ + e[2]);
    return c;
  }

  // G = y - R2 cos(theta + phi), 0 where a sphere 2 meets the profile at the contact angle; dG/ds.
  double mismatch(const State& v) const { return v[1] - r2_ * std::cos(theta_ + v[2]); }
  double mismatch_rate(const State& v) const {
    return std::sin(v[2]) + r2_ * std::sin(theta_ + v[2]) * (std::cos(v[2]) / v[1] - pressure_);
  }
  bool valid(const Bridge& c) const {
    return c.filling_angle2 > 0 && c.filling_angle2 < pi && c.gap > -0.5 * std::min(r1_, r2_);
  }

  const Bridge& start_bridge() const { return start_bridge_; }
  const State& start() const { return start_; }
  double r1_, r2_, theta_, psi1_, pressure_;

 private:
  State start_, weight_;
  Bridge start_bridge_;
};

// The profile that ends on the first sphere 2 it meets at the contact angle (the first root of G
// with a gap above -min(R1, R2)/2), nullopt if none.
std::optional<Bridge> shoot_scaled(double r1, double r2, double theta, double psi1, double pressure) {
  const Profile p(r1, r2, theta, psi1, pressure);
  Bridge b = p.start_bridge();
  std::optional<Bridge> found;
  double g_prev = p.mismatch(p.start()), rate_prev = p.mismatch_rate(p.start());
  auto try_root = [&](const State& u, double s, double ta, double tb, double ga, double gb) {
    auto g_at = [&](double tau) { return p.mismatch(p.step_from(u, tau)); };
    const double tau = find_root(g_at, ta, tb, ga, gb, 1e-15);
    const Bridge c = p.ending(b, p.step_from(u, tau), s + tau);
    if (p.valid(c)) found = c;
  };
  p.integrate(20 * std::max(r1, r2), b, [&](const State& u, const State& next, double h, double s) {
    const double g_next = p.mismatch(next), rate_next = p.mismatch_rate(next);
    if ((g_prev <= 0) != (g_next <= 0) || g_prev == 0) {
      try_root(u, s, 0, h, g_prev, g_next);
    } else if ((rate_prev < 0) != (rate_next < 0)) {
      // G turns inside the step: two roots close together when it crosses zero at its turn.
      auto rate_at = [&](double tau) { return p.mismatch_rate(p.step_from(u, tau)); };
      const double turn = find_root(rate_at, 0, h, rate_prev, rate_next, 1e-15);
      const double g_turn = p.mismatch(p.step_from(u, turn));
      if ((g_turn <= 0) != (g_prev <= 0)) try_root(u, s, 0, turn, g_prev, g_turn);
    }
    g_prev = g_next, rate_prev = rate_next;
    return !found;
  });
  return found;
}

// The profile up to arc length s_end and the bridge it would end there (its end_mismatch is G).
std::optional<Bridge> profile_to(double r1, double r2, double theta, double psi1, double pressure, double s_end) {
  const Profile p(r1, r2, theta, psi1, pressure);
  Bridge b = p.start_bridge();
  State end = p.start();
  if (!p.integrate(s_end, b, [&](const State&, const State& next, double, double) { return end = next, true; }))
    return std::nullopt;
  return p.ending(b, end, s_end);
}

// Scales a scaled bridge back by L.
Bridge unscale(Bridge b, double L) {
  b.gap *= L, b.volume *= L * L * L, b.pressure /= L;
  b.force_boundary1 *= L, b.force_boundary2 *= L, b.force_gorge *= L, b.gorge_radius *= L;
  b.arc_length *= L, b.end_mismatch *= L;
  return b;
}

void check_pair(const Pair& p) {
  if (!(p.radius1 > 0) || !(p.radius2 > 0))
    throw std::invalid_argument("laplace_young: radii must be positive");
  if (!(p.contact_angle >= 0) || !(p.contact_angle < 0.5 * pi))
    throw std::invalid_argument("laplace_young: the contact angle must be in [0, pi/2) rad");
}

// The branch of one volume: the bridges (psi1, h, s) with G = 0 at the profile's end s and the
// volume V, h = H L psi_c^2 (psi_c the contact filling angle: psi1, h and s are then of one
// order). A curve in these three unknowns, traced by pseudo-arclength continuation: the fold of
// the gap (the rupture) is a regular point on it, and so are the folds of its projection on
// (psi1, h), where two ends of one profile on two spheres merge (a shooting in (psi1, h) alone
// stalls there).
class Tracer {
 public:
  using Vec = std::array<double, 3>;
  // A point of the branch: its unknowns and bridge; the Jacobian of (G, V) there (the corrector's
  // rows) and the unit tangent, oriented so that the gap grows from contact.
  struct Point {
    Vec z{};
    Bridge bridge;
    std::array<Vec, 2> jacobian{};
    Vec dir{};
    double determinant = 0;  // of [jacobian; dir]: changes sign at a branch point
  };

  Tracer(const Pair& pair, double volume) : L_(std::sqrt(pair.radius1 * pair.radius2)) {
    check_pair(pair);
    if (!(volume > 0)) throw std::invalid_argument("laplace_young: the volume must be positive");
    r1_ = pair.radius1 / L_, r2_ = pair.radius2 / L_, theta_ = pair.contact_angle;
    volume_ = volume / (L_ * L_ * L_);
    try {
      contact_ = contact();
    } catch (const std::runtime_error&) {
      contact_ = contact_by_continuation();
    }
    scale_ = contact_.filling_angle1 * contact_.filling_angle1;
    lian_ = (1 + 0.5 * theta_) * std::cbrt(volume_);
  }

  double length() const { return L_; }
  const Bridge& at_contact() const { return contact_; }

  // Follows the branch from contact. visit(p, sigma, q): q is the next point, sigma along p's
  // tangent; return false to stop there. At the fold visit gets (p, sigma_fold, fold) with
  // fold.bridge the largest gap, and follow returns it; nullopt if visit stopped first.
  std::optional<Bridge> follow(const std::function<bool(const Point&, double, const Point&)>& visit) {
    Point p = oriented(contact_, {0, 0, 0});
    const double first_determinant = p.determinant;
    Point before = p;
    double step = 0.05 * contact_.filling_angle1, before_step = 0;
    for (int k = 0; k < 2000; ++k) {
      std::optional<Point> q = advance(p, step);
      // A step that turns the tangent by more than ~0.3 rad is retried shorter.
      std::optional<Point> next;
      if (q) next = oriented(q->bridge, p.dir, q->z);
      const bool branch_point = q && !closed_ && (next->determinant > 0) != (p.determinant > 0);
      if (q && k > 0 && !branch_point && dot(next->dir, p.dir) < 0.95) q.reset();
      if (!q) {
        step *= 0.5;
        if (step < 1e-9 * contact_.filling_angle1) {
          // At a branch point the tangent is lost in the differences' noise before the sign of
          // the determinant turns: a determinant down by 1e3 from contact's is taken as one.
          if (std::abs(p.determinant) > 1e-3 * std::abs(first_determinant))
            throw std::runtime_error("laplace_young: the branch cannot be followed");
          visit(p, 0, p);
          return p.bridge;
        }
        continue;
      }
      if (branch_point) {
        // A branch point: between equal spheres the asymmetric bridges split off the symmetric
        // ones there, and the symmetric bridge is taken to rupture (between unequal spheres the
        // branch point unfolds into a fold of the gap). Located by bisection of the sign.
        double lo = 0, hi = step;
        for (int it = 0; it < 40; ++it) {
          const double mid = 0.5 * (lo + hi);
          const std::optional<Point> m = advance(p, mid);
          if (!m) break;
          ((oriented(m->bridge, p.dir, m->z).determinant > 0) == (p.determinant > 0) ? lo : hi) = mid;
        }
        const std::optional<Point> end = advance(p, lo);
        const Point& e = end ? *end : p;
        visit(p, lo, e);
        return e.bridge;
      }
      if (monitored(q->bridge) < monitored(p.bridge)) {
        if (closed_) throw std::runtime_error("laplace_young: the contact bridges stop growing");
        // Passed the fold: the largest gap lies between the point before p and q. Searched along
        // the tangents of both (that of the point before p reaches behind p, but where the branch
        // turns fast its corrector may not converge so far): the larger maximum.
        double sigma = 0;
        Point f = fold(p, step, &sigma);
        const Point* base = &p;
        if (k > 0) {
          double sigma_before = 0;
          const Point g = fold(before, 1.2 * (before_step + step), &sigma_before);
          if (g.bridge.gap > f.bridge.gap) f = g, sigma = sigma_before, base = &before;
        }
        visit(*base, sigma, f);
        return f.bridge;
      }
      if (!visit(p, step, *q)) return std::nullopt;
      const double moved = monitored(q->bridge) - monitored(p.bridge);
      before = p, before_step = step;
      p = *next;
      // Steps of about 1/30 of Lian's rupture gap, never more than doubling.
      // (At contact: steps of about 15 % of the volume.)
      const double wanted = closed_ ? 0.15 * monitored(q->bridge) : lian_ / 30;
      step *= std::clamp(wanted / std::max(moved, 1e-300), 0.5, 2.0);
    }
    throw std::runtime_error("laplace_young: the branch did not reach its fold");
  }

  // The bridge at gap D (scaled; the volume when tracing at contact) on [0, sigma] along p's
  // tangent, where the gap grows from below D to at least D.
  Bridge between(const Point& p, double sigma, double gap) {
    // Bisection: near a branch point the corrector may fail, which counts as overshooting.
    Bridge found = p.bridge;
    double lo = 0, hi = sigma;
    for (int it = 0; it < 60 && hi - lo > 1e-13 * sigma; ++it) {
      const double mid = 0.5 * (lo + hi);
      const std::optional<Point> q = advance(p, mid);
      if (q && monitored(q->bridge) <= gap) lo = mid, found = q->bridge;
      else hi = mid;
    }
    return found;
  }

 private:
  static double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

  std::optional<Bridge> at(const Vec& z) const { return profile_to(r1_, r2_, theta_, z[0], z[1] / scale_, z[2]); }
  // The two equations, of order 1: G over psi_c and the relative volume error (at contact: the
  // gap over psi_c). The branch is followed in the other quantity.
  std::array<double, 2> residual(const Bridge& b) const {
    return {b.end_mismatch / contact_.filling_angle1, closed_ ? b.gap / contact_.filling_angle1 : b.volume / volume_ - 1};
  }
  double monitored(const Bridge& b) const { return closed_ ? b.volume : b.gap; }

  // The contact bridge of a volume that the root searches of contact() miss (a large bridge whose
  // profile leaves the smaller sphere outwards): the contact bridges followed from a small one.
  Bridge contact_by_continuation() {
    const double target = volume_;
    volume_ = std::min(1e-3, 0.1 * target);
    contact_ = contact();
    scale_ = contact_.filling_angle1 * contact_.filling_angle1;
    closed_ = true;
    std::optional<Bridge> found;
    follow([&](const Point& p, double sigma, const Point& q) {
      if (q.bridge.volume < target) return true;
      found = between(p, sigma, target);
      return false;
    });
    closed_ = false;
    volume_ = target;
    if (!found) throw std::runtime_error("laplace_young: no contact bridge of this volume found");
    return *found;
  }

  // The point at distance sigma along p's tangent, corrected onto the branch by chord Newton steps
  // with p's Jacobian and the arclength condition (z - predicted) . dir = 0.
  std::optional<Point> advance(const Point& p, double sigma) const {
    Vec z{p.z[0] + sigma * p.dir[0], p.z[1] + sigma * p.dir[1], p.z[2] + sigma * p.dir[2]};
    const Vec predicted = z;
    const auto& J = p.jacobian;
    for (int it = 0; it < 30; ++it) {
      std::optional<Bridge> b = at(z);
      if (!b) return std::nullopt;
      const auto F = residual(*b);
      if (std::abs(F[0]) <= 1e-12 && std::abs(F[1]) <= 1e-10) return Point{z, *b, {}, {}};
      const Vec offset{z[0] - predicted[0], z[1] - predicted[1], z[2] - predicted[2]};
      // Solve [J; dir] delta = -[F; offset . dir] by Cramer's rule.
      const std::array<Vec, 3> A{J[0], J[1], p.dir};
      const Vec rhs{-F[0], -F[1], -dot(offset, p.dir)};
      auto det = [](const std::array<Vec, 3>& m) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
      };
      const double d = det(A);
      if (!(std::abs(d) > 0)) return std::nullopt;
      for (int c = 0; c < 3; ++c) {
        std::array<Vec, 3> Ac = A;
        for (int r = 0; r < 3; ++r) Ac[r][c] = rhs[r];
        z[c] += det(Ac) / d;
      }
    }
    return std::nullopt;
  }

  // The branch point of bridge b (unknowns z, or those of b) with the Jacobian of the residual and
  // of the gap by central differences, and the tangent: the cross product of the residual's two
  // gradients, oriented along previous (or, from contact, so that the gap grows).
  Point oriented(const Bridge& b, const Vec& previous, std::optional<Vec> unknowns = std::nullopt) const {
    Point p{unknowns ? *unknowns : Vec{b.filling_angle1, b.pressure * scale_, b.arc_length}, b, {}, {}};
    const double d = 1e-6 * contact_.filling_angle1;
    Vec gap_gradient{};
    for (int c = 0; c < 3; ++c) {
      Vec up = p.z, down = p.z;
      up[c] += d, down[c] -= d;
      const std::optional<Bridge> u = at(up), v = at(down);
      if (!u || !v) throw std::runtime_error("laplace_young: no profile beside the branch");
      const auto fu = residual(*u), fv = residual(*v);
      p.jacobian[0][c] = (fu[0] - fv[0]) / (2 * d);
      p.jacobian[1][c] = (fu[1] - fv[1]) / (2 * d);
      gap_gradient[c] = (monitored(*u) - monitored(*v)) / (2 * d);
    }
    const auto& a = p.jacobian[0];
    const auto& c = p.jacobian[1];
    Vec t{a[1] * c[2] - a[2] * c[1], a[2] * c[0] - a[0] * c[2], a[0] * c[1] - a[1] * c[0]};
    const double n = std::sqrt(dot(t, t));
    for (double& x : t) x /= n;
    const bool from_contact = previous[0] == 0 && previous[1] == 0 && previous[2] == 0;
    if (from_contact ? dot(t, gap_gradient) < 0 : dot(t, previous) < 0)
      for (double& x : t) x = -x;
    p.dir = t;
    const auto& j = p.jacobian;
    p.determinant = j[0][0] * (j[1][1] * t[2] - j[1][2] * t[1]) - j[0][1] * (j[1][0] * t[2] - j[1][2] * t[0]) +
                    j[0][2] * (j[1][0] * t[1] - j[1][1] * t[0]);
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
  bool closed_ = false;  // tracing the contact bridges (D = 0) in volume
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
