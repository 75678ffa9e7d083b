// The scene: YAML parsed, overrides applied, the needed plugins loaded, every component's
// parameters validated, and every error collected as file:line:col: path: message.
#pragma once
#include "plugins/plugin_loader.hpp"

#include <granframe/component.hpp>
#include <granframe/registry.hpp>

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <vector>

namespace granframe {

struct SceneError {
  std::string file;
  int line = 0, col = 0;  // 1-based; 0 = no position (e.g. a --set override)
  std::string path, message;
  std::string str() const;
};

class SceneErrors {
 public:
  explicit SceneErrors(std::string file) : file_(std::move(file)) {}
  void add(const YAML::Node& at, const std::string& path, const std::string& message);
  void add(const YAML::Mark& at, const std::string& path, const std::string& message);
  void add_plain(const std::string& path, const std::string& message);
  bool empty() const { return list_.empty(); }
  const std::vector<SceneError>& list() const { return list_; }
  std::string report() const;
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<SceneError> list_;
};

// Raised with every error found; nothing was constructed.
struct SceneLoadError : UsageError {
  SceneLoadError(std::vector<SceneError> e, const std::string& report)
      : UsageError(report), errors(std::move(e)) {}
  std::vector<SceneError> errors;
};

struct Trigger {
  std::int64_t every = 0;  // steps
  double every_time = 0;   // simulated seconds
  std::vector<std::string> at;  // start, stage_end, end
  std::vector<std::string> on;  // event names
};

struct ComponentSpec {
  const ComponentInfo* info = nullptr;
  std::string type, name, path;  // path: "interactions[1]"
  Params params;
  std::vector<std::string> between;  // interactions: material names (pairs)
  std::optional<bool> walls;         // interactions
  Trigger trigger;                   // observers
};

struct AddSpec {
  Vec3 position = Vec3::Zero(), velocity = Vec3::Zero(), angular_velocity = Vec3::Zero();
  double radius = 0;
  std::string material;
  bool fixed = false;
};

struct ParticleSource {
  std::optional<ComponentSpec> generator;
  std::optional<AddSpec> add;
};

// A parameter change of one component, resolved from a path like boundaries.0.pressure.
struct ParamOverride {
  std::string section;  // integrator, interactions, liquid, boundaries, observers
  int index = 0;
  std::string param;
  ParamValue value;
  std::string path;
};

struct StageSpec {
  std::string name;
  std::vector<ParamOverride> set;
  std::vector<std::string> actions;  // "component.action"
  double time = -1;
  std::int64_t steps = -1;
  double max_time = -1;
  std::int64_t max_steps = -1;
  bool continue_at_limit = false;          // on_limit: continue — a limit ends the stage normally, with a warning
  std::string event;                       // ends when this event is emitted
  std::optional<ComponentSpec> condition;  // e.g. equilibrium
};

struct OutputSpec {
  std::int64_t series_every = 100;  // steps between /series/ rows
  double flush_every_s = 10.0;      // wall seconds between HDF5 flushes
  std::int64_t flush_every = 0;     // steps between HDF5 flushes as well (0: by wall time only)
  double checkpoint_every_s = 600.0;
  double progress_every_s = 2.0;
};

// Run-time guards (docs/guards.md): each stops the run with exit 3 and a diagnosis.
struct GuardSpec {
  std::int64_t check_every = 10;       // steps between checks
  double max_overlap_fraction = 0.5;   // overlap / smaller radius
  double energy_growth_factor = 1e4;   // kinetic energy jump within one check window
  double energy_floor = 0.0;           // J: below this no growth is judged (default: automatic)
  bool leave_domain = true;            // stop when a particle leaves an explicit box
  bool contact_stability = true;       // stop when a contact oscillates beyond the integrator's limit
};

struct Scene {
  std::string file;
  std::string text_as_run;  // after --set
  std::string name;
  std::uint64_t seed = 1;
  std::vector<std::string> plugins_named;
  std::optional<Vec3> gravity;
  std::vector<Material> materials;
  std::vector<ParticleSource> particles;
  bool has_box = false;
  Box box;
  std::array<bool, 3> periodic{false, false, false};
  double skin = -1;  // negative: automatic (a fraction of the smallest radius)
  ComponentSpec integrator;
  std::vector<ComponentSpec> interactions;
  std::optional<ComponentSpec> liquid;
  std::vector<ComponentSpec> boundaries;
  std::vector<ComponentSpec> observers;
  std::vector<StageSpec> stages;
  OutputSpec output;
  GuardSpec guards;
  std::vector<std::string> libraries_loaded;
};

struct SceneOptions {
  std::vector<std::string> overrides;  // "key.path=value"
};

// Reads, overrides, loads plugins, validates. Throws SceneLoadError with every error.
Scene load_scene_file(const std::string& path, const SceneOptions& opt, Registry& registry,
                      PluginLoader& loader);
Scene load_scene_text(const std::string& text, const std::string& file_label,
                      const SceneOptions& opt, Registry& registry, PluginLoader& loader);

// Levenshtein-based suggestion: the closest candidate, or "" if none is close enough.
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);

// Parses one value against a spec; returns an error text, or "" on success.
std::string parse_param_value(const YAML::Node& node, const ParamSpec& spec, ParamValue& out);

// The component type the kernel makes from the top-level `gravity:` key (plugins/body).
inline constexpr const char* kGravityType = "body/gravity";

// The kernel's built-in component types: none (every type comes from a plugin library); kept
// for the callers that prepare a registry before loading plugins.
void register_builtin_components(Registry& registry);

}  // namespace granframe
