// Scene loading: YAML to validated component specs, with every error collected up front.
#include "scene/scene_text.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace granframe {

using scene_text::apply_override;
using scene_text::join;
using scene_text::node_text;
using scene_text::parse_real;

// ---------------------------------------------------------------------------------------
namespace {

const std::vector<std::string> kTopLevel = {
    "granframe", "name", "seed", "plugins", "gravity", "materials", "particles", "domain",
    "integrator", "interactions", "liquid", "boundaries", "stages", "observers", "output",
    "run", "neighbour", "guards"};

class Loader {
 public:
  Loader(const std::string& file, Registry& reg, PluginLoader& pl) : errors_(file), reg_(reg), pl_(pl) {}

  Scene load(const std::string& text, const SceneOptions& opt) {
    Scene s;
    s.file = errors_.file();
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      errors_.add(e.mark, "", "YAML syntax error: " + e.msg);
      fail();
    }
    if (!root.IsMap()) {
      errors_.add(root, "", "a scene is a YAML map with keys such as granframe, particles, integrator; found " + node_text(root));
      fail();
    }
    for (auto& o : opt.overrides) apply_override(root, o, errors_);
    if (!errors_.empty()) fail();
    {
      YAML::Emitter em;
      em << root;
      s.text_as_run = em.c_str();
    }
    load_plugins(root, s);
    check_top_level(root);
    parse_header(root, s);
    parse_materials(root["materials"], s);
    parse_domain(root, s);
    parse_particles(root["particles"], s);
    if (auto n = root["integrator"]; n) parse_component(n, "integrator", Kind::integrator, {}, s.integrator);
    else errors_.add(root, "integrator", "missing key 'integrator' (e.g. {type: velocity_verlet, dt: 1.0e-6})");
    parse_list(root["interactions"], "interactions", Kind::interaction, {"between", "walls"}, s.interactions);
    if (auto n = root["liquid"]; n && !n.IsNull()) {
      ComponentSpec c;
      parse_component(n, "liquid", Kind::liquid, {}, c);
      s.liquid = std::move(c);
    }
    parse_list(root["boundaries"], "boundaries", Kind::boundary, {}, s.boundaries);
    parse_list(root["observers"], "observers", Kind::observer, {"every", "every_time", "at", "on"}, s.observers);
    for (auto& o : s.observers) parse_trigger(o);
    parse_output(root["output"], s);
    parse_guards(root["guards"], s);
    parse_stages(root, s);
    if (!errors_.empty()) fail();
    return s;
  }

 private:
  [[noreturn]] void fail() { throw SceneLoadError(errors_.list(), errors_.report()); }

  void collect_types(const YAML::Node& n, const std::string& key, std::set<std::string>& out) {
    if (!n) return;
    if (n.IsSequence())
      for (const auto& item : n) collect_types(item, key, out);
    else if (n.IsMap() && n[key] && n[key].IsScalar())
      out.insert(n[key].Scalar());
  }

  // Loads exactly the libraries that provide the types the scene names (or those listed in
  // `plugins:`). Unknown types are reported later, with the component that names them.
  void load_plugins(const YAML::Node& root, Scene& s) {
    std::set<std::string> types;
    for (auto sec : {"integrator", "interactions", "liquid", "boundaries", "observers"})
      collect_types(root[sec], "type", types);
    if (auto p = root["particles"]; p && p.IsSequence())
      for (const auto& item : p) {
        if (item.IsMap() && item["generate"] && item["generate"].IsScalar()) types.insert(item["generate"].Scalar());
        if (item.IsMap() && item["file"]) types.insert("file");
      }
    if (auto st = root["stages"]; st && st.IsSequence())
      for (const auto& item : st)
        if (item.IsMap() && item["until"] && item["until"].IsMap())
          for (auto it = item["until"].begin(); it != item["until"].end(); ++it)
            if (it->second.IsMap()) types.insert(it->first.Scalar());
    std::vector<std::string> libs;
    if (auto p = root["plugins"]; p) {
      if (!p.IsSequence()) errors_.add(p, "plugins", "expected a list of plugin library names, found " + node_text(p));
      else
        for (const auto& l : p) {
          if (!pl_.library(l.Scalar())) {
            std::vector<std::string> names;
            for (auto& lib : pl_.libraries()) names.push_back(lib.name);
            auto dm = did_you_mean(l.Scalar(), names);
            errors_.add(l, "plugins", fmt::format("no plugin library '{}'{} (available: {})", l.Scalar(),
                                                  dm.empty() ? "" : "; did you mean '" + dm + "'?", join(names)));
          } else libs.push_back(l.Scalar());
          s.plugins_named.push_back(l.Scalar());
        }
    } else {
      for (auto& t : types)
        if (!reg_.find(t))
          if (auto* lib = pl_.provider(t); lib && std::find(libs.begin(), libs.end(), lib->name) == libs.end())
            libs.push_back(lib->name);
    }
    // The top-level `gravity:` key is the kernel's own: its component (body/gravity) is loaded
    // with the scene's libraries, whether or not `plugins:` names its library.
    if (root["gravity"] && !reg_.find(kGravityType))
      if (auto* lib = pl_.provider(kGravityType); lib && std::find(libs.begin(), libs.end(), lib->name) == libs.end())
        libs.push_back(lib->name);
    for (auto& l : libs) {
      try {
        pl_.load(l, reg_);
        s.libraries_loaded.push_back(l);
      } catch (const std::exception& e) {
        errors_.add(root["plugins"] ? root["plugins"] : root, "plugins", e.what());
      }
    }
    if (!errors_.empty()) fail();
  }

