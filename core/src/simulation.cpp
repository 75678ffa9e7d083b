// The step loop: phases in the published order, stages with their end conditions, observer
// triggers, series, progress and the results file. No physics lives here.
#include "simulation.hpp"
#include "pair_geometry.hpp"
#include "pair_scatter.hpp"

#include <granframe/simd.hpp>

#include <granframe/lightest_pair.hpp>
#include <granframe/snapshot.hpp>
#include <granframe/version.hpp>

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace granframe {

// ---------------------------------------------------------------------------------------
// Built-in components: what every scene may use without naming a plugin.
namespace {

class Gravity final : public Component {
 public:
  static void declare(Declaration& d) {
    d.summary("Uniform body acceleration (the scene's top-level `gravity:` key).");
    d.vec3("acceleration").unit("m/s^2").doc("body acceleration vector").def(Vec3(0, 0, -9.81));
  }
  void configure(const Params& p) override { g_ = p.vec3("acceleration"); }
  PhaseMask phases() const override { return phase_bit(Phase::post_force); }
  void run(Phase, Context& ctx) override {
    auto& p = ctx.particles;
    for (std::size_t i = 0; i < p.owned(); ++i) p.force[i] += p.mass[i] * g_;
  }

 private:
  Vec3 g_ = Vec3::Zero();
};

}  // namespace

void register_builtin_components(Registry& registry) {
  registry.set_current_plugin("core");
  registry.add<Gravity>("body/gravity", Kind::boundary);
}

namespace {
using pair_geometry::GhostCursor;
using pair_geometry::row_geometry;
using pair_geometry::RowOutputs;
using pair_geometry::store_row_geometry;
using pair_scatter::pair_load;
using pair_scatter::PairForceColumns;
using pair_scatter::PairLoad;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

PairForceColumns force_columns(const ContactTable& t) {
  return {t.active.data(), t.fn_contact.data(), t.fn_cohesion.data(), reinterpret_cast<const double*>(t.normal.data()),
          reinterpret_cast<const double*>(t.ft.data()), t.gap.data()};
}

// Software prefetch of the spheres j that the pair loops read (or add to) at random, some rows
// ahead, once those per-sphere arrays outgrow the core's L2: then each j is a miss to L3 or DRAM,
// and a tight loop has too few of them in flight. Measured (docs/performance.md, seventh round):
// at 216 000 spheres the geometry 16.7 -> 13.7 ms and the scatter 10.3 -> 6.7-7.0 ms per step;
// at 8000 spheres, whose arrays fit, the geometry's prefetches cost 3-7 %, so they are off there.
// The AVX-512 geometry alike (thirteenth round): 9.4 -> 6.7 ms at 216 000, +13 % at 8000 if forced.
constexpr std::size_t kPrefetchRows = 32, kVectorPrefetchRows = 16;
std::size_t l2_bytes() {
  static const std::size_t size = [] {
    const long s = sysconf(_SC_LEVEL2_CACHE_SIZE);
    return s > 0 ? static_cast<std::size_t>(s) : std::size_t{1} << 20;
  }();
  return size;
}
// Prefetch distance (rows) for a loop whose random reads of sphere j touch `bytes_per_sphere`;
// `forced`: RunOptions::prefetch.
std::size_t prefetch_rows(int forced, std::size_t spheres, std::size_t bytes_per_sphere) {
  if (forced >= 0) return forced ? kPrefetchRows : 0;
  return spheres * bytes_per_sphere > l2_bytes() ? kPrefetchRows : 0;
}

}  // namespace

std::atomic<int>& Simulation::interrupt_flag() {
  static std::atomic<int> flag{0};
  return flag;
}

// ---------------------------------------------------------------------------------------
Simulation::Simulation(Scene scene, Registry& registry, RunOptions options, std::shared_ptr<spdlog::logger> log)
    : scene_(std::move(scene)), registry_(registry), options_(std::move(options)), log_(std::move(log)),
      rng_(scene_.seed) {
  ctx_.reset(new Context{particles_, pairs_, wall_contacts_, domain_, events_, *log_, scene_.materials, rng_, stage_, 0.0, 0.0, 0, 1, {}, {}});
  ctx_->threads = options_.threads;
  omp_set_num_threads(options_.threads);  // one thread unless asked: results and timings stay comparable
  ctx_->scene_dir = std::filesystem::path(scene_.file).parent_path().string();
  tty_ = isatty(fileno(stderr));
}

Simulation::~Simulation() = default;

void Simulation::make_component(const ComponentSpec& spec, std::unique_ptr<Component>& out) {
  out = spec.info->make();
  out->set_identity(spec.type, spec.name);
  out->configure(spec.params);
}

Component* Simulation::component(const std::string& name) {
  for (auto& [n, c] : named_) if (n == name) return c;
  for (auto& c : owned_) if (c->name() == name || c->type() == name) return c.get();
  return nullptr;
}

void Simulation::make_components() {
  // Components in scene order; within a phase they run in this order.
  auto take = [&](const ComponentSpec& spec) -> Component* {
    std::unique_ptr<Component> c;
    make_component(spec, c);
    owned_.push_back(std::move(c));
    return owned_.back().get();
  };
  domain_.periodic = scene_.periodic;
  if (scene_.has_box) domain_.box = scene_.box;
  for (auto& src : scene_.particles)
    if (src.generator) named_.push_back({src.generator->name, take(*src.generator)});
  for (auto& b : scene_.boundaries) {
    boundaries_.push_back(take(b));
    named_.push_back({b.name, boundaries_.back()});
  }
  if (scene_.gravity) {
    ComponentSpec g;
    g.info = registry_.find("body/gravity");
    g.type = g.name = "body/gravity";
    g.params.set("acceleration", *scene_.gravity);
    named_.push_back({"gravity", take(g)});
  }
  integrator_ = dynamic_cast<Integrator*>(take(scene_.integrator));
  named_.push_back({"integrator", integrator_});
  for (auto& spec : scene_.interactions) {
    auto* law = dynamic_cast<Interaction*>(take(spec));
    law->acts_on_walls = spec.walls.value_or(law->default_walls());
    if (!spec.between.empty()) {
      const int nm = static_cast<int>(scene_.materials.size());
      law->n_materials = nm;
      law->material_filter.assign(nm * nm, 0);
      const int a = ctx_->material_index(spec.between[0]), b = ctx_->material_index(spec.between[1]);
      if (a < 0 || b < 0) throw UsageError(spec.path + ": between names an unknown material");
      law->material_filter[a * nm + b] = law->material_filter[b * nm + a] = 1;
    }
    interactions_.push_back(law);
    named_.push_back({spec.name, law});
  }
  if (scene_.liquid) {
    liquid_ = take(*scene_.liquid);
    named_.push_back({"liquid", liquid_});
  }
  for (auto& spec : scene_.observers) {
    auto* o = dynamic_cast<Observer*>(take(spec));
    observers_.push_back({o, &spec, spec.trigger.every_time, false});
    named_.push_back({spec.name, o});
  }
  for (auto& st : scene_.stages) conditions_.push_back(st.condition ? dynamic_cast<Condition*>(take(*st.condition)) : nullptr);

  ctx_->dt = integrator_->dt();
  ctx_->integrator = integrator_;
  ctx_->interactions = std::span<Interaction* const>(interactions_.data(), interactions_.size());
  for (auto& c : owned_) {
    const PhaseMask m = c->phases();
    for (int p = 0; p < static_cast<int>(Phase::count); ++p)
      if (m & (PhaseMask(1) << p)) schedule_[p].push_back(c.get());
  }
  t_neighbour_ = timers_.slot("(kernel) neighbour check and rebuild");
  t_geometry_ = timers_.slot("(kernel) contact geometry");
  t_assembly_ = timers_.slot("(kernel) force assembly");
  t_events_ = timers_.slot("(kernel) contact events");
  t_reset_ = timers_.slot("(kernel) force and contact reset");
  t_output_ = timers_.slot("(kernel) series, checks, flushes, checkpoints, progress");
  for (auto& c : owned_)
    timer_of_[c.get()] = timers_.slot(c->type() + (c->name() != c->type() ? " '" + c->name() + "'" : ""));
  for (auto& slot : observers_)
    for (auto& ev : slot.spec->trigger.on) {
      ObserverSlot* s = &slot;
      events_.subscribe(ev, [s](const Event&) { s->event_pending = true; });
    }
}

void Simulation::default_box() {
  if (scene_.has_box || particles_.size() == 0) return;
  Box b{particles_.position[0], particles_.position[0]};
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    b.lo = b.lo.cwiseMin(particles_.position[i] - Vec3::Constant(particles_.radius[i]));
    b.hi = b.hi.cwiseMax(particles_.position[i] + Vec3::Constant(particles_.radius[i]));
  }
  domain_.box = b;
}

void Simulation::build() {
  make_components();
  const bool resuming = !options_.resume.empty();
  if (resuming) load_checkpoint_particles(options_.resume);
  else generate_particles();
  default_box();
  // A resumed run keeps the checkpoint's order: it continues bit for bit.
  if (!resuming) sort_particles_spatially();
  for (auto& c : owned_) c->setup(*ctx_);
  if (resuming) load_checkpoint_state(options_.resume);
  if (scene_.skin < 0) {
    double rmin = std::numeric_limits<double>::infinity();
    for (double r : particles_.radius) rmin = std::min(rmin, r);
    neighbours_.set_skin(std::isfinite(rmin) ? 0.2 * rmin : 0.0);
  } else {
    neighbours_.set_skin(scene_.skin);
  }
  neighbour_phase(true);
  // The first integrate_first reads "the previous step's forces": give it those of the initial
  // state (a checkpoint restores its own). With F = 0 there, every scheme misses a kick and any
  // loaded start (gravity, initial overlaps, damping on initial velocities) is first order in
  // dt (docs/numerics.md, tests/laws/test_integrators.cpp).
  if (!resuming) {
    ctx_->initial_forces = true;
    particles_.clear_forces();
    run_phase(Phase::pre_force);
    interaction_phase();
    run_phase(Phase::post_force);
    ctx_->initial_forces = false;
  }
  lightest_reduced_mass_ = lightest_pair(particles_).reduced_mass;
  last_guard_kinetic_energy_ = peak_kinetic_energy_ = kinetic_energy();
  // The timer table times the steps only (LAMMPS's loop time likewise excludes its set-up, which
  // computes the first forces): at 64 000 spheres this first evaluation's geometry, faulting in
  // every contact column, took 49 ms against 3.4 ms in a step, and was counted as a step.
  for (double t : timers_.seconds) setup_seconds_ += t;
  timers_.reset();
  timed_from_step_ = ctx_->step;
  built_ = true;
}

