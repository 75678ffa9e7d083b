// The granframe command line: run, check, plugins, analyze, recover, --version (docs/interface.md).
#include "plugins/plugin_loader.hpp"
#include "scene/scene.hpp"
#include "io/results.hpp"
#include "run/simulation.hpp"

#include <granframe/version.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <omp.h>

#include <granframe/detail/hdf5_journal.hpp>
#include <granframe/snapshot.hpp>

#include <csignal>
#include <fstream>
#include <limits>
#include <sstream>
#include <filesystem>
#include <iostream>

using namespace granframe;

namespace {

std::shared_ptr<spdlog::logger> make_logger(bool verbose) {
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto log = std::make_shared<spdlog::logger>("granframe", sink);
  log->set_pattern("%^[%l]%$ %v");
  log->set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  return log;
}

void on_signal(int sig) {
  // The first signal asks the run to stop cleanly; a second one kills as usual.
  if (Simulation::interrupt_flag().exchange(sig) != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

nlohmann::json param_json(const ParamSpec& p) {
  nlohmann::json j;
  j["name"] = p.name;
  j["type"] = to_string(p.type);
  j["unit"] = p.unit;
  j["doc"] = p.doc;
  j["required"] = p.required;
  if (p.default_value) j["default"] = p.value_text(*p.default_value);
  else j["default"] = nullptr;
  j["range"] = p.range_text();
  if (p.min) j["min"] = *p.min;
  if (p.max) j["max"] = *p.max;
  if (!p.choices.empty()) j["choices"] = p.choices;
  return j;
}

int cmd_plugins(PluginLoader& loader, Registry& registry, bool json, const std::string& name) {
  loader.load_all(registry);
  std::vector<const ComponentInfo*> list;
  for (auto* c : registry.all())
    if (name.empty() || c->type == name || c->plugin == name) list.push_back(c);
  if (!name.empty() && list.empty()) {
    std::vector<std::string> types;
    for (auto* c : registry.all()) types.push_back(c->type);
    auto dm = did_you_mean(name, types);
    std::cerr << "granframe plugins: no component or plugin '" << name << "'"
              << (dm.empty() ? "" : "; did you mean '" + dm + "'?") << "\n";
    return kExitUsage;
  }
  if (json) {
    nlohmann::json out;
    out["granframe_version"] = GRANFRAME_VERSION;
    out["components"] = nlohmann::json::array();
    for (auto* c : list) {
      nlohmann::json j;
      j["type"] = c->type;
      j["kind"] = to_string(c->kind);
      j["plugin"] = c->plugin;
      j["summary"] = c->declaration.summary_text();
      j["reference"] = c->declaration.reference_text();
      j["parameters"] = nlohmann::json::array();
      for (auto& p : c->declaration.params()) j["parameters"].push_back(param_json(p));
      out["components"].push_back(j);
    }
    out["plugins"] = nlohmann::json::array();
    for (auto& l : loader.libraries())
      out["plugins"].push_back({{"name", l.name}, {"version", l.version}, {"types", l.types}});
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  for (auto* c : list) {
    std::cout << c->type << "  [" << to_string(c->kind) << ", plugin " << c->plugin << "]\n";
    if (!c->declaration.summary_text().empty()) std::cout << "    " << c->declaration.summary_text() << "\n";
    if (!c->declaration.reference_text().empty()) std::cout << "    reference: " << c->declaration.reference_text() << "\n";
    for (auto& p : c->declaration.params()) {
      std::cout << "    " << p.name << " (" << to_string(p.type) << (p.unit.empty() ? "" : ", " + p.unit)
                << (p.range_text().empty() ? "" : ", " + p.range_text()) << ") "
                << (p.default_value ? "default " + p.value_text(*p.default_value) : p.required ? "required" : "optional")
                << ": " << p.doc << "\n";
    }
  }
  return kExitOk;
}

// Rebuilds the state of each chosen snapshot and runs the observers on it.
int cmd_analyze(PluginLoader& loader, Registry& registry, std::shared_ptr<spdlog::logger> log,
                const std::string& results_path, const std::string& scene_file,
                const std::vector<std::string>& observer_names, const std::string& which,
                const std::string& out_path, const std::vector<std::string>& overrides) {
  const bool same_file = out_path.empty() || std::filesystem::equivalent(out_path, results_path);
  std::unique_ptr<Results> out;
  // A separate input is only read (it may be read-only, or the live file of a killed run).
  h5::File separate_input;
  h5::Group separate_root;
  if (same_file) {
    out = std::make_unique<Results>(results_path, std::numeric_limits<std::int64_t>::max());
  } else {
    separate_input = h5::File::open(results_path, false);
    separate_root = separate_input.root();
    out = std::make_unique<Results>(out_path);
    out->set_meta({{"analysis_of", results_path}}, {});
  }
  h5::Group& input = same_file ? out->root() : separate_root;
  std::string text;
  std::string label = scene_file;
  if (!scene_file.empty()) {
    std::ifstream in(scene_file);
    if (!in) throw UsageError("--scene " + scene_file + ": cannot open the file");
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  } else {
    if (!input.exists("meta")) throw UsageError(results_path + " has no /meta group: not a granframe results file");
    text = input.open_group("meta").attr_string("scene_yaml");
    label = results_path + ":/meta/scene_yaml";
  }
  // Observers asked for by type but absent from the scene are added with their defaults.
  YAML::Node root = YAML::Load(text);
  if (!observer_names.empty()) {
    YAML::Node obs = root["observers"] ? root["observers"] : YAML::Node(YAML::NodeType::Sequence);
    for (auto& n : observer_names) {
      bool present = false;
      for (const auto& o : obs)
        if ((o["name"] && o["name"].Scalar() == n) || (o["type"] && o["type"].Scalar() == n)) present = true;
      if (!present) {
        YAML::Node o;
        o["type"] = n;
        obs.push_back(o);
      }
    }
    root["observers"] = obs;
  }
  YAML::Emitter em;
  em << root;
  SceneOptions opt;
  opt.overrides = overrides;
  Scene scene = load_scene_text(em.c_str(), label, opt, registry, loader);
  if (!input.exists("snapshots")) throw UsageError(results_path + " has no /snapshots: run with a snapshot observer first");
  h5::Group snaps = input.open_group("snapshots");
  std::vector<std::string> names = snaps.children();
  if (names.empty()) throw UsageError(results_path + ": /snapshots is empty");
  if (which == "last") names = {names.back()};
  else if (which != "all") {
    std::int64_t step = 0;
    try {
      step = std::stoll(which);
    } catch (...) {
      throw UsageError("--snapshot: expected all, last or a step number, found '" + which + "'");
    }
    const std::string want = snapshot_name(step);
    if (!snaps.exists(want)) throw UsageError(fmt::format("--snapshot {}: no such snapshot (have {})", which, fmt::join(names, ", ")));
    names = {want};
  }
  for (auto& n : names) {
    RunOptions ro;
    ro.write_output = false;
    ro.progress = false;
    Simulation sim(scene, registry, ro, log);
    h5::Group g = snaps.open_group(n);
    sim.build_from_snapshot(g);
    sim.analyze(*out, observer_names);
    log->info("analysed snapshot {} (step {}, {} particles)", n, sim.context().step, sim.particles().owned());
  }
  out->close();
  log->info("observer groups written to {}", same_file ? results_path : out_path);
  return kExitOk;
}

int cmd_recover(std::string path) {
  if (std::filesystem::is_directory(path)) path = Results::live_path_for(path + "/results.h5");
  if (!std::filesystem::exists(path)) {
    std::cerr << "granframe recover: " << path << ": no such file (a run that ended cleanly leaves results.h5, which needs no recovery)\n";
    return kExitUsage;
  }
  const h5::RollBack r = h5::roll_back_interrupted_flush(path);
  if (r.records == 0) std::cout << path << ": nothing to roll back; the file is as its last flush left it\n";
  else
    std::cout << path << ": rolled back what the run overwrote after its last complete flush (" << r.bytes
              << " bytes in " << r.records << " records); the file is as that flush left it\n";
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"granframe: discrete-element simulation of wet and dry granular materials"};
  app.require_subcommand(0, 1);
  bool show_version = false;
  app.add_flag("--version", show_version, "print the version and exit");
  std::vector<std::string> plugin_paths;
  app.add_option("--plugin-path", plugin_paths, "extra folder to search for plugins (repeatable)");

  std::string scene_path, out_dir;
  std::vector<std::string> overrides;
  int threads = 1;
  bool dry_run = false, verbose = false, force = false, quiet = false;
  auto* run = app.add_subcommand("run", "run a scene");
  run->add_option("scene", scene_path, "scene file (YAML)")->required();
  run->add_option("-o,--output", out_dir, "output folder (default out/<scene name>/)");
  run->add_option("--set", overrides, "override a scene key: --set integrator.dt=5e-7 (repeatable)");
  run->add_option("--threads", threads, "OpenMP threads")->check(CLI::PositiveNumber);
  run->add_flag("--dry-run", dry_run, "validate, build and print the schedule; run nothing");
  run->add_flag("--verbose", verbose, "debug logging (names the plugin libraries loaded)");
  run->add_flag("--force", force, "run even when dt exceeds a stable bound");
  run->add_flag("--quiet", quiet, "no progress line");
  std::string resume;
  std::int64_t stop_at_step = -1;
  run->add_option("--stop-at-step", stop_at_step, "stop cleanly at this step with a checkpoint, as on Ctrl-C (exit 130)");
  run->add_option("--resume", resume, "continue from a checkpoint file (out/<name>/checkpoint.h5)")->check(CLI::ExistingFile);

  auto* check = app.add_subcommand("check", "validate a scene and print its compiled schedule");
  check->add_option("scene", scene_path, "scene file (YAML)")->required();
  check->add_option("--set", overrides, "override a scene key (as for run)");
  check->add_flag("--verbose", verbose, "debug logging");

  bool json = false;
  std::string name;
  auto* plugins = app.add_subcommand("plugins", "list components and their parameters");
  plugins->add_flag("--json", json, "machine-readable output");
  plugins->add_option("name", name, "a component type or plugin name");

  std::string results_path, analysis_scene, which = "all", analysis_out;
  std::vector<std::string> observer_names;
  auto* analyze = app.add_subcommand("analyze", "run observers over the snapshots of a results file, post hoc");
  analyze->add_option("results", results_path, "results file (results.h5)")->required()->check(CLI::ExistingFile);
  analyze->add_option("--observers", observer_names, "observers to run (types or names, comma-separated); "
                      "default: those of the scene")->delimiter(',');
  analyze->add_option("--scene", analysis_scene, "take materials and observers from this scene instead of the one stored in the file");
  analyze->add_option("--snapshot", which, "which snapshots: all (default), last, or a step number");
  analyze->add_option("-o,--output", analysis_out, "write observer groups to this file instead of into RESULTS");
  analyze->add_option("--set", overrides, "override a key of the analysis scene, e.g. observers.force_pdf.kappa=0.4");
  analyze->add_flag("--verbose", verbose, "debug logging");

  std::string recover_path;
  auto* recover = app.add_subcommand("recover", "roll a killed run's results.h5.tmp back to its last complete flush, "
                                                "so that any HDF5 tool opens it (granframe's own readers do this themselves)");
  recover->add_option("file", recover_path, "the live results file (results.h5.tmp) or the run's output folder")
      ->required()->check(CLI::ExistingPath);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  if (show_version) {
    std::cout << "granframe " << GRANFRAME_VERSION << " (plugin ABI " << GRANFRAME_ABI_VERSION << ")\n";
    return kExitOk;
  }
  if (app.get_subcommands().empty()) {
    std::cerr << app.help();
    return kExitUsage;
  }
  auto log = make_logger(verbose);
  Registry registry;
  register_builtin_components(registry);
  try {
    PluginLoader loader(plugin_paths);
    if (plugins->parsed()) return cmd_plugins(loader, registry, json, name);
    if (recover->parsed()) return cmd_recover(recover_path);
    if (analyze->parsed())
      return cmd_analyze(loader, registry, log, results_path, analysis_scene, observer_names, which, analysis_out, overrides);

    SceneOptions opt;
    opt.overrides = overrides;
    Scene scene = load_scene_file(scene_path, opt, registry, loader);
    log->debug("plugin libraries loaded: {}", scene.libraries_loaded.empty() ? std::string("none") : fmt::format("{}", fmt::join(scene.libraries_loaded, ", ")));
    for (auto& l : loader.libraries())
      if (l.loaded) log->debug("  {} {} ({})", l.name, l.version, l.path);
    std::string cmdline;
    for (int k = 0; k < argc; ++k) cmdline += (k ? " " : "") + std::string(argv[k]);
    RunOptions ro;
    ro.output_dir = out_dir;
    ro.threads = threads;
    ro.force = force;
    ro.command_line = cmdline;
    ro.progress = run->parsed() && !quiet && !dry_run;
    ro.write_output = run->parsed() && !dry_run;
    ro.resume = resume;
    ro.stop_at_step = stop_at_step;
    omp_set_num_threads(threads);
    Simulation sim(std::move(scene), registry, ro, log);
    sim.build();
    if (check->parsed() || dry_run) {
      std::cout << sim.schedule_text();
      try {
        sim.check_timestep();
      } catch (const UsageError& e) {
        std::cerr << (scene_path.empty() ? std::string("granframe") : scene_path) << ": " << e.what() << "\n";
        return kExitUsage;
      }
      return kExitOk;
    }
    std::filesystem::create_directories(sim.output_dir());
    auto file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(sim.output_dir() + "/granframe.log", true);
    log->sinks().push_back(file_sink);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const int status = sim.run();
    if (status == kExitInterrupted) log->warn("interrupted at step {}; results closed", sim.context().step);
    return status;
  } catch (const SceneLoadError& e) {
    std::cerr << e.what() << "\n";
    return kExitUsage;
  } catch (const UsageError& e) {
    std::cerr << (scene_path.empty() ? std::string("granframe") : scene_path) << ": " << e.what() << "\n";
    return kExitUsage;
  } catch (const NumericalError& e) {
    std::cerr << e.what() << "\n" << e.diagnosis << "\n";
    return kExitUnstable;
  } catch (const std::exception& e) {
    std::cerr << "granframe: " << e.what() << "\n";
    return kExitOther;
  }
}
