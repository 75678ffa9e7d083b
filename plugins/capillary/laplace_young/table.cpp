// Interpolation of the shipped Laplace-Young table (table_data.inc): four-point Lagrange cubics
// on each uniform axis, the stencil shifted inwards at the ends so that nothing extrapolates.
#include "table.hpp"

#include "solver.hpp"
#include "table_axes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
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
  s << "size ratio 1-" << axes::largest_size_ratio << ", V/(R1 R2)^(3/2) 10^" << axes::log_volume.first
    << "-10^" << axes::log_volume.last << ", contact angle " << axes::angle.first << "-" << axes::angle.last << " rad";
  return s.str();
}

std::optional<std::string> Table::outside(double r1, double r2, double theta, double volume) const {
  const double r = ratio_of(r1, r2), lv = log_volume_of(r1, r2, volume);
  if (r <= axes::largest_size_ratio * (1 + 1e-12) && inside(axes::log_volume, lv) && inside(axes::angle, theta))
    return std::nullopt;
  std::ostringstream s;
  s << "size ratio " << r << ", V/(R1 R2)^(3/2) = " << std::pow(10.0, lv) << ", contact angle " << theta
    << " rad: outside the Laplace-Young table (" << range() << ")";
  return s.str();
}

double Table::rupture_at(double r, double lv, double theta) const {
  const Stencil a = stencil(axes::ratio, axes::ratio_coordinate(r)), b = stencil(axes::log_volume, lv), c = stencil(axes::angle, theta);
  double sum = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        sum += a.weight[i] * b.weight[j] * c.weight[k] *
               table_data::rupture[((a.first + i) * axes::log_volume.nodes + b.first + j) * axes::angle.nodes + c.first + k];
  return sum;
}

double Table::force_at(double r, double lv, double theta, double xi) const {
  const Stencil a = stencil(axes::ratio, axes::ratio_coordinate(r)), b = stencil(axes::log_volume, lv), c = stencil(axes::angle, theta),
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

TableError compare_with_solver(int cases, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  const Table& table = Table::shipped();
  TableError e;
  double sum = 0;
  for (int k = 0; k < cases; ++k) {
    const double r1 = 0.5e-3 * (1 + unit(rng)), r2 = 0.5e-3 * (1 + unit(rng));
    const double volume = std::pow(10.0, -12 + 2 * unit(rng)), theta = 40 * std::numbers::pi / 180 * unit(rng);
    const Pair pair{r1, r2, theta};
    const double end = laplace_young::rupture_gap(pair, volume);
    e.rupture_largest = std::max(e.rupture_largest, std::abs(table.rupture_gap(r1, r2, theta, volume) / end - 1));
    std::vector<double> gaps{0.0};
    for (int g = 0; g < 10; ++g) gaps.push_back(0.999 * end * unit(rng));
    const auto bridges = solve_at_gaps(pair, volume, gaps);
    for (std::size_t g = 0; g < gaps.size(); ++g) {
      if (!bridges[g]) throw std::runtime_error("laplace_young: no bridge below the rupture gap");
      const double err = std::abs(table.force(r1, r2, theta, volume, gaps[g]) / bridges[g]->force() - 1);
      e.force_largest = std::max(e.force_largest, err), sum += err, ++e.points;
    }
  }
  e.force_mean = sum / e.points;
  return e;
}

}  // namespace granframe::laplace_young