// Particles in Morton (Z-curve) order of a grid one largest diameter wide, once before the
// first step: spatial neighbours become memory neighbours, so the pair loops find particle j
// in cache (measured: docs/performance.md). Only for large systems: small scenes keep the
// order in which their particles were listed, which tests and users index by.
void Simulation::sort_particles_spatially() {
  constexpr std::size_t kSortMinParticles = 4096;
  auto& p = particles_;
  const std::size_t n = p.size();
  if (n < kSortMinParticles || p.owned() != n) return;
  Vec3 lo = p.position[0], hi = lo;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    lo = lo.cwiseMin(p.position[i]);
    hi = hi.cwiseMax(p.position[i]);
    rmax = std::max(rmax, p.radius[i]);
  }
  if (!lo.allFinite() || !hi.allFinite() || !(rmax > 0)) return;
  constexpr int kBits = 21;  // 3 x 21 bits in one 64-bit code
  const double cell = std::max(2.0 * rmax, (hi - lo).maxCoeff() / double((1 << kBits) - 1));
  auto spread = [](std::uint64_t v) {  // bit k of v goes to bit 3k
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  std::vector<std::pair<std::uint64_t, Index>> code(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t m = 0;
    for (int a = 0; a < 3; ++a) m |= spread(static_cast<std::uint64_t>((p.position[i][a] - lo[a]) / cell)) << a;
    code[i] = {m, static_cast<Index>(i)};
  }
  std::sort(code.begin(), code.end());
  std::vector<Index> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = code[k].second;
  p.permute(order);
}

void Simulation::generate_particles() {
  std::size_t g = 0;
  for (auto& src : scene_.particles) {
    if (src.add) {
      const auto& a = *src.add;
      const int m = ctx_->material_index(a.material);
      particles_.add(a.position, a.radius, scene_.materials[m].density, m, a.velocity, a.angular_velocity,
                     a.fixed ? kFixed : 0);
    } else {
      // Generators are the first components made, in the order of the particle list.
      auto* gen = dynamic_cast<Generator*>(owned_[g++].get());
      gen->generate(*ctx_);
    }
  }
  if (particles_.size() == 0) throw UsageError(scene_.file + ": particles: the sources produced no particle");
}

// ---------------------------------------------------------------------------------------
double Simulation::interaction_range() const {
  double r = 0;
  for (auto* law : interactions_) r = std::max(r, law->range(*ctx_));
  return r;
}

void Simulation::neighbour_phase(bool force_rebuild) {
  const double range = interaction_range();
  range_ = range;
  if (!force_rebuild && !neighbours_.needs_rebuild(particles_, domain_, range)) return;
  // Wrap into the periodic box only here, so image shifts stay valid between builds.
  const Vec3 L = domain_.box.length();
  for (int a = 0; a < 3; ++a) {
    if (!domain_.periodic[a]) continue;
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      double& x = particles_.position[i][a];
      x -= L[a] * std::floor((x - domain_.box.lo[a]) / L[a]);
      if (x >= domain_.box.hi[a]) x -= L[a];
    }
  }
  neighbours_.build(particles_, domain_, range, candidates_, wall_candidates_);
  pairs_.rebuild(candidates_, particles_);
  wall_contacts_.rebuild(wall_candidates_, particles_);
  plan_assembly();
}

// Every candidate pair gets its gap, normal and relative velocity, also beyond the laws' range
// (docs/step.md, contacts.hpp): a branch on the gap was mispredicted for a third
// of the candidates of a dense packing, which cost more than the arithmetic it skipped, and with
// every row defined the laws can run branch-free too (docs/performance.md). The pairs' reduced
// masses are constant and filled at the rebuild (plan_assembly). The loop works on raw
// arrays (Vec3 is three contiguous doubles) so that the compiler keeps every base pointer in a
// register instead of reloading it after each store.
void Simulation::compute_geometry(ContactTable& t) {
  const auto& p = particles_;
  const std::size_t n = t.size();
  const Vec3 L = domain_.box.length();
  if (!t.walls()) {
    const double* __restrict x = reinterpret_cast<const double*>(p.position.data());
    const double* __restrict v = reinterpret_cast<const double*>(p.velocity.data());
    const double* __restrict w = reinterpret_cast<const double*>(p.angular_velocity.data());
    const double* __restrict radius = p.radius.data();
    const Index* __restrict ti = t.i.data();
    const Index* __restrict tj = t.j.data();
    const std::array<std::int8_t, 3>* __restrict shift = t.shift.data();
    const RowOutputs out{t.gap.data(),
                         t.active.data(),
                         reinterpret_cast<double*>(t.normal.data()),
                         reinterpret_cast<double*>(t.relative_velocity.data()),
                         clear_columns_ & Interaction::fn_contact_column ? t.fn_contact.data() : nullptr,
                         clear_columns_ & Interaction::fn_cohesion_column ? t.fn_cohesion.data() : nullptr,
                         clear_columns_ & Interaction::ft_column ? reinterpret_cast<double*>(t.ft.data()) : nullptr};
    const double Lx = L[0], Ly = L[1], Lz = L[2];
    const pair_geometry::RowInputs in{x, v, w, radius, ti, tj, shift, Lx, Ly, Lz};
    const simd::Level level = simd::level();
    if (level == simd::Level::baseline) {
      // Without AVX2 the staging of the block kernel costs more than two-wide vectors save.
#pragma omp parallel for schedule(static) if (n > 4096)
      for (std::size_t c = 0; c < n; ++c) {
        pair_geometry::one_row(in, out, c, nullptr);
        pair_geometry::clear_forces(out, c, c + 1);
      }
      return;
    }
    // Per block: j's rows (read at random) gathered into local arrays, scalar; then the block's
    // arithmetic at once, vectorised by simd.hpp (the square root and division bound the per-row
    // loop). `ghost`: where a row names another share's sphere j (several threads), j's position,
    // velocity and spin come from the packed copy its owner made (its ghost record,
    // plan_assembly), taken in row order through the cursor.
    // Rows ahead whose sphere j is prefetched: position, velocity, spin, radius (80 B a sphere).
    const std::size_t ahead = prefetch_rows(options_.prefetch, p.size(), 80);
    // [own_begin, own_end): the spheres of the block's share, the only ones prefetched (another
    // share's sphere comes from its ghost record; touching its lines would pull them over).
    // A template parameter: the test in the staging loop, even never taken, slowed it by 6 %.
    auto block = [=]<bool Prefetch>(std::size_t b, std::size_t e, GhostCursor* ghost, std::size_t own_begin,
                                    std::size_t own_end) {
      constexpr std::size_t B = simd::kBlock;
      // d = x_j - x_i (+ image shift), dv = v_j - v_i, and both spheres' radii and spins
      double d[3][B], dv[3][B], wi[3][B], wj[3][B], ri[B], rj[B];
      const std::size_t m = e - b;
      const pair_geometry::RowInputs rows = in;  // kept in registers, not read through the closure
      for (std::size_t k = 0; k < m; ++k) {
        const std::size_t c = b + k, i = ti[c], j = tj[c];
        if (Prefetch && c + ahead < n) {
          const std::size_t later = tj[c + ahead];
          if (later - own_begin < own_end - own_begin) {
            __builtin_prefetch(x + 3 * later);
            __builtin_prefetch(v + 3 * later);
            __builtin_prefetch(w + 3 * later);
            __builtin_prefetch(radius + later);
          }
        }
        const double *xj = x + 3 * j, *vj = v + 3 * j, *wsj = w + 3 * j;
        if (ghost && ghost->at < ghost->end && ghost->row[ghost->at] == c) {
          xj = ghost->copy + 9 * ghost->ghost[ghost->at++];
          vj = xj + 3;
          wsj = xj + 6;
        }
        pair_geometry::separation(rows, c, xj, d[0][k], d[1][k], d[2][k]);
        for (int a = 0; a < 3; ++a) {
          dv[a][k] = vj[a] - v[3 * i + a];
          wi[a][k] = w[3 * i + a];
          wj[a][k] = wsj[a];
        }
        ri[k] = radius[i];
        rj[k] = radius[j];
      }
      // A local copy of the closure's pointers: stored through directly, they would be reloaded
      // from the closure after every store, which keeps the loop scalar.
      const RowOutputs o = out;
      for (std::size_t k = 0; k < m; ++k)
        store_row_geometry(b + k,
                           row_geometry(d[0][k], d[1][k], d[2][k], ri[k], rj[k], dv[0][k], dv[1][k], dv[2][k], wi[0][k],
                                        wi[1][k], wi[2][k], wj[0][k], wj[1][k], wj[2][k]),
                           o);
      // The rows' force slots cleared for the laws to fill: ContactTable::begin_step's work for
      // the pair table, in this pass instead of one more over 41 bytes a row.
      pair_geometry::clear_forces(o, b, e);
    };
    // At AVX-512, the rows eight at a time in registers (pair_geometry_avx512.cpp), without the
    // staging: faster at every N measured, prefetching or not (docs/performance.md, ninth round).
    const bool vector_rows = level == simd::Level::avx512;
    // Its loop is faster than the staging loop's: j's lines are wanted sooner (measured best at
    // 16 rows, 64 slower than none: docs/performance.md, thirteenth round).
    const std::size_t vector_ahead = ahead ? kVectorPrefetchRows : 0;
    const int shares = static_cast<int>(share_sphere_.size()) - 1;
    if (shares <= 1 || planned_generation_ != t.generation()) {
      const std::size_t spheres = p.size();
      simd::for_blocks(level, 0, n, 4096, [=](std::size_t b, std::size_t e) {
        if (vector_rows) pair_geometry::rows_avx512(in, out, b, e, nullptr, {vector_ahead, n, 0, spheres});
        else if (ahead) block.template operator()<true>(b, e, nullptr, 0, spheres);
        else block.template operator()<false>(b, e, nullptr, 0, spheres);
      });
      return;
    }
    // Several shares: each thread first copies the position, velocity and spin of its spheres
    // that other shares' rows name into one packed record each (a ghost); then computes its own
    // share's rows (those of the force assembly), reading other shares' spheres only from
    // those copies: a few contiguous lines move between the cores instead of each sphere's
    // lines, which the owner would then have to take back before moving the sphere.
    ghost_copy_.resize(9 * ghost_sphere_.size());
    double* copy = ghost_copy_.data();
    const std::uint32_t* ghost_sphere = ghost_sphere_.data();
#pragma omp parallel num_threads(shares)
    {
      const int nt = omp_get_num_threads();
      for (int k = omp_get_thread_num(); k < shares; k += nt)
        for (std::uint32_t g = ghost_start_[k]; g < ghost_start_[k + 1]; ++g) {
          const std::size_t i = ghost_sphere[g];
          for (int a = 0; a < 3; ++a) {
            copy[9 * g + a] = x[3 * i + a];
            copy[9 * g + 3 + a] = v[3 * i + a];
            copy[9 * g + 6 + a] = w[3 * i + a];
          }
        }
#pragma omp barrier
      for (int k = omp_get_thread_num(); k < shares; k += nt) {
        GhostCursor cursor{handover_row_.data(), ghost_of_handover_.data(), handover_start_[k], handover_start_[k + 1], copy};
        for (std::size_t b = share_row_[k]; b < share_row_[k + 1]; b += simd::kBlock) {
          const std::size_t e = std::min(share_row_[k + 1], b + simd::kBlock);
          const std::size_t own_begin = share_sphere_[k], own_end = share_sphere_[k + 1];
          if (vector_rows) {
            pair_geometry::rows_avx512(in, out, b, e, &cursor, {vector_ahead, share_row_[k + 1], own_begin, own_end});
            continue;
          }
          simd::run(level, [&] {
            if (ahead) block.template operator()<true>(b, e, &cursor, own_begin, own_end);
            else block.template operator()<false>(b, e, &cursor, own_begin, own_end);
          });
        }
      }
    }
  } else {
    for (std::size_t c = 0; c < n; ++c) {
      const Index i = t.i[c];
      const Wall& w = domain_.walls[t.j[c]];
      const Vec3 n_ij = -w.normal;
      const double gap = (p.position[i] - w.point).dot(w.normal) - p.radius[i];
      t.gap[c] = gap;
      t.normal[c] = n_ij;
      t.relative_velocity[c] = w.velocity - p.velocity[i] - p.angular_velocity[i].cross(branch_i(p.radius[i], gap, n_ij));
      t.reduced_mass[c] = p.mass[i];
      t.active[c] = gap < 0;
    }
  }
}

