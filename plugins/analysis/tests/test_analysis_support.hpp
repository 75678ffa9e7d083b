// Helpers for the analysis observers' tests: hand-built packings whose contact forces are chosen
// by the test (so the expected statistics are exact), and an ObserverOutput that keeps what an
// observer writes in memory. Observers only read the Context, so filling it by hand is legitimate.
#pragma once
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <map>
#include <string>
#include <vector>

namespace granframe::testing {

// Keeps every dataset and attribute an observer writes, by name.
class CaptureOutput final : public ObserverOutput {
 public:
  struct Dataset {
    std::vector<double> values;  // integers converted
    std::vector<std::size_t> dims;
    std::string unit, doc;
    bool integer = false;
  };
  void write(const std::string& name, std::span<const double> data, const std::vector<std::size_t>& dims,
             const std::string& unit, const std::string& doc) override {
    datasets[name] = {std::vector<double>(data.begin(), data.end()), dims, unit, doc, false};
  }
  void write(const std::string& name, std::span<const std::int64_t> data, const std::vector<std::size_t>& dims,
             const std::string& unit, const std::string& doc) override {
    datasets[name] = {std::vector<double>(data.begin(), data.end()), dims, unit, doc, true};
  }
  void attribute(const std::string& name, double value) override { numbers[name] = value; }
  void attribute(const std::string& name, const std::string& value) override { texts[name] = value; }

  const Dataset& at(const std::string& name) const {
    auto it = datasets.find(name);
    if (it == datasets.end()) FAIL("observer wrote no dataset '" << name << "'");
    if (it == datasets.end()) throw std::logic_error("unreachable");
    return it->second;
  }
  const std::vector<double>& vec(const std::string& name) const { return at(name).values; }
  double scalar(const std::string& name) const {
    const auto& d = at(name);
    REQUIRE(d.dims.empty());
    REQUIRE(d.values.size() == 1);
    return d.values[0];
  }
  double attr(const std::string& name) const {
    auto it = numbers.find(name);
    if (it == numbers.end()) FAIL("observer wrote no numeric attribute '" << name << "'");
    if (it == numbers.end()) throw std::logic_error("unreachable");
    return it->second;
  }

  std::map<std::string, Dataset> datasets;
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> texts;
};

struct HandParticle {
  Vec3 position;
  double radius;
};

// A contact whose forces the test chooses; gap and normal follow from the positions (and the
// periodic image `shift` of j).
struct HandContact {
  Index i, j;
  double fn_contact = 0, fn_cohesion = 0;
  Vec3 ft = Vec3::Zero();
  std::array<std::int8_t, 3> shift{0, 0, 0};
  bool active = true;
};

// A scene of the given particles with the given observers (YAML list items), never run.
inline std::unique_ptr<TestSim> hand_scene(const std::vector<HandParticle>& ps, const std::string& observers,
                                           const std::string& domain) {
  std::string yaml = "granframe: 1\nmaterials: {glass: {density: 2700}}\nparticles:\n";
  for (auto& p : ps)
    yaml += fmt::format("  - add: {{position: [{:.17g}, {:.17g}, {:.17g}], radius: {:.17g}}}\n", p.position[0],
                        p.position[1], p.position[2], p.radius);
  yaml += "domain: " + domain + "\n";
  yaml += "integrator: {type: velocity_verlet, dt: 1.0e-6}\nrun: {steps: 1}\nobservers:\n" + observers;
  return make_sim(yaml);
}

// Replaces the particle-particle table by exactly these contacts, geometry from the positions.
inline void set_contacts(Simulation& sim, const std::vector<HandContact>& cs) {
  std::vector<PairCandidate> cand;
  for (auto& c : cs) {
    REQUIRE(c.i < c.j);  // keys stay in the given order (ids follow the particle order)
    cand.push_back({c.i, c.j, c.shift});
  }
  auto& t = sim.pairs();
  const auto& p = sim.particles();
  t.rebuild(cand, p);
  REQUIRE(t.size() == cs.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    const HandContact* c = nullptr;
    for (auto& h : cs)
      if (h.i == t.i[k] && h.j == t.j[k]) c = &h;
    REQUIRE(c);
    const Vec3 d = p.position[c->j] + sim.domain().shift(c->shift) - p.position[c->i];
    t.normal[k] = d.normalized();
    t.gap[k] = d.norm() - p.radius[c->i] - p.radius[c->j];
    t.fn_contact[k] = c->fn_contact;
    t.fn_cohesion[k] = c->fn_cohesion;
    t.ft[k] = c->ft;
    t.active[k] = c->active;
  }
  // No wall contacts unless a test adds them.
  sim.wall_contacts().rebuild({}, p);
}

// A particle-wall contact with a chosen normal force; the wall must already be in the domain.
struct HandWallContact {
  Index i;
  Index wall;
  double fn_contact = 0, fn_cohesion = 0;
};

inline void set_wall_contacts(Simulation& sim, const std::vector<HandWallContact>& cs) {
  std::vector<PairCandidate> cand;
  for (auto& c : cs) cand.push_back({c.i, c.wall, {0, 0, 0}});
  auto& t = sim.wall_contacts();
  const auto& p = sim.particles();
  t.rebuild(cand, p);
  REQUIRE(t.size() == cs.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    const HandWallContact* c = nullptr;
    for (auto& h : cs)
      if (h.i == t.i[k] && h.wall == t.j[k]) c = &h;
    REQUIRE(c);
    const Wall& w = sim.domain().walls[c->wall];
    t.normal[k] = -w.normal;
    t.gap[k] = (p.position[c->i] - w.point).dot(w.normal) - p.radius[c->i];
    t.fn_contact[k] = c->fn_contact;
    t.fn_cohesion[k] = c->fn_cohesion;
    t.ft[k] = Vec3::Zero();
    t.active[k] = 1;
  }
}

// Runs the named observer once on the current context and returns what it wrote.
inline CaptureOutput observe(Simulation& sim, const std::string& name) {
  auto* o = dynamic_cast<Observer*>(sim.component(name));
  REQUIRE(o);
  CaptureOutput out;
  o->observe(sim.context(), out);
  return out;
}

inline double sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

}  // namespace granframe::testing
