// libFuzzer entry point: any byte string given to the scene loader must be accepted or refused
// with a SceneLoadError/UsageError, never crash, hang or trip a sanitizer (tools/fuzz.sh).
#include "plugin_loader.hpp"
#include "scene.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

namespace {
struct Loader {
  granframe::Registry registry;
  granframe::PluginLoader plugins{{}};
  Loader() { granframe::register_builtin_components(registry); }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // One registry for the whole run: plugins loaded once stay loaded, as in a real process.
  static Loader loader;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    granframe::load_scene_text(text, "fuzz.yaml", {}, loader.registry, loader.plugins);
  } catch (const granframe::UsageError&) {
    // The expected outcome for malformed input.
  } catch (const std::exception&) {
    // Other exceptions are not crashes, but the CLI would report them as exit 1 instead of 2;
    // fuzz.sh counts them through GRANFRAME_FUZZ_STRICT.
    if (std::getenv("GRANFRAME_FUZZ_STRICT")) __builtin_trap();
  }
  return 0;
}
