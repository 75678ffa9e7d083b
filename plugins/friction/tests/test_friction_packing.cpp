// friction/viscous_coulomb in a packing: with the paper's gamma_t = 1 N s/m and dt = 1e-6 s the
// explicit viscous branch chatters at most contacts; the default relaxed update, implicit in the
// sliding velocity through each sphere's tangential compliance shared among its contacts, does not.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <tuple>

using namespace granframe;

namespace {

// A free 6 x 6 x 6 simple cubic cluster of touching 1 mm spheres, each bridged to its
// neighbours (the bridges pull every contact into the overlap kappa R / kn = 0.2 um, so every
// contact is frictional with mu fn = 80 uN), stirred with random velocities of 2 cm/s and spins
// of 0.8 rad/s. (Free, not periodic: a periodic box of the touching length would forbid the
// contraction and leave the contacts nearly unloaded.)
std::string lattice_scene(const std::string& update, const std::string& estimate) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  std::string particles;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k)
        particles += fmt::format("  - add: {{position: [{}, {}, {}], radius: 0.0005, velocity: [{:.6f}, {:.6f}, {:.6f}], "
                                 "angular_velocity: [{:.3f}, {:.3f}, {:.3f}]}}\n",
                                 0.0005 + 0.001 * i, 0.0005 + 0.001 * j, 0.0005 + 0.001 * k, u(rng), u(rng), u(rng),
                                 40 * u(rng), 40 * u(rng), 40 * u(rng));
  return fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
{particles}integrator: {{type: velocity_verlet, dt: 1.0e-6, velocity_estimate: {estimate}}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: capillary/richefeu, kappa: 0.4}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4, viscous_update: {update}}}
liquid: {{type: liquid/homogeneous, bridge_volume: 1.0e-12}}
run: {{steps: 1}}
)", fmt::arg("particles", particles), fmt::arg("update", update), fmt::arg("estimate", estimate));
}

struct Reversals {
  double fraction;             // contact-steps whose tangential force reverses with |ft| > mu fn / 2
  double median_mobilisation;  // friction_mobilisation over the contacts at the last step
};

Reversals measure(const std::string& update, const std::string& estimate = "half_step") {
  auto t = testing::make_sim(lattice_scene(update, estimate));
  auto& sim = **t;
  for (int s = 0; s < 3000; ++s) sim.step();
  auto& pairs = sim.pairs();
  const int mob = pairs.find_state("friction_mobilisation");
  std::vector<Vec3> previous(pairs.ft.begin(), pairs.ft.end());
  double reversed = 0, counted = 0;
  for (int s = 0; s < 300; ++s) {
    const std::size_t size = pairs.size();
    sim.step();
    if (pairs.size() == size)  // same rows: compare with the previous step
      for (std::size_t c = 0; c < pairs.size(); ++c) {
        if (pairs.gap[c] >= 0) continue;
        const double limit = 0.4 * pairs.fn_contact[c];
        ++counted;
        if (previous[c].dot(pairs.ft[c]) < 0 && pairs.ft[c].norm() > 0.5 * limit) ++reversed;
      }
    previous.assign(pairs.ft.begin(), pairs.ft.end());
  }
  REQUIRE(counted > 100000);
  std::vector<double> m;
  for (std::size_t c = 0; c < pairs.size(); ++c)
    if (pairs.gap[c] < 0) m.push_back(pairs.state(mob)[c]);
  std::nth_element(m.begin(), m.begin() + m.size() / 2, m.end());
  return {reversed / counted, m[m.size() / 2]};
}

}  // namespace