// Forces reach the particles by a scatter in table order (each row added to both of its
// spheres), split among the threads by spheres: thread t owns a contiguous share of spheres and
// the pair rows whose i is in it (the table is sorted by i). A sphere's force is summed in the
// same order for any thread count, which is what makes the results bit-identical: first the rows
// of earlier shares that name it as j, then its own share's rows, then later shares' rows, each
// group in table order, i.e. exactly the order of the one-thread scatter. The rows of other
// shares are listed per sphere here, at each rebuild; they are the only data a thread reads
// from another's rows (6 % of the rows for 8000 spheres on two threads), where the per-sphere
// gather this replaces read every contact's columns at random (docs/performance.md, fifth round).
void Simulation::plan_assembly() {
  const std::size_t np = particles_.size(), nc = pairs_.size();
  planned_generation_ = pairs_.generation();
  // Constant between rebuilds: filled once here for every entry rather than at every step.
  {
    std::vector<double> inv_mass(np);
    for (std::size_t i = 0; i < np; ++i) inv_mass[i] = 1.0 / particles_.mass[i];
    for (std::size_t c = 0; c < nc; ++c)
      pairs_.reduced_mass[c] = 1.0 / (inv_mass[pairs_.i[c]] + inv_mass[pairs_.j[c]]);
  }
  // Shares need the table sorted by i (ContactTable::rebuild sorts it; a remapped one may not be).
  const bool by_i = std::is_sorted(pairs_.i.begin(), pairs_.i.end());
  const int shares = np > 2048 && by_i ? std::max(1, omp_get_max_threads()) : 1;
  // The shares are those of simd::for_blocks over the spheres (static schedule of blocks, as the
  // integrator runs), so the thread that sums a sphere's force is the one that then moves it.
  const std::size_t blocks = (np + simd::kBlock - 1) / simd::kBlock;
  share_sphere_.assign(shares + 1, np);
  share_row_.assign(shares + 1, nc);
  const auto& split = options_.thread_split;
  const bool imposed = !split.empty() && split.size() + 1 == static_cast<std::size_t>(shares);
  for (int t = 0; t < shares; ++t) {
    const std::size_t q = blocks / shares, r = blocks % shares;
    std::size_t first_block = t * q + std::min<std::size_t>(t, r);
    if (imposed && t > 0)  // whole blocks, at least one per share
      first_block = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(split[t - 1] * double(blocks))),
                                            static_cast<std::size_t>(t), blocks - static_cast<std::size_t>(shares - t));
    share_sphere_[t] = std::min(np, first_block * simd::kBlock);
    share_row_[t] = static_cast<std::size_t>(
        std::lower_bound(pairs_.i.begin(), pairs_.i.end(), static_cast<Index>(share_sphere_[t])) - pairs_.i.begin());
  }
  pairs_.thread_rows.clear();
  if (shares > 1) pairs_.thread_rows = share_row_;
  if (shares == 1) {
    for (auto* v : {&foreign_start_, &foreign_row_, &handover_row_, &handover_slot_, &ghost_sphere_, &ghost_start_,
                    &ghost_of_handover_})
      std::vector<std::uint32_t>().swap(*v);
    std::vector<double>().swap(handover_load_);
    std::vector<std::uint8_t>().swap(handover_active_);
    return;
  }
  // The rows that name another share's sphere, visited share by share in table order: that
  // order is each share's outgoing (hand-over) list, and per named sphere its foreign list.
  auto for_each_foreign = [&](auto&& f) {
    for (int t = 0; t < shares; ++t)
      for (std::size_t c = share_row_[t]; c < share_row_[t + 1]; ++c) {
        const std::size_t j = pairs_.j[c];
        if (j < share_sphere_[t] || j >= share_sphere_[t + 1]) f(t, j, c);
      }
  };
  foreign_start_.assign(np + 1, 0);
  handover_start_.assign(shares + 1, 0);
  for_each_foreign([&](int t, std::size_t j, std::size_t) {
    ++foreign_start_[j + 1];
    ++handover_start_[t + 1];
  });
  for (std::size_t k = 0; k < np; ++k) foreign_start_[k + 1] += foreign_start_[k];
  for (int t = 0; t < shares; ++t) handover_start_[t + 1] += handover_start_[t];
  const std::size_t n = foreign_start_[np];
  foreign_row_.resize(n);
  handover_row_.resize(n);
  handover_slot_.resize(n);
  std::vector<std::uint32_t> fill(foreign_start_.begin(), foreign_start_.end() - 1);
  std::size_t next = 0;
  for_each_foreign([&](int, std::size_t j, std::size_t c) {
    handover_row_[next] = static_cast<std::uint32_t>(c);
    handover_slot_[next++] = fill[j];
    foreign_row_[fill[j]++] = static_cast<std::uint32_t>(c);
  });
  // Ghost records: one per sphere that other shares' rows name, grouped by owner share.
  std::vector<std::uint32_t> ghost_of_sphere(np, 0);
  ghost_sphere_.clear();
  ghost_start_.assign(shares + 1, 0);
  for (int t = 0; t < shares; ++t) {
    ghost_start_[t] = static_cast<std::uint32_t>(ghost_sphere_.size());
    for (std::size_t i = share_sphere_[t]; i < share_sphere_[t + 1]; ++i)
      if (foreign_start_[i + 1] > foreign_start_[i]) {
        ghost_of_sphere[i] = static_cast<std::uint32_t>(ghost_sphere_.size());
        ghost_sphere_.push_back(static_cast<std::uint32_t>(i));
      }
  }
  ghost_start_[shares] = static_cast<std::uint32_t>(ghost_sphere_.size());
  ghost_of_handover_.resize(n);
  for (std::size_t k = 0; k < n; ++k) ghost_of_handover_[k] = ghost_of_sphere[pairs_.j[handover_row_[k]]];
  handover_load_.resize(6 * foreign_row_.size());
  handover_active_.resize(foreign_row_.size());
}

void Simulation::assemble_forces() {
  scatter_forces();
  assemble_wall_forces();
}

