// Test harness: build and run a scene from YAML text in-process, with the build tree's plugins.
#pragma once
#include "plugin_loader.hpp"
#include "scene.hpp"
#include "simulation.hpp"

#include <spdlog/sinks/null_sink.h>

#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace granframe::testing {

inline std::shared_ptr<spdlog::logger> quiet_logger() {
  static auto log = std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
  return log;
}

// Owns everything a Simulation refers to. `sim` is built (particles generated, set up) unless
// build = false; run it with sim->run_stages() (no file) or sim->run() (writes options.output_dir).
struct TestSim {
  Registry registry;
  PluginLoader loader;
  std::unique_ptr<Simulation> sim;
  Simulation& operator*() { return *sim; }
  Simulation* operator->() { return sim.get(); }
};

inline Scene load_test_scene(TestSim& t, const std::string& yaml, const std::vector<std::string>& overrides = {},
                             const std::string& label = "test.yaml") {
  SceneOptions opt;
  opt.overrides = overrides;
  return load_scene_text(yaml, label, opt, t.registry, t.loader);
}

inline std::unique_ptr<TestSim> make_sim(const std::string& yaml, const std::vector<std::string>& overrides = {},
                                         RunOptions options = {}, bool build = true) {
  auto t = std::make_unique<TestSim>();
  register_builtin_components(t->registry);
  options.progress = false;
  if (options.output_dir.empty()) options.write_output = false;
  Scene scene = load_test_scene(*t, yaml, overrides);
  t->sim = std::make_unique<Simulation>(std::move(scene), t->registry, options, quiet_logger());
  if (build) t->sim->build();
  return t;
}

// Collects the error messages a scene produces (empty if it loads).
inline std::vector<std::string> scene_errors(const std::string& yaml, const std::string& label = "bad.yaml") {
  TestSim t;
  register_builtin_components(t.registry);
  try {
    load_test_scene(t, yaml, {}, label);
  } catch (const SceneLoadError& e) {
    std::vector<std::string> out;
    for (auto& err : e.errors) out.push_back(err.str());
    return out;
  }
  return {};
}

// A component's series values of the current step, by name (what it would write to /series/).
inline std::map<std::string, double> series_values(Simulation& sim, const std::string& component) {
  struct Capture final : SeriesSink {
    std::map<std::string, double> v;
    void put(const std::string& name, double value) override { v[name] = value; }
  } c;
  Component* k = sim.component(component);
  if (!k) throw std::runtime_error("no component '" + component + "' in the scene");
  k->series(sim.context(), c);
  return c.v;
}
inline std::map<std::string, double> liquid_series(Simulation& sim) { return series_values(sim, "liquid"); }
// Each sphere's film of liquid (the liquid's particle field).
inline std::span<double> films(Simulation& sim) { return sim.particles().field(sim.particles().find_field("film_volume")); }

}  // namespace granframe::testing
