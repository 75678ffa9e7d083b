// Run-time guards (docs/guards.md): the checks that stop a run with exit 3 and a diagnosis.
#include "step/guards.hpp"
#include "step/kinetic_energy.hpp"

#include <granframe/snapshot.hpp>

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace granframe {

// Run-time guards (docs/guards.md). Each throws NumericalError with a diagnosis naming the
// step, the particles and contact involved, the values, the likely cause and a time step.
void Guards::check(const Context& ctx, const PairPipeline& plan, const std::function<double()>& suggested_dt) {
  const auto& g = spec_;
  const auto& p = ctx.particles;
  const ContactTable& pairs = ctx.pairs;
  const ContactTable& walls = ctx.wall_contacts;
  const Domain& domain = ctx.domain;
  // Only for the diagnosis: asking every component for its bound is not free (a capillary law
  // walks its bridges), so it is asked once a guard has tripped, not at every check.
  auto suggest = [&] { return suggested_dt(); };
  // Fast paths, exact: one pass that only tells whether any value is non-finite (an integer OR
  // of comparisons, which vectorises), and one that tells whether any overlap can exceed its
  // guard (not while every overlap is within the guard of the smallest radius); the rows are
  // walked for the diagnosis only when one says so (walking them every check is not free).
  // The scans and the kinetic energy's partial sums run in one parallel region (each of its
  // own was a region, six a check), each thread over the spheres and pair rows it owns (the
  // kernel's shares, ContactTable::thread_rows): one thread reading the other's spheres would
  // make them travel between the cores and back every check.
  const std::size_t np = p.owned(), n_pairs = pairs.size();
  const bool parallel = np > 4096;
  double smallest_radius = std::numeric_limits<double>::infinity();
  for (double r : p.radius) smallest_radius = r < smallest_radius ? r : smallest_radius;
  const double overlap_limit = g.max_overlap_fraction * smallest_radius;
  auto overlap_may_exceed = [&](const ContactTable& t) {
    const double* gap = t.gap.data();
    int over = 0;
    for (std::size_t c = 0; c < t.size(); ++c) over |= !(-gap[c] <= overlap_limit);  // NaN gaps too
    return over != 0;
  };
  const int shares = plan.shares();
  const bool owned_split = shares > 1 && plan.planned_for(pairs) && plan.share_sphere(shares) == np &&
                           plan.share_row(shares) == n_pairs;
  const std::size_t chunks = kinetic::kinetic_chunk_count(p);
  chunks_.assign(chunks, 0.0);
  double* kinetic_partial = chunks_.data();
  const double* columns[4] = {reinterpret_cast<const double*>(p.position.data()), reinterpret_cast<const double*>(p.velocity.data()),
                              reinterpret_cast<const double*>(p.force.data()),
                              reinterpret_cast<const double*>(p.angular_velocity.data())};
  const double* pair_gap = pairs.gap.data();
  int bad = 0, pair_over = 0;
#pragma omp parallel reduction(| : bad, pair_over) if (parallel)
  {
    const int nt = omp_get_num_threads(), me = omp_get_thread_num();
    auto equal_part = [&](std::size_t n, std::size_t& first, std::size_t& last) {
      first = n * static_cast<std::size_t>(me) / static_cast<std::size_t>(nt);
      last = n * static_cast<std::size_t>(me + 1) / static_cast<std::size_t>(nt);
    };
    std::size_t s0, s1, r0, r1;
    if (owned_split && nt == shares) {
      s0 = plan.share_sphere(me), s1 = plan.share_sphere(me + 1), r0 = plan.share_row(me), r1 = plan.share_row(me + 1);
    } else {
      equal_part(np, s0, s1);
      equal_part(n_pairs, r0, r1);
    }
    for (const double* v : columns)
      for (std::size_t k = 3 * s0; k < 3 * s1; ++k) bad |= !(std::fabs(v[k]) <= std::numeric_limits<double>::max());
    for (std::size_t c = r0; c < r1; ++c) pair_over |= !(-pair_gap[c] <= overlap_limit);  // NaN gaps too
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < chunks; ++k) kinetic_partial[k] = kinetic::chunk_kinetic_energy(p, k);
  }
  const bool scan_particles = bad != 0;
  for (std::size_t i = 0; scan_particles && i < p.owned(); ++i) {
    if (p.position[i].allFinite() && p.velocity[i].allFinite() && p.force[i].allFinite() &&
        p.angular_velocity[i].allFinite())
      continue;
    throw NumericalError(
        fmt::format("non-finite state of particle {} at step {}", p.id[i], ctx.step),
        fmt::format("step {} (t = {:g} s): particle id {} (radius {:g} m) has position [{:g}, {:g}, {:g}], velocity [{:g}, {:g}, {:g}], "
                    "force [{:g}, {:g}, {:g}].\nlikely cause: the time step {:g} s is too large for the stiffest law, or a huge "
                    "initial overlap; suggested time step <= {:.3g} s",
                    ctx.step, ctx.time, p.id[i], p.radius[i], p.position[i][0], p.position[i][1], p.position[i][2],
                    p.velocity[i][0], p.velocity[i][1], p.velocity[i][2], p.force[i][0], p.force[i][1], p.force[i][2], ctx.dt,
                    suggest()));
  }
  auto overlap_check = [&](const ContactTable& t, bool may_exceed) {
    if (!may_exceed) return;
    for (std::size_t c = 0; c < t.size(); ++c) {
      if (t.gap[c] >= 0) continue;
      const Index i = t.i[c], j = t.j[c];
      const double r = t.walls() ? p.radius[i] : std::min(p.radius[i], p.radius[j]);
      if (-t.gap[c] <= g.max_overlap_fraction * r) continue;
      const std::string other = t.walls() ? "wall " + domain.walls[j].name : fmt::format("particle {}", p.id[j]);
      throw NumericalError(
          fmt::format("overlap of {:.3g} radii between particle {} and {} at step {}", -t.gap[c] / r, p.id[i], other, ctx.step),
          fmt::format("step {} (t = {:g} s): contact between particle {} (radius {:g} m) and {}: overlap {:g} m = {:.3g} x the "
                      "smaller radius (guard: {:g}); normal force {:g} N, normal relative velocity {:g} m/s.\nlikely cause: the "
                      "contact is too soft for the impact speed or load, or the time step is too large; suggested time step <= {:.3g} s "
                      "(or raise guards.max_overlap_fraction if this is intended)",
                      ctx.step, ctx.time, p.id[i], p.radius[i], other, -t.gap[c], -t.gap[c] / r, g.max_overlap_fraction,
                      t.normal_force(c), t.relative_velocity[c].dot(t.normal[c]), suggest()));
    }
  };
  overlap_check(pairs, pair_over != 0);
  overlap_check(walls, overlap_may_exceed(walls));
  if (g.leave_domain && has_box_) {
    double rmax = 0;
    for (double r : p.radius) rmax = std::max(rmax, r);
    for (std::size_t i = 0; i < p.owned(); ++i)
      for (int a = 0; a < 3; ++a) {
        if (domain.periodic[a]) continue;
        const double x = p.position[i][a];
        if (x >= domain.box.lo[a] - 2 * rmax && x <= domain.box.hi[a] + 2 * rmax) continue;
        throw NumericalError(
            fmt::format("particle {} left the domain at step {}", p.id[i], ctx.step),
            fmt::format("step {} (t = {:g} s): particle {} is at {} = {:g} m, outside the domain box [{:g}, {:g}] m by more than one "
                        "diameter; velocity [{:g}, {:g}, {:g}] m/s.\nlikely cause: a wall let it through (time step too large for the "
                        "wall contact: suggested <= {:.3g} s) or an open box; set guards.leave_domain: false if particles may leave",
                        ctx.step, ctx.time, p.id[i], "xyz"[a], x, domain.box.lo[a], domain.box.hi[a], p.velocity[i][0],
                        p.velocity[i][1], p.velocity[i][2], suggest()));
      }
  }
  // Kinetic energy that jumps by orders of magnitude within one window, with no wall moving
  // and no body force, is the signature of an explicit update past its stability limit.
  const double ke = kinetic::sum_in_order(chunks_);
  bool driven = body_force_;
  for (auto& w : domain.walls) driven = driven || !w.velocity.isZero(0.0);
  const double floor = g.energy_floor > 0 ? g.energy_floor : 1e-12 * std::max(1.0, peak_kinetic_energy_);
  if (!driven && last_guard_kinetic_energy_ > floor && ke > g.energy_growth_factor * last_guard_kinetic_energy_) {
    Index worst = 0;
    for (std::size_t i = 1; i < p.owned(); ++i)
      if (p.velocity[i].squaredNorm() > p.velocity[worst].squaredNorm()) worst = static_cast<Index>(i);
    throw NumericalError(
        fmt::format("kinetic energy grew {:.3g}-fold in {} steps without a source, at step {}", ke / last_guard_kinetic_energy_,
                    g.check_every, ctx.step),
        fmt::format("step {} (t = {:g} s): kinetic energy {:g} J, {} steps earlier {:g} J (guard: x{:g}); fastest particle {} at "
                    "{:g} m/s.\nlikely cause: the time step {:g} s exceeds a stability bound; suggested time step <= {:.3g} s",
                    ctx.step, ctx.time, ke, g.check_every, last_guard_kinetic_energy_, g.energy_growth_factor, p.id[worst],
                    p.velocity[worst].norm(), ctx.dt, suggest()));
  }
  last_guard_kinetic_energy_ = ke;
  peak_kinetic_energy_ = std::max(peak_kinetic_energy_, ke);
}