namespace {
// One thread share of the scatter (plan_assembly). Foreign = false for a single share, whose
// spheres are all its own: no foreign lists, no owner test. Plain pointer parameters, not a
// closure, so that the compiler knows the sums' stores alias nothing it reads.
struct ShareSpan {
  std::size_t sphere_begin, sphere_end, row_begin, row_end;
  const std::uint32_t *named_begin, *named_end;  // its spheres that other shares' rows name, ascending
};
// The hand-over between shares: an outgoing row's load on its j sphere, as the j side of the
// loop in scatter_share computes it, packed into the slot of the receiver's foreign list.
struct Handover {
  const std::uint32_t *start, *row, *slot;  // per share: outgoing rows (table order) and slots
  const std::uint32_t *foreign_start, *foreign_row;  // per sphere: incoming rows, table order
  double* load;                                      // 6 per slot
  std::uint8_t* active;                              // per slot
};

void pack_handover(int share, const Handover& h, const PairForceColumns& cols, const Index* __restrict tj,
                   const double* __restrict radius) {
  double* __restrict load = h.load;
  std::uint8_t* __restrict active = h.active;
  for (std::uint32_t k = h.start[share]; k < h.start[share + 1]; ++k) {
    const std::size_t c = h.row[k], f = h.slot[k];
    active[f] = cols.active[c];
    if (!cols.active[c]) continue;
    const PairLoad l = pair_load(cols, c);
    const double arm_j = radius[tj[c]] + 0.5 * cols.gap[c];
    double* s = load + 6 * f;
    s[0] = -1.0 * l.fx;
    s[1] = -1.0 * l.fy;
    s[2] = -1.0 * l.fz;
    s[3] = arm_j * l.qx;
    s[4] = arm_j * l.qy;
    s[5] = arm_j * l.qz;
  }
}

template <bool Foreign, bool Prefetch>
void scatter_share(const ShareSpan& span, const PairForceColumns& cols, const Index* __restrict ti, const Index* __restrict tj,
                   const double* __restrict radius, const Handover& h, double* __restrict sum, double* __restrict pf,
                   double* __restrict pt, std::size_t ahead, bool wide, bool set, bool zeroed) {
  const std::size_t p0 = span.sphere_begin, p1 = span.sphere_end, r0 = span.row_begin, r1 = span.row_end;
  const std::uint32_t* __restrict foreign_start = h.foreign_start;
  const std::uint32_t* __restrict foreign_row = h.foreign_row;
  const double* __restrict load = h.load;
  const std::uint8_t* __restrict load_active = h.active;
  // A packed load added to a sum: the same additions, in the same order, as adding the row here.
  auto add_handed_over = [&](double* __restrict s, std::size_t f) {
    for (int a = 0; a < 6; ++a) s[a] += load[6 * f + a];
  };
  // Earlier shares' rows first (a foreign list is in table order). Only the spheres that other
  // shares' rows name have a foreign list: visited through their list rather than by a test per
  // sphere (assembly at 2 threads -5 %: docs/performance.md, tenth round).
  // `zeroed`: the last scatter left the sums at 0 as it read them out (below), which saves a
  // pass of stores over 48 B a sphere.
  if (!zeroed)
    for (std::size_t i = p0; i < p1; ++i) {
      double* s = sum + 6 * i;
      s[0] = s[1] = s[2] = s[3] = s[4] = s[5] = 0.0;
    }
  if constexpr (Foreign)
    for (const std::uint32_t* named = span.named_begin; named != span.named_end; ++named) {
      const std::size_t i = *named;
      for (std::uint32_t f = foreign_start[i]; f < foreign_start[i + 1] && foreign_row[f] < r0; ++f)
        if (load_active[f]) add_handed_over(sum + 6 * i, f);
    }
  if (wide) {
    pair_scatter::scatter_rows_avx512(cols, ti, tj, radius, sum, r0, r1, p0, p1, Foreign, Prefetch ? ahead : 0);
  } else {
    for (std::size_t c = r0; c < r1; ++c) {
      if (Prefetch && c + ahead < r1) {  // the sum a later row adds to, for writing, and its radius
        const std::size_t later = tj[c + ahead];
        if (!Foreign || (later >= p0 && later < p1)) {
          __builtin_prefetch(sum + 6 * later, 1);
          __builtin_prefetch(sum + 6 * later + 5, 1);
          __builtin_prefetch(radius + later);
        }
      }
      pair_scatter::add_row(cols, ti, tj, radius, sum, c, p0, p1, Foreign);
    }
  }
  if constexpr (Foreign)  // later shares' rows last
    for (const std::uint32_t* named = span.named_begin; named != span.named_end; ++named) {
      const std::size_t i = *named;
      for (std::uint32_t f = foreign_start[i]; f < foreign_start[i + 1]; ++f)
        if (foreign_row[f] >= r1 && load_active[f]) add_handed_over(sum + 6 * i, f);
    }
  // `set`: the forces were not cleared (nothing wrote them this step): 0.0 + s, the same bits.
  if (set)
    for (std::size_t i = p0; i < p1; ++i) {
      double* s = sum + 6 * i;
      for (int a = 0; a < 3; ++a) {
        pf[3 * i + a] = 0.0 + s[a];
        pt[3 * i + a] = 0.0 + s[3 + a];
      }
      s[0] = s[1] = s[2] = s[3] = s[4] = s[5] = 0.0;
    }
  else
    for (std::size_t i = p0; i < p1; ++i) {
      double* s = sum + 6 * i;
      pf[3 * i] += s[0];
      pf[3 * i + 1] += s[1];
      pf[3 * i + 2] += s[2];
      pt[3 * i] += s[3];
      pt[3 * i + 1] += s[4];
      pt[3 * i + 2] += s[5];
      s[0] = s[1] = s[2] = s[3] = s[4] = s[5] = 0.0;
    }
}
}  // namespace

void Simulation::scatter_forces() {
  auto& p = particles_;
  auto& t = pairs_;
  // Every sum a scatter adds to belongs to a share, whose sums it sets back to 0 as it reads
  // them out: between scatters of one plan the array holds zeros (new elements too).
  const bool zeroed = sums_zeroed_;
  sums_zeroed_ = !share_sphere_.empty() && share_sphere_.back() == p.size();
  scatter_sum_.resize(6 * p.size());
  PairForceColumns cols = force_columns(t);
  cols.cohesion_zero = (zero_columns_ & Interaction::fn_cohesion_column) != 0;
  double* pf = reinterpret_cast<double*>(p.force.data());
  double* pt = reinterpret_cast<double*>(p.torque.data());
  const int shares = static_cast<int>(share_sphere_.size()) - 1;
  auto span = [&](int k) {
    const std::uint32_t* named = ghost_sphere_.data();
    return shares == 1 ? ShareSpan{share_sphere_[k], share_sphere_[k + 1], share_row_[k], share_row_[k + 1], nullptr, nullptr}
                       : ShareSpan{share_sphere_[k], share_sphere_[k + 1], share_row_[k], share_row_[k + 1],
                                   named + ghost_start_[k], named + ghost_start_[k + 1]};
  };
  const Handover h{handover_start_.data(), handover_row_.data(),  handover_slot_.data(),  foreign_start_.data(),
                   foreign_row_.data(),    handover_load_.data(), handover_active_.data()};
  // Rows ahead whose sphere j's sum and radius are prefetched (56 B a sphere).
  const std::size_t ahead = prefetch_rows(options_.prefetch, p.size(), 56);
  // At AVX-512 the rows' loads eight at a time in vectors (pair_scatter_avx512.cpp): faster at
  // every N measured (docs/performance.md, ninth round).
  const bool wide = simd::level() == simd::Level::avx512;
  // The shares cover every sphere of the plan; a sphere added since has no share: then the
  // forces are cleared here after all.
  const bool set = scatter_sets_forces_ && !share_sphere_.empty() && share_sphere_.back() == p.size();
  if (scatter_sets_forces_ && !set) particles_.clear_forces();
  const bool capture = capture_events_;
  if (capture) share_events_.resize(shares);
  events_captured_ = capture;
  captured_generation_ = t.generation();
  if (shares == 1) {
    // A template parameter: the test in the loop, even never taken, cost 10 % of the scatter.
    if (ahead) scatter_share<false, true>(span(0), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, ahead, wide, set, zeroed);
    else scatter_share<false, false>(span(0), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, 0, wide, set, zeroed);
    if (capture) capture_share_events(0);
    return;
  }
  // Should the runtime give fewer threads than planned, a thread takes several shares: same sums.
  // The rows that name another share's sphere are handed over packed, so that a thread reads a
  // few contiguous lines written by the other core rather than a line of each of the row's
  // columns (on this machine a line moving between cores costs more than the row's arithmetic).
#pragma omp parallel num_threads(shares)
  {
    const int n = omp_get_num_threads();
    for (int k = omp_get_thread_num(); k < shares; k += n) pack_handover(k, h, cols, t.j.data(), p.radius.data());
#pragma omp barrier
    for (int k = omp_get_thread_num(); k < shares; k += n) {
      if (ahead) scatter_share<true, true>(span(k), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, ahead, wide, set, zeroed);
      else scatter_share<true, false>(span(k), cols, t.i.data(), t.j.data(), p.radius.data(), h, scatter_sum_.data(), pf, pt, 0, wide, set, zeroed);
      if (capture) capture_share_events(k);
    }
  }
}

// The made and broken contacts among a share's rows, by the thread that owns them, while its
// rows' `active` flags are in its cache: read on the main thread after the step, half of them
// came over from the other core (the events' slot, 3.4 us of a 2-thread step, cost the step
// about 4 %: docs/performance.md, tenth and eleventh rounds). was_active is brought up to date
// here, which ContactTable::end_step would do after the contact_events phase: no component
// between the two changes `active` without `was_active` (ContactTable).
void Simulation::capture_share_events(int share) {
  ShareEvents& ev = share_events_[share];
  ev.made.clear();
  ev.broken.clear();
  pairs_.changed_rows(share_row_[share], share_row_[share + 1], ev.made, ev.broken, true);
}

// The pair table's events of this step: the shares' captures in share order (ascending rows,
// as ContactTable::detect_events lists them), or the table's own comparison.
void Simulation::detect_pair_events() {
  // A component that rebuilt the table after the interaction phase (none does: the liquid
  // rebuilds in contact_events, after this): its rows are compared anew, which misses the rows
  // captured before the rebuild (their was_active is already up to date).
  if (events_captured_ && captured_generation_ != pairs_.generation()) events_captured_ = false;
  if (!events_captured_) {
    pairs_.detect_events();
    return;
  }
  pairs_.made.clear();
  pairs_.broken.clear();
  for (const ShareEvents& ev : share_events_) {
    pairs_.made.insert(pairs_.made.end(), ev.made.begin(), ev.made.end());
    pairs_.broken.insert(pairs_.broken.end(), ev.broken.begin(), ev.broken.end());
  }
}

