// Interpolation of the shipped Laplace-Young table (table_data.inc): four-point Lagrange cubics
// on each uniform axis, the stencil shifted inwards at the ends so that nothing extrapolates.
#include "table.hpp"

#include "table_axes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace granframe::laplace_young {

namespace {

#include "table_data.inc"

static_assert(sizeof(table_data::log_force) / sizeof(double) == axes::force_size);
static_assert(sizeof(table_data::rupture) / sizeof(double) == axes::rupture_size);

// The first node of the four-point stencil for x on axis a and the four weights.
struct Stencil {
  int first;
  std::array<double, 4> weight;
};
Stencil stencil(const axes::Axis& a, double x) {
  const double t = (x - a.first) / a.step();
  const int first = std::clamp(static_cast<int>(std::floor(t)) - 1, 0, a.nodes - 4);
  const double u = t - first;  // the stencil's nodes at u = 0, 1, 2, 3
  return {first, {-(u - 1) * (u - 2) * (u - 3) / 6, u * (u - 2) * (u - 3) / 2, -u * (u - 1) * (u - 3) / 2,
                  u * (u - 1) * (u - 2) / 6}};
}

double ratio_of(double r1, double r2) { return r1 > r2 ? r1 / r2 : r2 / r1; }
double log_volume_of(double r1, double r2, double volume) { return std::log10(volume / std::pow(r1 * r2, 1.5)); }

bool inside(const axes::Axis& a, double x) { return x >= a.first - 1e-12 && x <= a.last + 1e-12; }

}  // namespace

const Table& Table::shipped() {
  static const Table table;
  return table;
}

std::string Table::range() const {
  std::ostringstream s;
  s << "size ratio " << axes::ratio.first << "-" << axes::ratio.last << ", V/(R1 R2)^(3/2) 10^" << axes::log_volume.first
    << "-10^" << axes::log_volume.last << ", contact angle " << axes::angle.first << "-" << axes::angle.last << " rad";
  return s.str();
}

std::optional<std::string> Table::outside(double r1, double r2, double theta, double volume) const {
  const double r = ratio_of(r1, r2), lv = log_volume_of(r1, r2, volume);
  if (inside(axes::ratio, r) && inside(axes::log_volume, lv) && inside(axes::angle, theta)) return std::nullopt;
  std::ostringstream s;
  s << "size ratio " << r << ", V/(R1 R2)^(3/2) = " << std::pow(10.0, lv) << ", contact angle " << theta
    << " rad: outside the Laplace-Young table (" << range() << ")";
  return s.str();
}

double Table::rupture_at(double r, double lv, double theta) const {
  const Stencil a = stencil(axes::ratio, r), b = stencil(axes::log_volume, lv), c = stencil(axes::angle, theta);
  double sum = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        sum += a.weight[i] * b.weight[j] * c.weight[k] *
               table_data::rupture[((a.first + i) * axes::log_volume.nodes + b.first + j) * axes::angle.nodes + c.first + k];
  return sum;
}

double Table::force_at(double r, double lv, double theta, double xi) const {
  const Stencil a = stencil(axes::ratio, r), b = stencil(axes::log_volume, lv), c = stencil(axes::angle, theta),
                d = stencil(axes::gap, xi);
  double sum = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        const double* row = table_data::log_force +
            (((a.first + i) * axes::log_volume.nodes + b.first + j) * axes::angle.nodes + c.first + k) * axes::gap.nodes + d.first;
        const double w = a.weight[i] * b.weight[j] * c.weight[k];
        for (int l = 0; l < 4; ++l) sum += w * d.weight[l] * row[l];
      }
  return sum;
}

double Table::rupture_gap(double r1, double r2, double theta, double volume) const {
  if (auto why = outside(r1, r2, theta, volume)) throw std::out_of_range(*why);
  return rupture_at(ratio_of(r1, r2), log_volume_of(r1, r2, volume), theta) * std::cbrt(volume);
}

double Table::force(double r1, double r2, double theta, double volume, double gap) const {
  if (auto why = outside(r1, r2, theta, volume)) throw std::out_of_range(*why);
  const double r = ratio_of(r1, r2), lv = log_volume_of(r1, r2, volume);
  const double rupture = rupture_at(r, lv, theta) * std::cbrt(volume);
  if (gap > rupture) return 0.0;
  const double xi = gap <= 0 ? 0.0 : 2 / std::numbers::pi * std::asin(std::sqrt(gap / rupture));
  return std::exp(force_at(r, lv, theta, xi)) * std::sqrt(r1 * r2);
}

}  // namespace granframe::laplace_young