TEST_CASE("in a wet packing the explicit viscous friction chatters; the relaxed update does not",
          "[laws][friction][chatter]") {
  // gamma_t dt / mt = 1e-6 / (m/7) = 4.9 for a pair of free 1 mm spheres: explicitly, every
  // contact over-corrects its sliding each step. The relaxed update weighs the printed force by
  // 1 / (1 + gamma_t dt (z_i w_i + z_j w_j)), w = 1/m + R^2/I, z the frictional contacts of each sphere.
  const Reversals naive = measure("explicit");
  const Reversals relaxed = measure("relaxed");
  // Measured after 3.3 ms: explicit, the sliding velocities stay at ~0.5 mm/s with the force
  // saturated and flipping (median mobilisation ~6: the paper's equilibrium criterion, every
  // contact inside the Coulomb cone, can never be met), 99.99 % of the contact-steps reverse;
  // relaxed, none reverse and the sliding decays.
  INFO("explicit: reversing " << naive.fraction << ", median mobilisation " << naive.median_mobilisation);
  INFO("relaxed: reversing " << relaxed.fraction << ", median mobilisation " << relaxed.median_mobilisation);
  CHECK(naive.fraction > 0.9);
  CHECK(naive.median_mobilisation > 2);
  CHECK(relaxed.fraction < 1e-3);
  CHECK(relaxed.median_mobilisation < 0.5);
  // The same with the integrator's predicted velocity estimate.
  const Reversals predicted = measure("relaxed", "predicted");
  INFO("relaxed, predicted: reversing " << predicted.fraction << ", median mobilisation " << predicted.median_mobilisation);
  CHECK(predicted.fraction < 1e-3);
  CHECK(predicted.median_mobilisation < 0.5);
}

namespace {

// A granular gas of the paper's mix squeezed by the wall_box servo at 2 kPa against frictional
// walls: contacts are made and broken at most steps, and the neighbour lists are rebuilt.
std::string squeezed_gas(int count, double box) {
  return fmt::format(R"(
granframe: 1
seed: 4
materials: {{glass: {{density: 2700}}}}
particles:
  - generate: random
    count: {count}
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    material: glass
    region: {{box: [[0, 0, 0], [{box}, {box}, {box}]]}}
domain: {{box: [[0, 0, 0], [{box}, {box}, {box}]]}}
neighbour: {{skin: 3.0e-4}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}}
boundaries:
  - {{type: boundary/wall_box, pressure: 2000, friction: 0.3, max_speed: 1.0}}
run: {{steps: 1}}
)", fmt::arg("count", count), fmt::arg("box", box));
}

struct CountCheck {
  std::size_t rows = 0, capped = 0, wrong_force = 0, wrong_mobilisation = 0, wrong_history = 0;
};

// Each table's friction_history_x/y/z columns, as a step starts.
using Histories = std::array<std::array<std::vector<double>, 3>, 2>;
Histories histories(Simulation& sim) {
  Histories h;
  const ContactTable* tables[2] = {&sim.pairs(), &sim.wall_contacts()};
  for (int k = 0; k < 2; ++k)
    for (int a = 0; a < 3; ++a) {
      const int slot = tables[k]->find_state(std::string("friction_history_") + "xyz"[a]);
      REQUIRE(slot >= 0);
      const auto column = std::as_const(*tables[k]).state(slot);
      h[k][a].assign(column.begin(), column.end());
    }
  return h;
}

// The relaxed law of docs/laws.md evaluated from the tables' columns and the history the step
// started from, with each sphere's frictional contacts z counted here from the gaps of this step
// (both tables): what the plugin's counts, kept from step to step, must give.
void check_against_recount(Simulation& sim, const Histories& before, CountCheck& out) {
  const auto& p = sim.particles();
  const double gamma_t = 1.0, mu = 0.4, dt = 1e-6;
  std::vector<int> z(p.size(), 0);
  for (const ContactTable* t : {&sim.pairs(), &sim.wall_contacts()})
    for (std::size_t c = 0; c < t->size(); ++c)
      if (t->gap[c] < 0) {
        ++z[t->i[c]];
        if (!t->walls()) ++z[t->j[c]];
      }
  auto compliance = [&](Index i) {
    return p.is_fixed(i) ? 0.0 : z[i] * (1.0 / p.mass[i] + p.radius[i] * p.radius[i] / p.inertia[i]);
  };
  const Histories after = histories(sim);
  ContactTable* tables[2] = {&sim.pairs(), &sim.wall_contacts()};
  for (int k = 0; k < 2; ++k) {
    ContactTable* t = tables[k];
    const auto mobilisation = std::as_const(*t).state(t->find_state("friction_mobilisation"));
    for (std::size_t c = 0; c < t->size(); ++c) {
      ++out.rows;
      Vec3 expected = Vec3::Zero(), history = Vec3::Zero();
      double mob = 0;
      if (t->gap[c] < 0) {
        const Vec3 n = t->normal[c], v = t->relative_velocity[c];
        const Vec3 vt = v - v.dot(n) * n;
        const double speed = vt.norm();
        const double coulomb = mu * std::max(0.0, t->fn_contact[c]);
        const double viscous = gamma_t * speed;
        mob = coulomb > 0 ? viscous / coulomb : (speed > 0 ? 1e30 : 0.0);
        const double a = gamma_t * dt * (compliance(t->i[c]) + (t->walls() ? 0.0 : compliance(t->j[c])));
        const double w = 1 / (1 + a);
        const Vec3 q(before[k][0][c], before[k][1][c], before[k][2][c]);
        const Vec3 carried = q - q.dot(n) * n;
        const double take = (q == Vec3::Zero() ? 1.0 : 2.0) * w * gamma_t;
        expected = take * vt + carried;
        if (expected.norm() > coulomb) expected *= coulomb / expected.norm();
        history = a * w * expected - w * gamma_t * vt;
        if (a > 1) ++out.capped;  // z decides this row's force
      }
      const double scale = expected.norm() + 1e-30;
      if ((t->ft[c] - expected).norm() > 1e-9 * scale) ++out.wrong_force;
      if (std::abs(mobilisation[c] - mob) > 1e-12 * std::abs(mob)) ++out.wrong_mobilisation;
      const Vec3 got(after[k][0][c], after[k][1][c], after[k][2][c]);
      if ((got - history).norm() > 1e-9 * (history.norm() + scale)) ++out.wrong_history;
    }
  }
}

}  // namespace