void Simulation::assemble_wall_forces() {
  auto& p = particles_;
  auto& w = wall_contacts_;
  for (std::size_t c = 0; c < w.size(); ++c) {
    if (!w.active[c]) continue;
    const Index i = w.i[c];
    const Vec3 f_i = -(w.fn_contact[c] + w.fn_cohesion[c]) * w.normal[c] + w.ft[c];
    p.force[i] += f_i;
    p.torque[i] += branch_i(p.radius[i], w.gap[c], w.normal[c]).cross(w.ft[c]);
    domain_.walls[w.j[c]].force -= f_i;
  }
}

void Simulation::interaction_phase() {
  // The pair table's force slots are cleared by compute_geometry, in its pass, those that a
  // law writes and does not take whole (plan_force_columns).
  auto t0 = Clock::now();
  wall_contacts_.begin_step();
  timers_.add(t_reset_, since(t0));
  for (auto& w : domain_.walls) w.force.setZero();
  t0 = Clock::now();
  // A component may rebuild the table between neighbour builds (the liquid adds its bonds).
  if (planned_generation_ != pairs_.generation()) plan_assembly();
  absorb_laws();
  plan_force_columns();
  compute_geometry(pairs_);
  compute_geometry(wall_contacts_);
  timers_.add(t_geometry_, since(t0));
  for (std::size_t k = 0; k < interactions_.size(); ++k) {
    Interaction* law = interactions_[k];
    t0 = Clock::now();
    ContactBatch b{pairs_, 0, pairs_.size(), false};
    if (!absorbed_[k]) law->compute(*ctx_, b);
    if (law->acts_on_walls && wall_contacts_.size() > 0) {
      ContactBatch bw{wall_contacts_, 0, wall_contacts_.size(), true};
      law->compute(*ctx_, bw);
    }
    timers_.add(timer_of_[law], since(t0));
  }
  t0 = Clock::now();
  assemble_forces();
  timers_.add(t_assembly_, since(t0));
}

// Which laws a later law computes in its own pass over the pair table this step
// (Interaction::absorb); asked every step, as a stage may change what the laws say.
void Simulation::absorb_laws() {
  const std::size_t n = interactions_.size();
  absorbs_.assign(n, 0);
  absorbed_.assign(n, 0);
  absorbs_logged_.resize(n, 0);
  for (std::size_t k = 1; k < n && k < 64; ++k) {
    const std::uint64_t mask = interactions_[k]->absorb(*ctx_, std::span<Interaction* const>(interactions_.data(), k)) &
                               ((std::uint64_t{1} << k) - 1);
    absorbs_[k] = mask;
    for (std::size_t e = 0; e < k; ++e)
      if (mask >> e & 1) absorbed_[e] = 1;
    if (mask == absorbs_logged_[k]) continue;
    absorbs_logged_[k] = mask;
    std::string who;
    for (std::size_t e = 0; e < k; ++e)
      if (mask >> e & 1) {
        if (!who.empty()) who += ", ";
        who += interactions_[e]->type();
      }
    if (mask) log_->info("{} computes {} in its own pass over the pair table (the same forces; their rows of the timer table count only wall contacts)", interactions_[k]->type(), who);
    else log_->info("{} no longer computes the laws before it in its own pass", interactions_[k]->type());
  }
  // A law absorbed by one that is itself absorbed would not run at all.
  for (std::size_t k = 0; k < n; ++k)
    if (absorbed_[k] && absorbs_[k]) throw std::logic_error(interactions_[k]->type() + " both absorbs earlier laws and is absorbed");
}

// Which of the pair table's force columns the geometry clears this step: those whose first
// writer among the laws that run (in stack order) does not take them whole
// (Interaction::take_force_columns), and, once after each rebuild, those that no law writes.
// Clearing is a pass of stores over 40 bytes a row; a law that sets every row anyway saves it
// (docs/performance.md, eleventh round).
void Simulation::plan_force_columns() {
  unsigned written = 0, clear = 0;
  for (std::size_t k = 0; k < interactions_.size(); ++k) {
    if (absorbed_[k]) continue;  // its absorber's force_columns() speaks for it
    Interaction* law = interactions_[k];
    const unsigned writes = law->force_columns() & Interaction::all_force_columns;
    const unsigned first = writes & ~written;
    const unsigned taken = first ? law->take_force_columns(*ctx_, first) & first : 0u;
    clear |= first & ~taken;
    written |= writes;
  }
  const unsigned unwritten = Interaction::all_force_columns & ~written;
  if (zero_generation_ != pairs_.generation()) zero_columns_ = 0;
  zero_columns_ &= unwritten;  // a column some law writes now no longer holds 0
  clear |= unwritten & ~zero_columns_;
  zero_columns_ |= unwritten;  // cleared by this step's geometry, or already
  zero_generation_ = pairs_.generation();
  clear_columns_ = clear;
}

void Simulation::run_phase(Phase phase) {
  for (auto* c : schedule_[static_cast<int>(phase)]) {
    const auto t0 = Clock::now();
    c->run(phase, *ctx_);
    timers_.add(timer_of_[c], since(t0));
  }
}

std::string TimerTable::report(std::int64_t steps, std::size_t particles) const {
  double total = 0;
  for (double s : seconds) total += s;
  std::vector<std::size_t> order(names.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return seconds[a] > seconds[b]; });
  std::string r = fmt::format("time per part over {} steps ({:.3g} s measured, {:.3g} s per particle-step):\n", steps, total,
                              steps > 0 && particles > 0 ? total / (double(steps) * particles) : 0.0);
  for (auto k : order) {
    if (calls[k] == 0) continue;
    r += fmt::format("  {:>6.1f} %  {:>10.4f} s  {:>9.2f} us/step  {}\n", total > 0 ? 100 * seconds[k] / total : 0.0, seconds[k],
                     steps > 0 ? 1e6 * seconds[k] / steps : 0.0, names[k]);
  }
  return r;
}

// One step, in the order published in docs/step.md.
void Simulation::step() {
  run_phase(Phase::pre_step);
  run_phase(Phase::integrate_first);
  auto t0 = Clock::now();
  neighbour_phase();
  timers_.add(t_neighbour_, since(t0));
  t0 = Clock::now();
  // With nothing in pre_force, the scatter is the first to write the spheres' forces: it sets
  // them instead of adding to cleared ones (scatter_forces).
  // Both flags hold for this step's interaction phase only, even if a law throws in it: an
  // interaction phase outside a step (the set-up's) clears the forces and leaves the events to
  // the table's own comparison.
  struct StepFlags {
    bool &capture, &set;
    ~StepFlags() { capture = set = false; }
  } step_flags{capture_events_, scatter_sets_forces_};
  scatter_sets_forces_ = schedule_[static_cast<int>(Phase::pre_force)].empty();
  if (!scatter_sets_forces_) particles_.clear_forces();
  timers_.add(t_reset_, since(t0));
  run_phase(Phase::pre_force);
  capture_events_ = true;
  interaction_phase();
  capture_events_ = scatter_sets_forces_ = false;
  run_phase(Phase::post_force);
  run_phase(Phase::integrate_second);
  t0 = Clock::now();
  detect_pair_events();
  wall_contacts_.detect_events();
  timers_.add(t_events_, since(t0));
  run_phase(Phase::contact_events);
  t0 = Clock::now();
  if (!events_captured_) pairs_.end_step();  // else was_active is already active
  events_captured_ = false;
  wall_contacts_.end_step();
  timers_.add(t_events_, since(t0));
  run_phase(Phase::post_step);
  ctx_->time += ctx_->dt;
  ctx_->step += 1;
  t0 = Clock::now();
  const double observed_before = observed_seconds_;
  after_step();
  // The observers fired in it have their own slots (fire_observer).
  timers_.add(t_output_, since(t0) - (observed_seconds_ - observed_before));
}

// Summed per fixed chunk of spheres, then the chunks in order: the same bits for any thread
// count, and each thread reads the spheres it moves (one thread reading them all, every
// guard check and series row, made them travel between the cores).
namespace {
constexpr std::size_t kKineticChunk = 1024;
std::size_t kinetic_chunk_count(const ParticleStore& p) { return (p.owned() + kKineticChunk - 1) / kKineticChunk; }
double chunk_kinetic_energy(const ParticleStore& p, std::size_t k) {
  double e = 0;
  for (std::size_t i = k * kKineticChunk; i < std::min(p.owned(), (k + 1) * kKineticChunk); ++i)
    e += 0.5 * p.mass[i] * p.velocity[i].squaredNorm() + 0.5 * p.inertia[i] * p.angular_velocity[i].squaredNorm();
  return e;
}
// The chunks' partial sums in chunk order (kinetic_energy, check_guards).
double sum_in_order(const std::vector<double>& partial) {
  double e = 0;
  for (double v : partial) e += v;
  return e;
}
}  // namespace

double Simulation::kinetic_energy() const {
  const std::size_t chunks = kinetic_chunk_count(particles_);
  kinetic_chunks_.assign(chunks, 0.0);
  double* partial = kinetic_chunks_.data();
#pragma omp parallel for schedule(static) if (particles_.owned() > 4096)
  for (std::size_t k = 0; k < chunks; ++k) partial[k] = chunk_kinetic_energy(particles_, k);
  return sum_in_order(kinetic_chunks_);
}

// Half the tightest stability bound (a margin for the largest pair) or the tightest accuracy
// bound, whichever is smaller.
double Simulation::suggested_dt() const {
  double bound = std::numeric_limits<double>::infinity();
  for (auto& b : timestep_bounds()) bound = std::min(bound, b.stability ? 0.5 * b.dt_max : b.dt_max);
  return std::isfinite(bound) ? bound : 0.5 * ctx_->dt;
}

