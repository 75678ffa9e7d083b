// Particle sources (private to this plugin).
#pragma once
#include <granframe/plugin.hpp>

namespace granframe::generators {

// Largest number of spheres one source may make: beyond it a scene is refused up front (exit 2)
// rather than left to exhaust memory.
inline constexpr std::size_t kMaxGeneratedSpheres = 1000000000;

// Common parameters: material and initial velocity.
int material_of(const Context& ctx, const std::string& name);

// The sources keep their validated parameters and read them when they generate.
class StoredParamsGenerator : public Generator {
 public:
  void configure(const Params& p) override { params_ = p; }

 protected:
  Params params_;
};

class RandomGenerator final : public StoredParamsGenerator {
 public:
  static void declare(Declaration& d);
  void generate(Context& ctx) override;
};

class LatticeGenerator final : public StoredParamsGenerator {
 public:
  static void declare(Declaration& d);
  void generate(Context& ctx) override;
};

class FileGenerator final : public StoredParamsGenerator {
 public:
  static void declare(Declaration& d);
  void generate(Context& ctx) override;
};

}  // namespace granframe::generators