TEST_CASE("the relaxed friction's contact counts, kept from step to step, agree with a recount at every step",
          "[laws][friction][counts]") {
  // One thread, and two threads on a table of more than 4096 rows (the counts' changes found by
  // both threads). Each as contacts are made, broken and made again.
  for (const auto& [count, box, threads] : {std::tuple{500, 0.016, 1}, std::tuple{2400, 0.025, 2}}) {
    RunOptions options;
    options.threads = threads;
    auto t = testing::make_sim(squeezed_gas(count, box), {}, options);
    auto& sim = **t;
    CountCheck check;
    std::size_t made = 0, broken = 0;
    const std::uint64_t first_generation = sim.pairs().generation();
    sim.step();  // the first step reuses the count of the initial force evaluation (same step number)
    for (int s = 0; s < 4000; ++s) {
      // Near the end, some spheres get an imposed motion (their compliance drops to 0) and one is
      // freed again later: the compliances follow the flags as well as the counts.
      if (s == 3700)
        for (std::size_t k = 0; k < sim.particles().size(); k += 50) {  // held where they are
          sim.particles().flags[k] |= kFixed;
          sim.particles().velocity[k].setZero();
          sim.particles().angular_velocity[k].setZero();
        }
      if (s == 3850) sim.particles().flags[50] &= static_cast<std::uint8_t>(~kFixed);
      const bool checked = s % 4 == 0;
      const Histories before = checked ? histories(sim) : Histories{};
      const std::uint64_t generation = sim.pairs().generation(), wall_generation = sim.wall_contacts().generation();
      sim.step();
      made += sim.pairs().made.size();
      broken += sim.pairs().broken.size();
      // A step that rebuilt a table moved its rows: the history it started from is elsewhere.
      if (checked && sim.pairs().generation() == generation && sim.wall_contacts().generation() == wall_generation)
        check_against_recount(sim, before, check);
    }
    INFO(count << " spheres, " << threads << " threads: " << check.rows << " rows checked, " << check.capped
               << " with the force capped by the counts, " << made << " contacts made, " << broken << " broken, "
               << sim.pairs().size() << " rows at the end");
    CHECK(sim.pairs().generation() != first_generation);  // the neighbour lists were rebuilt
    CHECK(made > 200);
    CHECK(broken > 100);
    CHECK(check.capped > 10000);
    if (threads == 2) CHECK(sim.pairs().size() > 4096);
    CHECK(check.wrong_force == 0);
    CHECK(check.wrong_mobilisation == 0);
    CHECK(check.wrong_history == 0);
  }
}