// Run-time guards (docs/guards.md). Each throws NumericalError with a diagnosis naming the
// step, the particles and contact involved, the values, the likely cause and a time step.
void Simulation::check_guards() {
  const auto& g = scene_.guards;
  const auto& p = particles_;
  // Only for the diagnosis: asking every component for its bound is not free (a capillary law
  // walks its bridges), so it is asked once a guard has tripped, not at every check.
  auto suggest = [this] { return suggested_dt(); };
  // Fast paths, exact: one pass that only tells whether any value is non-finite (an integer OR
  // of comparisons, which vectorises), and one that tells whether any overlap can exceed its
  // guard (not while every overlap is within the guard of the smallest radius); the rows are
  // walked for the diagnosis only when one says so. The walks cost 2.5 % of a dry step.
  // The scans and the kinetic energy's partial sums run in one parallel region (each of its
  // own was a region, six a check), each thread over the spheres and pair rows it owns (the
  // kernel's shares, ContactTable::thread_rows): one thread reading the other's spheres would
  // make them travel between the cores and back every check (docs/performance.md, tenth round).
  const std::size_t np = p.owned(), n_pairs = pairs_.size();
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
  const int shares = static_cast<int>(share_sphere_.size()) - 1;
  const bool owned_split = shares > 1 && planned_generation_ == pairs_.generation() && share_sphere_.back() == np &&
                           share_row_.back() == n_pairs;
  const std::size_t chunks = kinetic_chunk_count(p);
  kinetic_chunks_.assign(chunks, 0.0);
  double* kinetic_partial = kinetic_chunks_.data();
  const double* columns[4] = {reinterpret_cast<const double*>(p.position.data()), reinterpret_cast<const double*>(p.velocity.data()),
                              reinterpret_cast<const double*>(p.force.data()),
                              reinterpret_cast<const double*>(p.angular_velocity.data())};
  const double* pair_gap = pairs_.gap.data();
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
      s0 = share_sphere_[me], s1 = share_sphere_[me + 1], r0 = share_row_[me], r1 = share_row_[me + 1];
    } else {
      equal_part(np, s0, s1);
      equal_part(n_pairs, r0, r1);
    }
    for (const double* v : columns)
      for (std::size_t k = 3 * s0; k < 3 * s1; ++k) bad |= !(std::fabs(v[k]) <= std::numeric_limits<double>::max());
    for (std::size_t c = r0; c < r1; ++c) pair_over |= !(-pair_gap[c] <= overlap_limit);  // NaN gaps too
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < chunks; ++k) kinetic_partial[k] = chunk_kinetic_energy(p, k);
  }
  const bool scan_particles = bad != 0;
  for (std::size_t i = 0; scan_particles && i < p.owned(); ++i) {
    if (p.position[i].allFinite() && p.velocity[i].allFinite() && p.force[i].allFinite() &&
        p.angular_velocity[i].allFinite())
      continue;
    throw NumericalError(
        fmt::format("non-finite state of particle {} at step {}", p.id[i], ctx_->step),
        fmt::format("step {} (t = {:g} s): particle id {} (radius {:g} m) has position [{:g}, {:g}, {:g}], velocity [{:g}, {:g}, {:g}], "
                    "force [{:g}, {:g}, {:g}].\nlikely cause: the time step {:g} s is too large for the stiffest law, or a huge "
                    "initial overlap; suggested time step <= {:.3g} s",
                    ctx_->step, ctx_->time, p.id[i], p.radius[i], p.position[i][0], p.position[i][1], p.position[i][2],
                    p.velocity[i][0], p.velocity[i][1], p.velocity[i][2], p.force[i][0], p.force[i][1], p.force[i][2], ctx_->dt,
                    suggest()));
  }
  auto overlap_check = [&](const ContactTable& t, bool may_exceed) {
    if (!may_exceed) return;
    for (std::size_t c = 0; c < t.size(); ++c) {
      if (t.gap[c] >= 0) continue;
      const Index i = t.i[c], j = t.j[c];
      const double r = t.walls() ? p.radius[i] : std::min(p.radius[i], p.radius[j]);
      if (-t.gap[c] <= g.max_overlap_fraction * r) continue;
      const std::string other = t.walls() ? "wall " + domain_.walls[j].name : fmt::format("particle {}", p.id[j]);
      throw NumericalError(
          fmt::format("overlap of {:.3g} radii between particle {} and {} at step {}", -t.gap[c] / r, p.id[i], other, ctx_->step),
          fmt::format("step {} (t = {:g} s): contact between particle {} (radius {:g} m) and {}: overlap {:g} m = {:.3g} x the "
                      "smaller radius (guard: {:g}); normal force {:g} N, normal relative velocity {:g} m/s.\nlikely cause: the "
                      "contact is too soft for the impact speed or load, or the time step is too large; suggested time step <= {:.3g} s "
                      "(or raise guards.max_overlap_fraction if this is intended)",
                      ctx_->step, ctx_->time, p.id[i], p.radius[i], other, -t.gap[c], -t.gap[c] / r, g.max_overlap_fraction,
                      t.normal_force(c), t.relative_velocity[c].dot(t.normal[c]), suggest()));
    }
  };
  overlap_check(pairs_, pair_over != 0);
  overlap_check(wall_contacts_, overlap_may_exceed(wall_contacts_));
  if (g.leave_domain && scene_.has_box) {
    double rmax = 0;
    for (double r : p.radius) rmax = std::max(rmax, r);
    for (std::size_t i = 0; i < p.owned(); ++i)
      for (int a = 0; a < 3; ++a) {
        if (domain_.periodic[a]) continue;
        const double x = p.position[i][a];
        if (x >= domain_.box.lo[a] - 2 * rmax && x <= domain_.box.hi[a] + 2 * rmax) continue;
        throw NumericalError(
            fmt::format("particle {} left the domain at step {}", p.id[i], ctx_->step),
            fmt::format("step {} (t = {:g} s): particle {} is at {} = {:g} m, outside the domain box [{:g}, {:g}] m by more than one "
                        "diameter; velocity [{:g}, {:g}, {:g}] m/s.\nlikely cause: a wall let it through (time step too large for the "
                        "wall contact: suggested <= {:.3g} s) or an open box; set guards.leave_domain: false if particles may leave",
                        ctx_->step, ctx_->time, p.id[i], "xyz"[a], x, domain_.box.lo[a], domain_.box.hi[a], p.velocity[i][0],
                        p.velocity[i][1], p.velocity[i][2], suggest()));
      }
  }
  // Kinetic energy that jumps by orders of magnitude within one window, with no wall moving
  // and no body force, is the signature of an explicit update past its stability limit.
  const double ke = sum_in_order(kinetic_chunks_);
  bool driven = scene_.gravity.has_value();
  for (auto& w : domain_.walls) driven = driven || !w.velocity.isZero(0.0);
  const double floor = g.energy_floor > 0 ? g.energy_floor : 1e-12 * std::max(1.0, peak_kinetic_energy_);
  if (!driven && last_guard_kinetic_energy_ > floor && ke > g.energy_growth_factor * last_guard_kinetic_energy_) {
    Index worst = 0;
    for (std::size_t i = 1; i < p.owned(); ++i)
      if (p.velocity[i].squaredNorm() > p.velocity[worst].squaredNorm()) worst = static_cast<Index>(i);
    throw NumericalError(
        fmt::format("kinetic energy grew {:.3g}-fold in {} steps without a source, at step {}", ke / last_guard_kinetic_energy_,
                    g.check_every, ctx_->step),
        fmt::format("step {} (t = {:g} s): kinetic energy {:g} J, {} steps earlier {:g} J (guard: x{:g}); fastest particle {} at "
                    "{:g} m/s.\nlikely cause: the time step {:g} s exceeds a stability bound; suggested time step <= {:.3g} s",
                    ctx_->step, ctx_->time, ke, g.check_every, last_guard_kinetic_energy_, g.energy_growth_factor, p.id[worst],
                    p.velocity[worst].norm(), ctx_->dt, suggest()));
  }
  last_guard_kinetic_energy_ = ke;
  peak_kinetic_energy_ = std::max(peak_kinetic_energy_, ke);
}

// A contact whose omega0·dt is beyond what the integrator can hold undamped gains energy at
// every step it lasts: a collision of two or three steps can leave with hundreds of times its
// energy before the energy guard sees a trend, so this runs every step — but only when the
// lightest possible pair could be beyond the limit (a forced time step), at no cost otherwise.
void Simulation::check_contact_stability() const {
  double stiffness = 0, damping_ratio = 0;
  for (auto* law : interactions_) {
    stiffness += law->normal_stiffness();
    damping_ratio += law->normal_damping_ratio();
  }
  if (stiffness <= 0) return;
  const double limit = integrator_->stable_omega_dt(damping_ratio);
  // omega0 dt > limit  <=>  reduced mass < k dt^2 / limit^2
  const double unstable_below = stiffness * ctx_->dt * ctx_->dt / (limit * limit);
  if (unstable_below <= lightest_reduced_mass_) return;
  const double suggest = suggested_dt();
  auto check = [&](const ContactTable& t) {
    for (std::size_t c = 0; c < t.size(); ++c) {
      if (t.gap[c] >= 0 || t.reduced_mass[c] >= unstable_below || !(t.reduced_mass[c] > 0)) continue;
      const double omega_dt = std::sqrt(stiffness / t.reduced_mass[c]) * ctx_->dt;
      const Index i = t.i[c], j = t.j[c];
      const std::string other = t.walls() ? "wall " + domain_.walls[j].name : fmt::format("particle {}", particles_.id[j]);
      throw NumericalError(
          fmt::format("contact between particle {} and {} is beyond the integrator's stability limit at step {}",
                      particles_.id[i], other, ctx_->step),
          fmt::format("step {} (t = {:g} s): contact between particle {} (radius {:g} m) and {}: normal stiffness {:g} N/m on a "
                      "reduced mass {:g} kg gives omega0 dt = {:.3g} at dt = {:g} s, beyond {:.3g}, the largest {} integrates without "
                      "growth at alpha_n = {:g}; overlap {:g} m, normal force {:g} N.\nlikely cause: the time step was forced past the advisor's bound "
                      "(--force); suggested time step <= {:.3g} s (guards.contact_stability: false turns this check off)",
                      ctx_->step, ctx_->time, particles_.id[i], particles_.radius[i], other, stiffness, t.reduced_mass[c],
                      omega_dt, ctx_->dt, limit, integrator_->type(), damping_ratio, -t.gap[c], t.normal_force(c),
                      std::min(suggest, 0.5 * limit / std::sqrt(stiffness / t.reduced_mass[c]))));
    }
  };
  check(pairs_);
  check(wall_contacts_);
}

