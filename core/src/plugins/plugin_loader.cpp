// Plugin discovery (manifests) and loading (dlopen, ABI and fingerprint checks).
#include "plugins/plugin_loader.hpp"

#include <granframe/plugin.hpp>

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

namespace fs = std::filesystem;

namespace granframe {

namespace {
std::string executable_dir() {
  std::error_code ec;
  auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.parent_path().string();
}
// The folder of libgranframe_core.so itself: plugins sit at a fixed place relative to it in
// both layouts (build tree: lib/../plugins; installed: <libdir>/granframe/plugins), whichever
// program links the kernel. No absolute path is compiled in, so a relocated install works.
std::string core_library_dir() {
  static const char anchor = 0;
  Dl_info info{};
  if (dladdr(&anchor, &info) == 0 || !info.dli_fname) return {};
  std::error_code ec;
  auto p = fs::absolute(info.dli_fname, ec);
  return ec ? std::string() : p.lexically_normal().parent_path().string();
}
constexpr const char* kPrefix = "libgranframe_";
}  // namespace

PluginLoader::PluginLoader(std::vector<std::string> extra_paths) {
  for (auto& p : extra_paths) paths_.push_back(p);
  if (const char* env = std::getenv("GRANFRAME_PLUGIN_PATH")) {
    std::string s = env;
    std::size_t start = 0;
    while (start <= s.size()) {
      auto end = s.find(':', start);
      if (end == std::string::npos) end = s.size();
      if (end > start) paths_.push_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  if (auto d = executable_dir(); !d.empty()) {
    paths_.push_back((fs::path(d) / ".." / "plugins").lexically_normal().string());
    paths_.push_back((fs::path(d) / ".." / "lib" / "granframe" / "plugins").lexically_normal().string());
  }
  if (auto d = core_library_dir(); !d.empty()) {
    paths_.push_back((fs::path(d) / "granframe" / "plugins").lexically_normal().string());
    paths_.push_back((fs::path(d) / ".." / "plugins").lexically_normal().string());
  }
  std::vector<std::string> unique;
  for (auto& p : paths_)
    if (std::find(unique.begin(), unique.end(), p) == unique.end()) unique.push_back(p);
  paths_ = unique;
  for (auto& p : paths_) scan(p);
}

void PluginLoader::scan(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> manifests;
  for (auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".types") manifests.push_back(e.path());
  std::sort(manifests.begin(), manifests.end());
  for (auto& m : manifests) {
    std::string stem = m.stem().string();
    if (stem.rfind(kPrefix, 0) != 0) continue;
    std::string name = stem.substr(std::string(kPrefix).size());
    if (library(name)) continue;  // an earlier folder in the search path wins
    fs::path so = m.parent_path() / (stem + ".so");
    if (!fs::exists(so, ec)) continue;
    PluginLibrary lib{name, so.string(), {}, false, {}};
    std::ifstream in(m);
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) lib.types.push_back(line);
    libs_.push_back(std::move(lib));
  }
}

const PluginLibrary* PluginLoader::provider(const std::string& type) const {
  for (auto& l : libs_)
    if (std::find(l.types.begin(), l.types.end(), type) != l.types.end()) return &l;
  return nullptr;
}

const PluginLibrary* PluginLoader::library(const std::string& name) const {
  for (auto& l : libs_) if (l.name == name) return &l;
  return nullptr;
}

std::vector<std::string> PluginLoader::all_types() const {
  std::set<std::string> s;
  for (auto& l : libs_) s.insert(l.types.begin(), l.types.end());
  return {s.begin(), s.end()};
}

void PluginLoader::load(const std::string& name, Registry& registry) {
  for (auto& l : libs_)
    if (l.name == name) return load_library(l, registry);
  std::string known;
  for (auto& l : libs_) known += (known.empty() ? "" : ", ") + l.name;
  std::string where;
  for (auto& p : paths_) where += "\n  " + p;
  throw UsageError("plugin library '" + name + "' not found (known: " + known + "); searched:" + where);
}

void PluginLoader::load_file(const std::string& path, Registry& registry) {
  std::string stem = fs::path(path).stem().string();
  std::string name = stem.rfind(kPrefix, 0) == 0 ? stem.substr(std::string(kPrefix).size()) : stem;
  for (auto& l : libs_)
    if (l.path == path) return load_library(l, registry);
  libs_.push_back(PluginLibrary{name, path, {}, false, {}});
  load_library(libs_.back(), registry);
}

void PluginLoader::load_all(Registry& registry) {
  for (auto& l : libs_) load_library(l, registry);
}

void PluginLoader::load_library(PluginLibrary& lib, Registry& registry) {
  if (lib.loaded) return;
  void* handle = dlopen(lib.path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle)
    throw UsageError("cannot load plugin '" + lib.path + "': " + dlerror());
  using Entry = const PluginDescriptor* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "granframe_plugin_descriptor"));
  if (!entry) {
    dlclose(handle);
    throw UsageError("'" + lib.path +
                     "' is not a granframe plugin: it has no granframe_plugin_descriptor() entry "
                     "point (define one with GRANFRAME_PLUGIN(...) from <granframe/plugin.hpp>)");
  }
  const PluginDescriptor* d = entry();
  if (!d || d->abi_version != GRANFRAME_ABI_VERSION) {
    const int found = d ? d->abi_version : -1;
    dlclose(handle);
    throw UsageError("plugin '" + lib.path + "' was built for granframe plugin ABI " +
                     std::to_string(found) + ", this kernel has ABI " +
                     std::to_string(GRANFRAME_ABI_VERSION) + " (granframe " GRANFRAME_VERSION
                     "); rebuild the plugin against this granframe installation");
  }
  if (std::string(d->build_fingerprint) != GRANFRAME_BUILD_FINGERPRINT) {
    const std::string found = d->build_fingerprint;
    dlclose(handle);
    throw UsageError("plugin '" + lib.path + "' was built as '" + found + "' but the kernel is '" +
                     GRANFRAME_BUILD_FINGERPRINT +
                     "'; rebuild the plugin with the same compiler and granframe version");
  }
  registry.set_current_plugin(d->name);
  std::vector<std::string> before;
  for (auto* c : registry.all()) before.push_back(c->type);
  d->register_components(registry);
  registry.set_current_plugin("core");
  // The manifest promised these types: a plugin that does not deliver them is a build error.
  for (auto& t : lib.types)
    if (!registry.find(t))
      throw UsageError("plugin '" + lib.path + "' lists type '" + t +
                       "' in its manifest but does not register it; rebuild the plugin");
  lib.loaded = true;
  lib.version = d->version;
  // The handle is deliberately never closed: components' code lives in it until exit.
}

}  // namespace granframe