namespace {
// Every sphere's position, velocity and spin, and every pair row's normal and tangential force,
// of two runs compared bit for bit (the same scene: the same order of spheres and rows).
std::size_t count_differences(Simulation& a, Simulation& b) {
  std::size_t differ = 0;
  auto& pa = a.particles();
  auto& pb = b.particles();
  if (pa.size() != pb.size() || a.pairs().size() != b.pairs().size()) return ~std::size_t{0};
  for (std::size_t i = 0; i < pa.size(); ++i)
    differ += pa.position[i] != pb.position[i] || pa.velocity[i] != pb.velocity[i] ||
              pa.angular_velocity[i] != pb.angular_velocity[i];
  for (std::size_t c = 0; c < a.pairs().size(); ++c)
    differ += a.pairs().fn_contact[c] != b.pairs().fn_contact[c] || a.pairs().ft[c] != b.pairs().ft[c];
  return differ;
}
}  // namespace

namespace {
// A law outside the contact model (an Interaction with its own compute()) that does nothing but
// claims every force column (the default force_columns()). Placed in the stack, it splits the
// contact model's pass there: the laws before and after it run in passes of their own, which add
// to force columns the kernel cleared instead of setting them.
class ClaimsEveryColumn final : public Interaction {
 public:
  static void declare(Declaration& d) { d.summary("test: claims every force column, writes none"); }
  void compute(Context&, ContactBatch&) override {}
};

// The scene with the claiming law inserted before the `position`-th law of interactions: (0: first).
std::unique_ptr<testing::TestSim> make_sim_with_claims(const std::string& yaml, const std::vector<std::string>& overrides,
                                                       RunOptions options, const std::vector<int>& positions) {
  auto t = std::make_unique<testing::TestSim>();
  register_builtin_components(t->registry);
  t->registry.add<ClaimsEveryColumn>("test/claims_every_column", Kind::interaction);
  options.progress = false;
  options.write_output = false;
  std::string text = yaml;
  const std::size_t list = text.find("interactions:\n") + std::string("interactions:\n").size();
  // Insert from the last position down, so that earlier offsets stay valid.
  std::vector<int> sorted = positions;
  std::sort(sorted.rbegin(), sorted.rend());
  for (const int position : sorted) {
    std::size_t at = list;
    for (int k = 0; k < position; ++k) at = text.find('\n', at) + 1;
    text.insert(at, "  - {type: test/claims_every_column}\n");
  }
  Scene scene = testing::load_test_scene(*t, text, overrides);
  t->sim = std::make_unique<Simulation>(std::move(scene), t->registry, options, testing::quiet_logger());
  t->sim->build();
  return t;
}

// A capillary law before the friction, and liquid that bridges every contact made.
std::string with_bridges(std::string yaml) {
  const std::string friction = "  - {type: friction/viscous_coulomb";
  yaml.insert(yaml.find(friction), "  - {type: capillary/richefeu, kappa: 0.4}\n");
  return yaml + "liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}\n";
}

std::string without_dashpot(std::string yaml) {
  const std::string line = "  - {type: damping/normal_viscous, alpha_n: 0.8}\n";
  return yaml.erase(yaml.find(line), line.size());
}

// The pair rows' three force columns of two runs, bit for bit (signed zeros included).
std::size_t count_force_bit_differences(Simulation& a, Simulation& b) {
  const ContactTable &ta = a.pairs(), &tb = b.pairs();
  if (ta.size() != tb.size()) return ~std::size_t{0};
  std::size_t differ = 0;
  for (std::size_t c = 0; c < ta.size(); ++c)
    differ += std::memcmp(&ta.fn_contact[c], &tb.fn_contact[c], sizeof(double)) != 0 ||
              std::memcmp(&ta.fn_cohesion[c], &tb.fn_cohesion[c], sizeof(double)) != 0 ||
              std::memcmp(ta.ft[c].data(), tb.ft[c].data(), 3 * sizeof(double)) != 0;
  return differ;
}
}  // namespace