// A contact whose omega0·dt is beyond what the integrator can hold undamped gains energy at
// every step it lasts: a collision of two or three steps can leave with hundreds of times its
// energy before the energy guard sees a trend, so this runs every step — but only when the
// lightest possible pair could be beyond the limit (a forced time step), at no cost otherwise.
void Guards::check_contact_stability(const Context& ctx, const std::function<double()>& suggested_dt) const {
  const auto& particles = ctx.particles;
  double stiffness = 0, damping_ratio = 0;
  for (auto* law : ctx.interactions) {
    stiffness += law->normal_stiffness();
    damping_ratio += law->normal_damping_ratio();
  }
  if (stiffness <= 0) return;
  const double limit = ctx.integrator->stable_omega_dt(damping_ratio);
  // omega0 dt > limit  <=>  reduced mass < k dt^2 / limit^2
  const double unstable_below = stiffness * ctx.dt * ctx.dt / (limit * limit);
  if (unstable_below <= lightest_reduced_mass_) return;
  const double suggest = suggested_dt();
  auto check = [&](const ContactTable& t) {
    for (std::size_t c = 0; c < t.size(); ++c) {
      if (t.gap[c] >= 0 || t.reduced_mass[c] >= unstable_below || !(t.reduced_mass[c] > 0)) continue;
      const double omega_dt = std::sqrt(stiffness / t.reduced_mass[c]) * ctx.dt;
      const Index i = t.i[c], j = t.j[c];
      const std::string other = t.walls() ? "wall " + ctx.domain.walls[j].name : fmt::format("particle {}", particles.id[j]);
      throw NumericalError(
          fmt::format("contact between particle {} and {} is beyond the integrator's stability limit at step {}",
                      particles.id[i], other, ctx.step),
          fmt::format("step {} (t = {:g} s): contact between particle {} (radius {:g} m) and {}: normal stiffness {:g} N/m on a "
                      "reduced mass {:g} kg gives omega0 dt = {:.3g} at dt = {:g} s, beyond {:.3g}, the largest {} integrates without "
                      "growth at alpha_n = {:g}; overlap {:g} m, normal force {:g} N.\nlikely cause: the time step was forced past the advisor's bound "
                      "(--force); suggested time step <= {:.3g} s (guards.contact_stability: false turns this check off)",
                      ctx.step, ctx.time, particles.id[i], particles.radius[i], other, stiffness, t.reduced_mass[c],
                      omega_dt, ctx.dt, limit, ctx.integrator->type(), damping_ratio, -t.gap[c], t.normal_force(c),
                      std::min(suggest, 0.5 * limit / std::sqrt(stiffness / t.reduced_mass[c]))));
    }
  };
  check(ctx.pairs);
  check(ctx.wall_contacts);
}

}  // namespace granframe