  void check_keys(const YAML::Node& n, const std::string& path, const std::vector<std::string>& allowed) {
    if (!n.IsMap()) return;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.Scalar();
      if (std::find(allowed.begin(), allowed.end(), k) != allowed.end()) continue;
      auto dm = did_you_mean(k, allowed);
      errors_.add(it->first, path, fmt::format("unknown key '{}'; {}", k,
                                               dm.empty() ? "valid keys: " + join(allowed) : "did you mean '" + dm + "'?"));
    }
  }

  void check_top_level(const YAML::Node& root) { check_keys(root, "", kTopLevel); }

  void parse_header(const YAML::Node& root, Scene& s) {
    auto v = root["granframe"];
    if (!v) errors_.add(root, "granframe", "missing key 'granframe' (the scene format version; this granframe reads 1)");
    else if (!v.IsScalar() || v.Scalar() != "1")
      errors_.add(v, "granframe", "scene format " + node_text(v) + " is not supported; this granframe reads format 1");
    if (auto n = root["name"]; n) {
      if (!n.IsScalar() || n.Scalar().empty()) errors_.add(n, "name", "expected a scene name, found " + node_text(n));
      else s.name = n.Scalar();
    }
    if (s.name.empty()) {
      std::string f = errors_.file();
      auto slash = f.find_last_of('/');
      if (slash != std::string::npos) f = f.substr(slash + 1);
      if (auto dot = f.rfind('.'); dot != std::string::npos) f = f.substr(0, dot);
      s.name = f.empty() ? "scene" : f;
    }
    if (auto n = root["seed"]; n) {
      try {
        s.seed = n.as<std::uint64_t>();
      } catch (...) {
        errors_.add(n, "seed", "expected a non-negative whole number, found " + node_text(n));
      }
    }
    if (auto n = root["gravity"]; n) {
      ParamSpec spec;
      spec.name = "gravity";
      spec.type = ParamType::vec3;
      ParamValue v;
      if (auto e = parse_param_value(n, spec, v); !e.empty()) errors_.add(n, "gravity", e + " (m/s^2)");
      else if (!reg_.find(kGravityType))
        errors_.add(n, "gravity", fmt::format("needs the component type {} (plugin library 'body'), which no library in "
                                              "the plugin path provides", kGravityType));
      else s.gravity = std::get<Vec3>(v);
    }
    if (auto n = root["neighbour"]; n) {
      check_keys(n, "neighbour", {"skin"});
      if (auto k = n["skin"]; k) {
        double v;
        if (!parse_real(k, v) || !(v >= 0) || !std::isfinite(v))
          errors_.add(k, "neighbour.skin", "expected a length >= 0 in m, found " + node_text(k));
        else s.skin = v;
      }
    }
  }

  void parse_materials(const YAML::Node& n, Scene& s) {
    if (!n) {
      errors_.add_plain("materials", "missing key 'materials' (e.g. materials: {glass: {density: 2700}})");
      return;
    }
    if (!n.IsMap()) {
      errors_.add(n, "materials", "expected a map of material name to {density: ...}, found " + node_text(n));
      return;
    }
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string name = it->first.Scalar();
      const std::string path = "materials." + name;
      const YAML::Node m = it->second;
      if (!m.IsMap()) {
        errors_.add(m, path, "expected {density: ...}, found " + node_text(m));
        continue;
      }
      check_keys(m, path, {"density"});
      double rho = 0;
      if (!m["density"]) errors_.add(m, path, "missing key 'density' (kg/m^3)");
      else if (!parse_real(m["density"], rho) || !(rho > 0) || !std::isfinite(rho))
        errors_.add(m["density"], path + ".density", "expected a density > 0 in kg/m^3, found " + node_text(m["density"]));
      s.materials.push_back({name, rho});
    }
  }

  bool material_known(const Scene& s, const std::string& name) const {
    for (auto& m : s.materials) if (m.name == name) return true;
    return false;
  }
  std::vector<std::string> material_names(const Scene& s) const {
    std::vector<std::string> v;
    for (auto& m : s.materials) v.push_back(m.name);
    return v;
  }

  void parse_domain(const YAML::Node& root, Scene& s) {
    auto n = root["domain"];
    if (!n) return;
    if (!n.IsMap()) {
      errors_.add(n, "domain", "expected {box: [[..], [..]], periodic: [false, false, false]}, found " + node_text(n));
      return;
    }
    check_keys(n, "domain", {"box", "periodic"});
    if (auto b = n["box"]; b) {
      ParamSpec spec;
      spec.type = ParamType::box;
      ParamValue v;
      if (auto e = parse_param_value(b, spec, v); !e.empty()) errors_.add(b, "domain.box", e);
      else {
        s.has_box = true;
        s.box.lo = std::get<BoxValue>(v)[0];
        s.box.hi = std::get<BoxValue>(v)[1];
      }
    }
    if (auto p = n["periodic"]; p) {
      bool ok = true;
      try {
        if (p.IsScalar()) s.periodic.fill(p.as<bool>());
        else if (p.IsSequence() && p.size() == 3)
          for (int a = 0; a < 3; ++a) s.periodic[a] = p[a].as<bool>();
        else ok = false;
      } catch (...) {
        ok = false;
      }
      if (!ok) errors_.add(p, "domain.periodic", "expected true/false or a list of three, found " + node_text(p));
      if (ok && (s.periodic[0] || s.periodic[1] || s.periodic[2]) && !s.has_box)
        errors_.add(p, "domain.periodic", "a periodic domain needs domain.box");
    }
  }

  void parse_particles(const YAML::Node& n, Scene& s) {
    if (!n) {
      errors_.add_plain("particles", "missing key 'particles' (a list of sources: generate, file or add)");
      return;
    }
    if (!n.IsSequence()) {
      errors_.add(n, "particles", "expected a list of sources (- generate: ..., - file: ..., - add: {...}), found " + node_text(n));
      return;
    }
    for (std::size_t k = 0; k < n.size(); ++k) {
      const YAML::Node item = n[k];
      const std::string path = fmt::format("particles[{}]", k);
      if (!item.IsMap()) {
        errors_.add(item, path, "expected a map, found " + node_text(item));
        continue;
      }
      ParticleSource src;
      if (auto a = item["add"]; a) {
        check_keys(item, path, {"add"});
        src.add = parse_add(a, path + ".add", s);
      } else if (item["generate"] || item["file"]) {
        ComponentSpec c;
        const std::string type = item["generate"] ? item["generate"].Scalar() : "file";
        parse_component(item, path, Kind::generator, {}, c, item["generate"] ? "generate" : "", type);
        if (c.params.has("material") && !material_known(s, c.params.string("material")))
          errors_.add(item["material"], path + ".material", unknown_material(s, c.params.string("material")));
        src.generator = std::move(c);
      } else {
        errors_.add(item, path, "a particle source needs one of 'generate', 'file' or 'add'");
        continue;
      }
      s.particles.push_back(std::move(src));
    }
  }

  std::string unknown_material(const Scene& s, const std::string& m) {
    auto dm = did_you_mean(m, material_names(s));
    return fmt::format("unknown material '{}'; {}", m,
                       dm.empty() ? "materials: " + join(material_names(s)) : "did you mean '" + dm + "'?");
  }

  AddSpec parse_add(const YAML::Node& a, const std::string& path, Scene& s) {
    AddSpec add;
    if (!a.IsMap()) {
      errors_.add(a, path, "expected {position: [..], radius: .., material: ..}, found " + node_text(a));
      return add;
    }
    check_keys(a, path, {"position", "radius", "velocity", "angular_velocity", "material", "fixed"});
    ParamSpec v3;
    v3.type = ParamType::vec3;
    auto vec = [&](const char* key, Vec3& out, bool required) {
      auto n = a[key];
      if (!n) {
        if (required) errors_.add(a, path, fmt::format("missing key '{}' (m)", key));
        return;
      }
      ParamValue v;
      if (auto e = parse_param_value(n, v3, v); !e.empty()) errors_.add(n, path + "." + key, e);
      else out = std::get<Vec3>(v);
    };
    vec("position", add.position, true);
    vec("velocity", add.velocity, false);
    vec("angular_velocity", add.angular_velocity, false);
    if (auto r = a["radius"]; !r) errors_.add(a, path, "missing key 'radius' (m)");
    else if (!parse_real(r, add.radius) || !(add.radius > 0) || !std::isfinite(add.radius))
      errors_.add(r, path + ".radius", "expected a radius > 0 in m, found " + node_text(r));
    if (auto m = a["material"]; !m) {
      if (s.materials.size() == 1) add.material = s.materials[0].name;
      else errors_.add(a, path, "missing key 'material'");
    } else {
      add.material = m.Scalar();
      if (!material_known(s, add.material)) errors_.add(m, path + ".material", unknown_material(s, add.material));
    }
    if (auto f = a["fixed"]; f) {
      try {
        add.fixed = f.as<bool>();
      } catch (...) {
        errors_.add(f, path + ".fixed", "expected true or false, found " + node_text(f));
      }
    }
    return add;
  }

  void parse_list(const YAML::Node& n, const std::string& section, Kind kind,
                  const std::vector<std::string>& common, std::vector<ComponentSpec>& out) {
    if (!n || n.IsNull()) return;
    if (!n.IsSequence()) {
      errors_.add(n, section, "expected a list of components (- {type: ...}), found " + node_text(n));
      return;
    }
    for (std::size_t k = 0; k < n.size(); ++k) {
      ComponentSpec c;
      parse_component(n[k], fmt::format("{}[{}]", section, k), kind, common, c);
      out.push_back(std::move(c));
    }
  }

  // Only on the way to an error: every installed library is loaded so that its types' kinds are
  // known and the list names the valid types of this kind only (a manifest does not say kinds).
  void learn_all_kinds() {
    for (auto& lib : pl_.libraries()) {
      if (lib.loaded) continue;
      try {
        pl_.load(lib.name, reg_);
      } catch (const std::exception&) {  // a broken library: its types are listed without a kind below
      }
    }
  }

  std::string describe_types(Kind kind) {
    learn_all_kinds();
    std::vector<std::string> items;
    std::set<std::string> seen;
    for (auto* info : reg_.of_kind(kind)) {
      items.push_back(info->type + " (" + info->plugin + ")");
      seen.insert(info->type);
    }
    // Types of unloaded libraries: their manifests do not say the kind, so list them all.
    for (auto& lib : pl_.libraries())
      if (!lib.loaded)
        for (auto& t : lib.types)
          if (!seen.count(t)) items.push_back(t + " (plugin " + lib.name + ")");
    return items.empty() ? "none installed" : join(items);
  }

  // `type_key` is the key naming the type ("type", or "generate" for particle sources; ""
  // when the type is implied, as for `file:`).
  void parse_component(const YAML::Node& n, const std::string& path, Kind kind,
                       std::vector<std::string> common, ComponentSpec& out,
                       const std::string& type_key = "type", const std::string& implied_type = "") {
    if (!n.IsMap()) {
      errors_.add(n, path, fmt::format("expected a map {{type: ...}}, found {}", node_text(n)));
      return;
    }
    std::string type = implied_type;
    if (!type_key.empty()) {
      auto t = n[type_key];
      if (!t || !t.IsScalar()) {
        errors_.add(n, path, fmt::format("missing key '{}'; valid {} types: {}", type_key, to_string(kind), describe_types(kind)));
        return;
      }
      type = t.Scalar();
    }
    out.type = type;
    out.path = path;
    const ComponentInfo* info = reg_.find(type);
    const YAML::Node type_node = type_key.empty() ? n : n[type_key];
    if (!info) {
      learn_all_kinds();
      std::vector<std::string> names;
      for (auto* i : reg_.of_kind(kind)) names.push_back(i->type);
      for (auto& lib : pl_.libraries())
        if (!lib.loaded) names.insert(names.end(), lib.types.begin(), lib.types.end());
      auto dm = did_you_mean(type, names);
      errors_.add(type_node, path, fmt::format("unknown {} type '{}'; {}valid types: {}", to_string(kind), type,
                                              dm.empty() ? "" : "did you mean '" + dm + "'? ", describe_types(kind)));
      return;
    }
    if (info->kind != kind) {
      errors_.add(type_node, path, fmt::format("'{}' is a component of kind {}, not {}", type, to_string(info->kind), to_string(kind)));
      return;
    }
    out.info = info;
    out.name = type;
    std::vector<std::string> allowed = {"name"};
    if (!type_key.empty()) allowed.push_back(type_key);
    allowed.insert(allowed.end(), common.begin(), common.end());
    for (auto& p : info->declaration.params()) allowed.push_back(p.name);
    const std::string label = fmt::format("{} ({})", path, type);
    std::set<std::string> given;  // keys present, even with a bad value: not also "missing"
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.Scalar();
      const YAML::Node val = it->second;
      if (key == type_key) continue;
      if (key == "name") {
        if (!val.IsScalar() || val.Scalar().empty()) errors_.add(val, label, "expected a name, found " + node_text(val));
        else out.name = val.Scalar();
        continue;
      }
      if (std::find(common.begin(), common.end(), key) != common.end()) {
        parse_common(key, val, label, out);
        continue;
      }
      const ParamSpec* spec = info->declaration.find(key);
      if (!spec) {
        auto dm = did_you_mean(key, allowed);
        errors_.add(it->first, label, fmt::format("unknown key '{}'; {}", key,
                                                  dm.empty() ? "valid keys: " + join(allowed) : "did you mean '" + dm + "'?"));
        continue;
      }
      ParamValue v;
      given.insert(key);
      if (auto e = parse_param_value(val, *spec, v); !e.empty())
        errors_.add(val, label, fmt::format("{}: {}{}", key, e, spec->unit.empty() || spec->unit == "-" ? "" : " (" + spec->unit + ")"));
      else out.params.set(key, std::move(v));
    }
    for (auto& spec : info->declaration.params()) {
      if (out.params.has(spec.name) || given.count(spec.name)) continue;
      if (spec.default_value) out.params.set(spec.name, *spec.default_value);
      else if (spec.required)
        errors_.add(n, label, fmt::format("missing key '{}' ({}{}{})", spec.name, spec.doc,
                                          spec.unit.empty() ? "" : ", " + spec.unit,
                                          spec.range_text().empty() ? "" : ", " + spec.range_text()));
    }
    if (info->declaration.validate && errors_.empty())
      for (auto& e : info->declaration.validate(out.params)) errors_.add(n, label, e);
  }

  void parse_common(const std::string& key, const YAML::Node& val, const std::string& label, ComponentSpec& out) {
    ParamSpec spec;
    ParamValue v;
    if (key == "between") {
      spec.type = ParamType::string_list;
      if (auto e = parse_param_value(val, spec, v); !e.empty() || std::get<std::vector<std::string>>(v).size() != 2)
        errors_.add(val, label, "between: expected a pair of material names [a, b], found " + node_text(val));
      else out.between = std::get<std::vector<std::string>>(v);
    } else if (key == "walls") {
      spec.type = ParamType::boolean;
      if (auto e = parse_param_value(val, spec, v); !e.empty()) errors_.add(val, label, "walls: " + e);
      else out.walls = std::get<bool>(v);
    } else if (key == "every") {
      spec.type = ParamType::integer;
      spec.min = 1;
      if (auto e = parse_param_value(val, spec, v); !e.empty()) errors_.add(val, label, "every: " + e + " (steps)");
      else out.trigger.every = std::get<std::int64_t>(v);
    } else if (key == "every_time") {
      spec.type = ParamType::real;
      spec.min = 0;
      spec.min_exclusive = true;
      if (auto e = parse_param_value(val, spec, v); !e.empty()) errors_.add(val, label, "every_time: " + e + " (s)");
      else out.trigger.every_time = std::get<double>(v);
    } else if (key == "at") {
      spec.type = ParamType::string_list;
      if (auto e = parse_param_value(val, spec, v); !e.empty()) errors_.add(val, label, "at: " + e);
      else {
        out.trigger.at = std::get<std::vector<std::string>>(v);
        for (auto& a : out.trigger.at)
          if (a != "start" && a != "stage_end" && a != "end")
            errors_.add(val, label, "at: expected start, stage_end or end, found '" + a + "'");
      }
    } else if (key == "on") {
      spec.type = ParamType::string_list;
      if (auto e = parse_param_value(val, spec, v); !e.empty()) errors_.add(val, label, "on: " + e);
      else out.trigger.on = std::get<std::vector<std::string>>(v);
    }
  }

  void parse_trigger(ComponentSpec& o) {
    auto& t = o.trigger;
    if (t.every == 0 && t.every_time == 0 && t.at.empty() && t.on.empty()) t.at = {"end"};
  }

  void parse_output(const YAML::Node& n, Scene& s) {
    if (!n) return;
    if (!n.IsMap()) {
      errors_.add(n, "output", "expected a map, found " + node_text(n));
      return;
    }
    check_keys(n, "output", {"series_every", "flush_every", "flush_every_s", "checkpoint_every_s", "progress_every_s"});
    auto real = [&](const char* key, double& out) {
      if (auto v = n[key]; v) {
        double d;
        if (!parse_real(v, d) || !(d > 0) || !std::isfinite(d))
          errors_.add(v, std::string("output.") + key, "expected a time > 0 in s, found " + node_text(v));
        else out = d;
      }
    };
    real("flush_every_s", s.output.flush_every_s);
    real("checkpoint_every_s", s.output.checkpoint_every_s);
    real("progress_every_s", s.output.progress_every_s);
    if (auto v = n["series_every"]; v) {
      try {
        s.output.series_every = v.as<std::int64_t>();
        if (s.output.series_every < 1) throw std::range_error("");
      } catch (...) {
        errors_.add(v, "output.series_every", "expected a whole number of steps >= 1, found " + node_text(v));
      }
    }
    if (auto v = n["flush_every"]; v) {
      try {
        s.output.flush_every = v.as<std::int64_t>();
        if (s.output.flush_every < 0) throw std::range_error("");
      } catch (...) {
        errors_.add(v, "output.flush_every", "expected a whole number of steps >= 0 (0: by wall time only), found " + node_text(v));
      }
    }
  }

  void parse_guards(const YAML::Node& n, Scene& s) {
    if (!n) return;
    if (!n.IsMap()) {
      errors_.add(n, "guards", "expected a map, found " + node_text(n));
      return;
    }
    check_keys(n, "guards", {"check_every", "max_overlap_fraction", "energy_growth_factor", "energy_floor", "leave_domain",
                             "contact_stability"});
    auto positive = [&](const char* key, double& out, bool allow_zero) {
      if (auto v = n[key]; v) {
        double d;
        if (!parse_real(v, d) || !std::isfinite(d) || d < 0 || (!allow_zero && d == 0))
          errors_.add(v, std::string("guards.") + key, "expected a number " + std::string(allow_zero ? ">= 0" : "> 0") + ", found " + node_text(v));
        else out = d;
      }
    };
    positive("max_overlap_fraction", s.guards.max_overlap_fraction, false);
    positive("energy_growth_factor", s.guards.energy_growth_factor, false);
    positive("energy_floor", s.guards.energy_floor, true);
    if (auto v = n["check_every"]; v) {
      try {
        s.guards.check_every = v.as<std::int64_t>();
        if (s.guards.check_every < 1) throw std::range_error("");
      } catch (...) {
        errors_.add(v, "guards.check_every", "expected a whole number of steps >= 1, found " + node_text(v));
      }
    }
    auto flag = [&](const char* key, bool& out) {
      if (auto v = n[key]; v) {
        try {
          out = v.as<bool>();
        } catch (...) {
          errors_.add(v, std::string("guards.") + key, "expected true or false, found " + node_text(v));
        }
      }
    };
    flag("leave_domain", s.guards.leave_domain);
    flag("contact_stability", s.guards.contact_stability);
  }

  // Resolves "boundaries.0.pressure" against the parsed components of the scene.
  bool resolve_override(const YAML::Node& at, const std::string& key, const YAML::Node& value, Scene& s, ParamOverride& o) {
    std::vector<std::string> parts;
    std::stringstream ss(key);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    const std::string path = "stages.set." + key;
    ComponentSpec* c = nullptr;
    std::size_t next = 1;
    if (parts.size() >= 2 && parts[0] == "integrator") c = &s.integrator;
    else if (parts.size() >= 2 && parts[0] == "liquid" && s.liquid) c = &*s.liquid;
    else if (parts.size() >= 3) {
      std::vector<ComponentSpec>* list = parts[0] == "interactions" ? &s.interactions
                                       : parts[0] == "boundaries"   ? &s.boundaries
                                       : parts[0] == "observers"    ? &s.observers : nullptr;
      if (list) {
        next = 2;
        for (std::size_t q = 0; q < list->size(); ++q)
          if (std::to_string(q) == parts[1] || (*list)[q].name == parts[1] || (*list)[q].type == parts[1]) {
            c = &(*list)[q];
            o.index = static_cast<int>(q);
            break;
          }
      }
    }
    if (!c || !c->info || next + 1 != parts.size()) {
      errors_.add(at, path, "expected SECTION.[ITEM.]PARAMETER naming a component of this scene, e.g. boundaries.0.pressure");
      return false;
    }
    o.section = parts[0];
    o.param = parts[next];
    o.path = key;
    const ParamSpec* spec = c->info->declaration.find(o.param);
    if (!spec) {
      std::vector<std::string> names;
      for (auto& p : c->info->declaration.params()) names.push_back(p.name);
      auto dm = did_you_mean(o.param, names);
      errors_.add(at, path, fmt::format("{} has no parameter '{}'{}", c->type, o.param, dm.empty() ? "" : "; did you mean '" + dm + "'?"));
      return false;
    }
    if (auto e = parse_param_value(value, *spec, o.value); !e.empty()) {
      errors_.add(value, path, e);
      return false;
    }
    return true;
  }

  void parse_until(const YAML::Node& u, const std::string& path, StageSpec& st) {
    if (!u.IsMap()) {
      errors_.add(u, path, "expected {time: T} or {steps: N} or {equilibrium: {...}, max_time: T}, found " + node_text(u));
      return;
    }
    for (auto it = u.begin(); it != u.end(); ++it) {
      const std::string k = it->first.Scalar();
      const YAML::Node v = it->second;
      auto real = [&](double& out) {
        double d;
        if (!parse_real(v, d) || !(d > 0) || !std::isfinite(d)) errors_.add(v, path + "." + k, "expected a time > 0 in s, found " + node_text(v));
        else out = d;
      };
      auto whole = [&](std::int64_t& out) {
        try {
          out = v.as<std::int64_t>();
          if (out < 1) throw std::range_error("");
        } catch (...) {
          errors_.add(v, path + "." + k, "expected a whole number of steps >= 1, found " + node_text(v));
        }
      };
      if (k == "time") real(st.time);
      else if (k == "max_time") real(st.max_time);
      else if (k == "steps") whole(st.steps);
      else if (k == "max_steps") whole(st.max_steps);
      else if (k == "event") st.event = v.Scalar();
      else if (k == "on_limit") {
        const std::string w = v.IsScalar() ? v.Scalar() : "";
        if (w == "continue") st.continue_at_limit = true;
        else if (w != "stop") errors_.add(v, path + ".on_limit", "expected 'stop' (exit status 4, the default) or 'continue' (go on with the next stage), found " + node_text(v));
      } else if (v.IsMap() || v.IsNull()) {
        if (st.condition) {
          errors_.add(it->first, path, "only one condition per stage");
          continue;
        }
        ComponentSpec c;
        YAML::Node params = v.IsMap() ? v : YAML::Node(YAML::NodeType::Map);
        parse_component(params, path + "." + k, Kind::condition, {}, c, "", k);
        st.condition = std::move(c);
      } else {
        auto dm = did_you_mean(k, {"time", "steps", "max_time", "max_steps", "on_limit", "event", "equilibrium"});
        errors_.add(it->first, path, fmt::format("unknown key '{}'; {}", k, dm.empty() ? "valid keys: time, steps, max_time, max_steps, on_limit, event, or a condition such as equilibrium: {...}" : "did you mean '" + dm + "'?"));
      }
    }
    const bool ends = st.time > 0 || st.steps > 0 || st.condition || !st.event.empty();
    if (u["on_limit"] && !(st.max_time > 0 || st.max_steps > 0))
      errors_.add(u["on_limit"], path + ".on_limit", "on_limit needs a limit (max_time or max_steps) in the same until:");
    if (!ends && (st.max_time > 0 || st.max_steps > 0)) {
      // Only a limit: the stage runs to it and that is its normal end.
      st.time = st.max_time;
      st.steps = st.max_steps;
      st.max_time = st.max_steps = -1;
    } else if (!ends) errors_.add(u, path, "a stage needs an end: time, steps, event or a condition");
  }

  void parse_stages(const YAML::Node& root, Scene& s) {
    auto n = root["stages"];
    if (!n) {
      auto r = root["run"];
      StageSpec st;
      st.name = "run";
      if (!r) errors_.add(root, "run", "missing key 'stages' or 'run' (e.g. run: {time: 0.01})");
      else {
        check_keys(r, "run", {"time", "steps", "max_time", "max_steps"});
        parse_until(r, "run", st);
      }
      s.stages.push_back(std::move(st));
      return;
    }
    if (root["run"]) errors_.add(root["run"], "run", "give either 'stages' or 'run', not both");
    if (!n.IsSequence() || n.size() == 0) {
      errors_.add(n, "stages", "expected a non-empty list of stages, found " + node_text(n));
      return;
    }
    for (std::size_t k = 0; k < n.size(); ++k) {
      const YAML::Node item = n[k];
      const std::string path = fmt::format("stages[{}]", k);
      StageSpec st;
      st.name = fmt::format("stage{}", k);
      if (!item.IsMap()) {
        errors_.add(item, path, "expected a map {name: ..., until: {...}}, found " + node_text(item));
        continue;
      }
      check_keys(item, path, {"name", "set", "actions", "until"});
      if (auto nm = item["name"]; nm) st.name = nm.Scalar();
      if (auto set = item["set"]; set) {
        if (!set.IsMap()) errors_.add(set, path + ".set", "expected a map of key.path: value");
        else
          for (auto it = set.begin(); it != set.end(); ++it) {
            ParamOverride o;
            if (resolve_override(it->first, it->first.Scalar(), it->second, s, o)) st.set.push_back(std::move(o));
          }
      }
      if (auto a = item["actions"]; a) {
        ParamSpec spec;
        spec.type = ParamType::string_list;
        ParamValue v;
        if (auto e = parse_param_value(a, spec, v); !e.empty()) errors_.add(a, path + ".actions", e);
        else st.actions = std::get<std::vector<std::string>>(v);
        for (auto& act : st.actions) check_action(a, path + ".actions", act, s);
      }
      if (auto u = item["until"]; u) parse_until(u, path + ".until", st);
      else errors_.add(item, path, "missing key 'until' (e.g. until: {time: 0.01})");
      s.stages.push_back(std::move(st));
    }
  }

  // An action is COMPONENT.ACTION, where COMPONENT is a section (liquid) or a component name.
  void check_action(const YAML::Node& at, const std::string& path, const std::string& act, Scene& s) {
    const auto dot = act.rfind('.');
    if (dot == std::string::npos) {
      errors_.add(at, path, "action '" + act + "': expected COMPONENT.ACTION, e.g. liquid.distribute");
      return;
    }
    const std::string who = act.substr(0, dot);
    bool found = (who == "liquid" && s.liquid) || who == "integrator";
    auto scan = [&](const std::vector<ComponentSpec>& v) {
      for (auto& c : v) if (c.name == who || c.type == who) found = true;
    };
    scan(s.interactions);
    scan(s.boundaries);
    scan(s.observers);
    if (s.liquid && (s.liquid->name == who || s.liquid->type == who)) found = true;
    if (!found) errors_.add(at, path, "action '" + act + "': no component named '" + who + "' in this scene");
  }

  SceneErrors errors_;
  Registry& reg_;
  PluginLoader& pl_;
};

}  // namespace

Scene load_scene_text(const std::string& text, const std::string& file_label, const SceneOptions& opt,
                      Registry& registry, PluginLoader& loader) {
  Loader l(file_label, registry, loader);
  return l.load(text, opt);
}

Scene load_scene_file(const std::string& path, const SceneOptions& opt, Registry& registry,
                      PluginLoader& loader) {
  std::ifstream in(path);
  if (!in) {
    SceneErrors e(path);
    e.add_plain("", "cannot open the scene file (does it exist and is it readable?)");
    throw SceneLoadError(e.list(), e.report());
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return load_scene_text(ss.str(), path, opt, registry, loader);
}

}  // namespace granframe