namespace {
// A spring of the contact model that says no normal_stiffness() (as a nonlinear law would not).
class PlainSpring final : public ContactLawOf<PlainSpring> {
 public:
  static void declare(Declaration& d) { d.summary("test: fn_contact -= 1000 min(gap, 0), no normal_stiffness()"); }
  unsigned writes() const override { return fn_contact_column; }
  void rows(const Context&, ContactRows& r) const {
    for (std::size_t k = 0; k < r.size; ++k) r.fn_contact[k] -= 1000.0 * simd::min(r.gap[k], 0.0);
  }
};

std::unique_ptr<testing::TestSim> make_sim_with_plain_spring(const std::string& yaml) {
  auto t = std::make_unique<testing::TestSim>();
  register_builtin_components(t->registry);
  t->registry.add<PlainSpring>("test/plain_spring", Kind::interaction);
  RunOptions options;
  options.progress = false;
  options.write_output = false;
  Scene scene = testing::load_test_scene(*t, yaml, {});
  t->sim = std::make_unique<Simulation>(std::move(scene), t->registry, options, testing::quiet_logger());
  t->sim->build();
  return t;
}
}  // namespace

TEST_CASE("friction/viscous_coulomb asks that the laws writing fn_contact come before it, whatever they say of a "
          "stiffness", "[laws][friction][contact_model]") {
  std::string yaml = squeezed_gas(500, 0.016);
  const std::string spring = "  - {type: elastic/linear, kn: 1000}\n", dashpot = "  - {type: damping/normal_viscous, alpha_n: 0.8}\n";
  yaml.erase(yaml.find(dashpot), dashpot.size());
  const std::size_t at = yaml.find(spring);
  yaml.erase(at, spring.size());
  // The plain spring alone before the friction: accepted, and it is what the threshold reads.
  std::string before = yaml;
  before.insert(at, "  - {type: test/plain_spring}\n");
  auto t = make_sim_with_plain_spring(before);
  for (int s = 0; s < 3000; ++s) t->sim->step();
  const ContactTable& pairs = t->sim->pairs();
  std::size_t sliding = 0, touching = 0;
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    if (!(pairs.gap[c] < 0)) continue;
    CHECK(pairs.fn_contact[c] == -1000.0 * pairs.gap[c]);
    CHECK(pairs.ft[c].norm() <= 0.4 * pairs.fn_contact[c] * (1 + 1e-12));  // the Coulomb cap on that force
    sliding += pairs.ft[c].norm() > 0;
    ++touching;
  }
  INFO(touching << " pairs in overlap");
  CHECK(sliding > 100);
  // After it: refused, naming both.
  std::string after = yaml;
  const std::string friction = "  - {type: friction/viscous_coulomb";
  after.insert(after.find('\n', after.find(friction)) + 1, "  - {type: test/plain_spring}\n");
  try {
    make_sim_with_plain_spring(after);
    FAIL("a law writing fn_contact after the friction was accepted");
  } catch (const UsageError& e) {
    CHECK_THAT(e.what(), Catch::Matchers::Contains("test/plain_spring comes after it"));
  }
}