void Simulation::after_step() {
  events_.clear_emitted();
  if (scene_.guards.contact_stability) check_contact_stability();
  if (ctx_->step % scene_.guards.check_every == 0) check_guards();
  if (results_ && ctx_->step % scene_.output.series_every == 0) record_series();
  for (auto& s : observers_) {
    const auto& t = s.spec->trigger;
    bool fire = s.event_pending;
    if (t.every > 0 && ctx_->step % t.every == 0) fire = true;
    if (t.every_time > 0 && ctx_->time >= s.next_time - 1e-9 * ctx_->dt) {
      fire = true;
      while (s.next_time <= ctx_->time + 1e-9 * ctx_->dt) s.next_time += t.every_time;
    }
    s.event_pending = false;
    if (fire) fire_observer(s);
  }
  const auto now = std::chrono::steady_clock::now();
  const bool flush_due = (scene_.output.flush_every > 0 && ctx_->step % scene_.output.flush_every == 0) ||
                         std::chrono::duration<double>(now - last_flush_).count() > scene_.output.flush_every_s;
  if (results_ && flush_due) {
    results_->flush();
    last_flush_ = now;
  }
  if (results_ && std::chrono::duration<double>(now - last_checkpoint_).count() > scene_.output.checkpoint_every_s) {
    write_checkpoint(checkpoint_path());
    last_checkpoint_ = now;
  }
  if (options_.progress) progress();
}

namespace {
class RowSink final : public SeriesSink {
 public:
  std::vector<std::pair<std::string, double>> row;
  void put(const std::string& name, double v) override { row.emplace_back(name, v); }
};
}  // namespace

void Simulation::record_series() {
  RowSink sink;
  sink.put("time", ctx_->time);
  sink.put("step", static_cast<double>(ctx_->step));
  sink.put("kinetic_energy", kinetic_energy());
  const double n_active = static_cast<double>(pairs_.active_count());
  sink.put("n_contacts", n_active);
  sink.put("coordination", particles_.owned() ? 2.0 * n_active / particles_.owned() : 0.0);
  sink.put("n_wall_contacts", static_cast<double>(wall_contacts_.active_count()));
  for (auto& c : owned_) c->series(*ctx_, sink);
  results_->append_series(sink.row);
}

void Simulation::fire_observer(ObserverSlot& s) {
  if (!results_) return;
  const auto t0 = Clock::now();
  auto out = results_->observer_output(s.spec->name, ctx_->step);
  s.observer->observe(*ctx_, *out);
  const double seconds = since(t0);
  timers_.add(timer_of_[s.observer], seconds);
  observed_seconds_ += seconds;
}

void Simulation::fire_observers(const std::string& at) {
  for (auto& s : observers_)
    if (std::find(s.spec->trigger.at.begin(), s.spec->trigger.at.end(), at) != s.spec->trigger.at.end())
      fire_observer(s);
}

void Simulation::progress(bool final) {
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_progress_).count();
  const double period = tty_ ? 0.5 : scene_.output.progress_every_s * 5;
  if (!final && since < period) return;
  const double elapsed = std::chrono::duration<double>(now - wall_start_).count();
  const double rate = since > 0 ? (ctx_->step - progress_step_) / since : 0;
  const StageSpec& st = scene_.stages[stage_.index];
  std::string eta;
  if (rate > 0) {
    double remaining = -1;
    if (st.steps > 0) remaining = double(stage_.start_step + st.steps - ctx_->step) / rate;
    else if (st.time > 0) remaining = (stage_.start_time + st.time - ctx_->time) / ctx_->dt / rate;
    if (remaining >= 0) eta = fmt::format("  ETA {:.0f} s", remaining);
  }
  std::string line = fmt::format("[{}] step {} t={:.4g} s  {:.0f} steps/s  {:.3g} particle-steps/s  Ek={:.3e} J  contacts={}  wall {:.0f} s",
                                 stage_.name, ctx_->step, ctx_->time, rate, rate * particles_.owned(), kinetic_energy(),
                                 pairs_.active_count(), elapsed) + eta;
  if (tty_) fmt::print(stderr, "\r\033[K{}{}", line, final ? "\n" : "");
  else fmt::print(stderr, "{}\n", line);
  std::fflush(stderr);
  last_progress_ = now;
  progress_step_ = ctx_->step;
}

// ---------------------------------------------------------------------------------------
ComponentSpec* Simulation::spec_for(const ParamOverride& o) {
  if (o.section == "integrator") return &scene_.integrator;
  if (o.section == "liquid") return scene_.liquid ? &*scene_.liquid : nullptr;
  if (o.section == "interactions") return &scene_.interactions[o.index];
  if (o.section == "boundaries") return &scene_.boundaries[o.index];
  if (o.section == "observers") return &scene_.observers[o.index];
  return nullptr;
}

Component* Simulation::instance_for(const ParamOverride& o) {
  if (o.section == "integrator") return integrator_;
  if (o.section == "liquid") return liquid_;
  if (o.section == "interactions") return interactions_[o.index];
  if (o.section == "observers") return observers_[o.index].observer;
  if (o.section == "boundaries") return boundaries_[o.index];
  return nullptr;
}

// A stage's `set:` lasts for the stage: values are swapped in at its start and back at its end.
void Simulation::apply_overrides(const std::vector<ParamOverride>& set) {
  for (auto& o : set) {
    ComponentSpec* spec = spec_for(o);
    Component* c = instance_for(o);
    if (!spec || !c) continue;
    spec->params.set(o.param, o.value);
    c->configure(spec->params);
    log_->info("stage '{}': {} = {}", stage_.name, o.path, spec->info->declaration.find(o.param)->value_text(o.value));
  }
  // A stage may `set: {integrator.dt: ...}`: the clock and every law reading ctx.dt follow.
  ctx_->dt = integrator_->dt();
}

int Simulation::run_stage(std::size_t k) {
  StageSpec& st = scene_.stages[k];
  // A resumed stage keeps its start (from the checkpoint) and does not repeat its actions.
  const bool continuing = resumed_ && k == resume_stage_ && resume_stage_started_;
  stage_started_ = true;
  stage_.name = st.name;
  stage_.index = static_cast<int>(k);
  if (!continuing) {
    stage_.start_time = ctx_->time;
    stage_.start_step = ctx_->step;
  }
  // Remember what `set:` replaces so the stage's values last only for the stage.
  std::vector<ParamOverride> saved;
  for (auto& o : st.set) {
    ParamOverride back = o;
    back.value = spec_for(o)->params.value(o.param);
    saved.push_back(back);
  }
  apply_overrides(st.set);
  for (auto& act : continuing ? std::vector<std::string>{} : st.actions) {
    const std::string who = act.substr(0, act.rfind('.')), what = act.substr(act.rfind('.') + 1);
    Component* c = component(who);
    if (!c) throw UsageError("action '" + act + "': no component '" + who + "'");
    auto names = c->actions();
    if (std::find(names.begin(), names.end(), what) == names.end())
      throw UsageError(fmt::format("action '{}': {} has no action '{}' (it has: {})", act, c->type(), what,
                                   names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", "))));
    log_->info("stage '{}': action {}", st.name, act);
    c->action(what, *ctx_);
  }
  log_->info("stage '{}' begins at step {} (t = {:g} s)", st.name, ctx_->step, ctx_->time);
  events_.emit(Event{"stage_start", {{"stage", double(k)}}});
  Condition* cond = conditions_[k];
  bool event_seen = false;
  if (!st.event.empty()) events_.subscribe(st.event, [&event_seen](const Event&) { event_seen = true; });
  const double tol = 1e-9 * ctx_->dt;
  int status = kExitOk;
  while (true) {
    const double t_stage = ctx_->time - stage_.start_time;
    const std::int64_t n_stage = ctx_->step - stage_.start_step;
    if (st.time > 0 && t_stage >= st.time - tol) break;
    if (st.steps > 0 && n_stage >= st.steps) break;
    if (event_seen) break;
    if (cond && n_stage > 0 && cond->satisfied(*ctx_)) {
      log_->info("stage '{}': condition {} met at step {} (t = {:g} s)", st.name, cond->type(), ctx_->step, ctx_->time);
      break;
    }
    if ((st.max_time > 0 && t_stage >= st.max_time - tol) || (st.max_steps > 0 && n_stage >= st.max_steps)) {
      const std::string limit = st.max_time > 0 ? fmt::format("max_time = {:g} s", st.max_time) : fmt::format("max_steps = {}", st.max_steps);
      if (st.continue_at_limit) {
        // The scene accepts the state at the limit: note it where the results are read, and go on.
        log_->warn("stage '{}' reached its limit ({}) before its end condition was met; on_limit: continue, so the run goes on", st.name, limit);
        if (results_) results_->stage_limit_note(st.name, limit, ctx_->step, ctx_->time);
        break;
      }
      log_->error("stage '{}' reached its limit ({}) before its end condition was met", st.name, limit);
      status = kExitLimit;
      break;
    }
    if (interrupt_flag().load() || ctx_->step == options_.stop_at_step) {
      status = kExitInterrupted;
      break;
    }
    step();
  }
  if (status != kExitInterrupted) {
    fire_observers("stage_end");
    events_.emit(Event{"stage_end", {{"stage", double(k)}}});
  }
  // A checkpoint at every stage end (and on interruption): the place to resume or branch from.
  if (results_) {
    const StageInfo current = stage_;
    if (status == kExitOk && k + 1 < scene_.stages.size()) {
      // Resuming from here starts the next stage afresh, actions included.
      stage_ = StageInfo{scene_.stages[k + 1].name, static_cast<int>(k + 1), ctx_->time, ctx_->step};
      stage_started_ = false;
    }
    write_checkpoint(checkpoint_path());
    stage_ = current;
    stage_started_ = true;
  }
  apply_overrides(saved);
  return status;
}

