// Finds plugin libraries by their .types manifests and loads only those a scene needs.
#pragma once
#include <granframe/registry.hpp>

#include <map>
#include <string>
#include <vector>

namespace granframe {

struct PluginLibrary {
  std::string name;      // "capillary" for libgranframe_capillary.so
  std::string path;      // the .so
  std::vector<std::string> types;  // from the manifest
  bool loaded = false;
  std::string version;
};

class PluginLoader {
 public:
  // Search order: explicit paths (--plugin-path), GRANFRAME_PLUGIN_PATH (colon-separated),
  // then relative to the executable (../plugins: build tree; ../lib/granframe/plugins:
  // installed) and to libgranframe_core.so (granframe/plugins beside it; ../plugins).
  explicit PluginLoader(std::vector<std::string> extra_paths = {});

  const std::vector<PluginLibrary>& libraries() const { return libs_; }
  const std::vector<std::string>& search_path() const { return paths_; }
  // The library whose manifest lists `type`, or nullptr.
  const PluginLibrary* provider(const std::string& type) const;
  const PluginLibrary* library(const std::string& name) const;
  // Every type any manifest lists (for "did you mean" and "valid types are").
  std::vector<std::string> all_types() const;

  // dlopen()s the library, checks ABI and fingerprint, registers its components. Throws
  // UsageError with a message that says what to rebuild. Loading twice is a no-op.
  void load(const std::string& name, Registry& registry);
  // Loads a library by file path (tests and out-of-tree plugins).
  void load_file(const std::string& path, Registry& registry);
  void load_all(Registry& registry);

 private:
  void scan(const std::string& dir);
  void load_library(PluginLibrary& lib, Registry& registry);
  std::vector<std::string> paths_;
  std::vector<PluginLibrary> libs_;
};

}  // namespace granframe