TEST_CASE("the contact model's one pass gives, bit for bit, each law run in a pass of its own",
          "[laws][friction][contact_model]") {
  using C = Interaction::ForceColumn;
  struct Case {
    std::string label, yaml;
    int threads, laws;
    std::vector<std::string> overrides;
  };
  const std::vector<Case> cases = {
      {"squeezed gas, 500 spheres, 1 thread", squeezed_gas(500, 0.016), 1, 3, {}},
      // two threads on more than 4096 rows: each thread its share of the rows
      {"squeezed gas, 2400 spheres, 2 threads", squeezed_gas(2400, 0.025), 2, 3, {}},
      {"squeezed gas, explicit viscous update", squeezed_gas(500, 0.016), 1, 3, {"interactions.2.viscous_update=explicit"}},
      // the spring alone before the friction (no dashpot adding 0.0 after it, which would turn a
      // -0.0 into 0.0 and hide a sign slip)
      {"squeezed gas, no dashpot", without_dashpot(squeezed_gas(500, 0.016)), 1, 2, {}},
      // a material filter on the spring: the pass keeps the other rows' sums
      {"squeezed gas, the spring on glass only", squeezed_gas(500, 0.016), 1, 3, {"interactions.0.between=[glass, glass]"}},
      {"squeezed gas, clipped dashpot", squeezed_gas(500, 0.016), 1, 3, {"interactions.1.clip=true"}},
      // a capillary law between the damping and the friction, bridges across gaps
      {"bridged cluster", lattice_scene("relaxed", "half_step"), 1, 4, {}},
      // bridges made at contact in a gas: most rows hold none
      {"bridged squeezed gas", with_bridges(squeezed_gas(500, 0.016)), 1, 4, {}},
  };
  for (const auto& k : cases) {
    INFO(k.label);
    RunOptions options;
    options.threads = k.threads;
    auto composed = make_sim_with_claims(k.yaml, k.overrides, options, {});
    // A claiming law before every law: each law its own pass, over columns the kernel cleared.
    std::vector<int> everywhere;
    for (int l = 0; l < k.laws; ++l) everywhere.push_back(l);
    std::vector<std::string> shifted;  // the overrides' law indices, past the claiming laws
    for (const auto& o : k.overrides) {
      const std::size_t dot = o.find('.') + 1, next = o.find('.', dot);
      shifted.push_back(o.substr(0, dot) + std::to_string(2 * std::stoi(o.substr(dot, next - dot)) + 1) + o.substr(next));
    }
    auto apart = make_sim_with_claims(k.yaml, shifted, options, everywhere);
    for (int l = 0; l < k.laws; ++l) {
      CHECK((*composed)->law_composed(l));
      CHECK((*apart)->law_composed(2 * l + 1));
      CHECK_FALSE((*apart)->law_composed(2 * l));
    }
    std::size_t differ = 0, made = 0, cohesion_nonzero = 0, steps_set = 0;
    for (int s = 0; s < 1500; ++s) {
      (*composed)->step();
      (*apart)->step();
      made += (*composed)->pairs().made.size();
      // With laws outside the model the kernel clears every column; with only the model's laws,
      // none but (once after each rebuild) one that no law writes.
      CHECK((*apart)->cleared_force_columns() == C::all_force_columns);
      steps_set += ((*composed)->cleared_force_columns() & ~C::fn_cohesion_column) == 0;
      if (s % 100 == 99) {
        differ += count_force_bit_differences(**composed, **apart) + count_differences(**composed, **apart);
        for (double f : (*composed)->pairs().fn_cohesion) cohesion_nonzero += f != 0.0;
      }
    }
    CHECK(differ == 0);
    CHECK(steps_set == 1500);
    if (k.label.find("bridged") != std::string::npos) CHECK(cohesion_nonzero > 300);  // the bridges pull
    else CHECK(cohesion_nonzero == 0);
    if (k.label.find("squeezed") != std::string::npos) CHECK(made > 50);  // contacts came and went
  }
  {  // granframe check's schedule says where the laws' pair rows are computed
    auto t = testing::make_sim(squeezed_gas(500, 0.016));
    const std::string schedule = (*t)->schedule_text();
    CHECK(schedule.find("elastic/linear [pairs in the contact model's pass, walls]") != std::string::npos);
    CHECK(schedule.find("friction/viscous_coulomb [pairs in the contact model's pass, walls]") != std::string::npos);
  }
}

TEST_CASE("the made and broken contacts found as the forces are assembled are the step's changes of the flags",
          "[events]") {
  for (const int threads : {1, 2}) {
    INFO(threads << " threads");
    RunOptions options;
    options.threads = threads;
    auto t = testing::make_sim(squeezed_gas(2400, 0.025), {}, options);
    Simulation& sim = **t;
    std::vector<std::uint8_t> before(sim.pairs().active.begin(), sim.pairs().active.end());
    std::uint64_t generation = sim.pairs().generation();
    std::size_t steps_compared = 0, events = 0, wrong = 0;
    for (int s = 0; s < 1500; ++s) {
      sim.step();
      const ContactTable& pairs = sim.pairs();
      CHECK(pairs.was_active == pairs.active);  // brought up to date by the end of the step
      if (pairs.generation() == generation) {  // the same rows: the events are the flags' changes
        ++steps_compared;
        std::vector<std::size_t> made, broken;
        for (std::size_t c = 0; c < pairs.size(); ++c) {
          if (pairs.active[c] && !before[c]) made.push_back(c);
          if (!pairs.active[c] && before[c]) broken.push_back(c);
        }
        wrong += made != pairs.made || broken != pairs.broken;
        events += made.size() + broken.size();
      }
      before.assign(pairs.active.begin(), pairs.active.end());
      generation = pairs.generation();
    }
    CHECK(wrong == 0);
    CHECK(steps_compared > 1000);
    CHECK(events > 1000);  // contacts came and went
  }
}