int Simulation::run_stages() {
  if (!built_) build();
  wall_start_ = last_flush_ = last_progress_ = last_checkpoint_ = std::chrono::steady_clock::now();
  progress_step_ = ctx_->step;
  last_guard_kinetic_energy_ = peak_kinetic_energy_ = kinetic_energy();
  if (!resumed_) fire_observers("start");
  int status = kExitOk;
  for (std::size_t k = resume_stage_; k < scene_.stages.size() && status == kExitOk; ++k) status = run_stage(k);
  if (status == kExitOk) fire_observers("end");
  if (options_.progress) progress(true);
  return status;
}

std::string Simulation::output_dir() const {
  return options_.output_dir.empty() ? "out/" + scene_.name : options_.output_dir;
}

int Simulation::run() {
  if (!built_) build();
  check_timestep();
  if (options_.write_output && resumed_) {
    std::filesystem::create_directories(output_dir());
    open_results_for_resume();
  } else if (options_.write_output) {
    std::filesystem::create_directories(output_dir());
    results_ = std::make_unique<Results>(output_dir() + "/results.h5");
    std::string plugins;
    for (auto& l : scene_.libraries_loaded) plugins += (plugins.empty() ? "" : ", ") + l;
    results_->set_meta({{"granframe_version", GRANFRAME_VERSION},
                        {"scene_yaml", scene_.text_as_run},
                        {"scene_file", scene_.file},
                        {"plugins", plugins},
                        {"command_line", options_.command_line},
                        {"build", GRANFRAME_BUILD_FINGERPRINT},
                        {"vector_level", simd::name(simd::level())}},
                       {{"seed", static_cast<std::int64_t>(scene_.seed)}, {"threads", options_.threads},
                        {"n_particles", static_cast<std::int64_t>(particles_.owned())}});
    record_series();
  }
  // Readable from the first step on: a SIGKILL before the first scheduled flush leaves a file too.
  if (results_) results_->flush();
  int status = kExitOk;
  try {
    status = run_stages();
  } catch (const NumericalError& e) {
    if (options_.progress && tty_) fmt::print(stderr, "\n");
    log_->error("the simulation was stopped: {}\n{}", e.what(), e.diagnosis);
    if (results_) {
      results_->diagnostics(e.what(), e.diagnosis, ctx_->step, ctx_->time);
      results_->close();
    }
    return kExitUnstable;
  }
  if (results_) {
    if (status == kExitLimit)
      results_->diagnostics("stage limit reached", "stage '" + stage_.name + "' reached its limit before its end condition", ctx_->step, ctx_->time);
    if (status == kExitInterrupted)
      results_->diagnostics("interrupted", "interrupted by a signal", ctx_->step, ctx_->time);
    h5::Group prof = results_->root().group("profile");
    prof.set_attr("report", timers_.report(ctx_->step - timed_from_step_, particles_.owned()));
    std::vector<double> secs = timers_.seconds;
    prof.write("seconds", std::span<const double>(secs), {secs.size()});
    std::string names;
    for (auto& n : timers_.names) names += n + "\n";
    prof.write_string("names", names);
    results_->close();
    log_->info("results written to {}/results.h5", output_dir());
  }
  const auto& ns = neighbours_.stats();
  log_->info("neighbour search: {} builds, {} candidate pairs ({:.2f} per particle), {} interacting pairs, {} wall contacts",
             ns.builds, pairs_.size(), 2.0 * pairs_.size() / std::max<std::size_t>(1, particles_.owned()),
             pairs_.active_count(), wall_contacts_.active_count());
  if (share_sphere_.size() > 2)  // what the threads exchange each step (docs/performance.md, fifth round)
    log_->info("thread shares: {}, {} pair rows naming another share's sphere (force hand-overs), {} ghost spheres",
               share_sphere_.size() - 1, foreign_row_.size(), ghost_sphere_.size());
  log_->info("{}", timers_.report(ctx_->step - timed_from_step_, particles_.owned()));
  log_->info("set-up (first force evaluation, not in the table): {:.3g} s", setup_seconds_);
  return status;
}

// ---------------------------------------------------------------------------------------
std::vector<TimestepBound> Simulation::timestep_bounds() const {
  std::vector<TimestepBound> out;
  for (auto& c : owned_) c->advise_timestep(*ctx_, out);
  return out;
}

void Simulation::check_timestep() const {
  const auto bounds = timestep_bounds();
  const TimestepBound* worst = nullptr;
  for (auto& b : bounds)
    if (b.stability && (!worst || b.dt_max < worst->dt_max)) worst = &b;
  if (!worst || ctx_->dt <= worst->dt_max) return;
  const std::string msg = fmt::format(
      "dt = {:g} s exceeds the stable bound {:.3g} s of {} ({}); use dt <= {:.3g} s or --force", ctx_->dt,
      worst->dt_max, worst->source, worst->what, worst->dt_max);
  if (options_.force) log_->warn("{} (continuing: --force)", msg);
  else throw UsageError(msg);
}

std::string Simulation::schedule_text() const {
  std::string s = fmt::format("scene '{}' ({} particles, dt = {:g} s, skin = {:g} m, range beyond contact = {:g} m)\n",
                              scene_.name, particles_.owned(), ctx_->dt, neighbours_.skin(), interaction_range());
  s += "libraries loaded: " + (scene_.libraries_loaded.empty() ? std::string("none") : fmt::format("{}", fmt::join(scene_.libraries_loaded, ", "))) + "\n";
  s += "step schedule:\n";
  int k = 1;
  for (int p = 0; p < static_cast<int>(Phase::count); ++p) {
    const Phase ph = static_cast<Phase>(p);
    std::vector<std::string> who;
    for (auto* c : schedule_[p]) who.push_back(c->type() + (c->name() != c->type() ? " '" + c->name() + "'" : ""));
    if (ph == Phase::neighbour) who.push_back("(kernel) displacement check, cell list rebuild, contact table merge");
    if (ph == Phase::pre_force) who.insert(who.begin(), "(kernel) clear forces");
    if (ph == Phase::interaction) {
      who.push_back("(kernel) contact geometry");
      for (std::size_t l = 0; l < interactions_.size(); ++l) {
        const Interaction* law = interactions_[l];
        std::string pairs = "pairs";
        for (std::size_t m = l + 1; m < absorbs_.size(); ++m)  // absorbed: computed in a later law's pass
          if (absorbs_[m] >> l & 1) pairs = "pairs in " + interactions_[m]->type() + "'s pass";
        who.push_back(law->type() + " [" + pairs + (law->acts_on_walls ? ", walls]" : "]"));
      }
      who.push_back("(kernel) forces and torques to particles and walls");
    }
    if (ph == Phase::contact_events) who.insert(who.begin(), "(kernel) detect made/broken contacts");
    if (who.empty()) continue;  // a phase with no component costs nothing
    s += fmt::format("  {}. {}: {}\n", k++, to_string(ph), fmt::format("{}", fmt::join(who, "; ")));
  }
  s += fmt::format("  {}. observers: ", k);
  std::vector<std::string> obs;
  for (auto& o : observers_) {
    std::vector<std::string> when;
    const auto& t = o.spec->trigger;
    if (t.every) when.push_back(fmt::format("every {} steps", t.every));
    if (t.every_time > 0) when.push_back(fmt::format("every {:g} s", t.every_time));
    for (auto& a : t.at) when.push_back("at " + a);
    for (auto& e : t.on) when.push_back("on " + e);
    obs.push_back(fmt::format("{} ({})", o.spec->name, fmt::join(when, ", ")));
  }
  s += (obs.empty() ? std::string("none") : fmt::format("{}", fmt::join(obs, "; "))) + "\n";
  s += "stages:\n";
  for (auto& st : scene_.stages) {
    std::vector<std::string> ends;
    if (st.time > 0) ends.push_back(fmt::format("time {:g} s", st.time));
    if (st.steps > 0) ends.push_back(fmt::format("{} steps", st.steps));
    if (!st.event.empty()) ends.push_back("event " + st.event);
    if (st.condition) ends.push_back("condition " + st.condition->type);
    if (st.max_time > 0) ends.push_back(fmt::format("limit {:g} s", st.max_time));
    if (st.max_steps > 0) ends.push_back(fmt::format("limit {} steps", st.max_steps));
    s += fmt::format("  - {}: until {}", st.name, fmt::join(ends, ", "));
    for (auto& o : st.set) s += fmt::format("; set {}", o.path);
    for (auto& a : st.actions) s += "; action " + a;
    s += "\n";
  }
  s += "components and parameters (defaults filled in):\n";
  auto describe = [&](const ComponentSpec& c) {
    s += fmt::format("  {} {} ({}, plugin {})\n", c.path, c.name != c.type ? "'" + c.name + "'" : "", c.type, c.info->plugin);
    for (auto& spec : c.info->declaration.params()) {
      if (!c.params.has(spec.name)) continue;
      s += fmt::format("      {} = {} {}\n", spec.name, spec.value_text(c.params.value(spec.name)), spec.unit == "-" ? "" : spec.unit);
    }
  };
  for (auto& src : scene_.particles) if (src.generator) describe(*src.generator);
  describe(scene_.integrator);
  for (auto& c : scene_.interactions) describe(c);
  if (scene_.liquid) describe(*scene_.liquid);
  for (auto& c : scene_.boundaries) describe(c);
  for (auto& c : scene_.observers) describe(c);
  for (auto& st : scene_.stages) if (st.condition) describe(*st.condition);
  s += "time-step bounds:\n";
  auto bounds = timestep_bounds();
  if (bounds.empty()) s += "  none declared\n";
  for (auto& b : bounds)
    s += fmt::format("  {:.3g} s  {} — {} ({}){}\n", b.dt_max, b.source, b.what, b.stability ? "stability" : "accuracy",
                     b.stability && ctx_->dt > b.dt_max ? "  <-- dt exceeds it" : "");
  return s;
}

}  // namespace granframe
