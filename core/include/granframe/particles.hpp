// The particle store: structure of arrays, stable global ids, plugin-registered extension fields.
#pragma once
#include <granframe/types.hpp>

#include <span>
#include <string>
#include <unordered_map>
#include <vector>

namespace granframe {

enum ParticleFlags : std::uint8_t {
  kFixed = 1,  // velocity and angular velocity are imposed: the integrator leaves them as given
};

// A named per-particle array a plugin owns (e.g. a particle's film liquid volume). The kernel
// resizes it with the store, permutes it on sorting, and writes it into every checkpoint.
struct ExtensionField {
  std::string name;
  int components = 1;
  double initial = 0.0;
  std::vector<double> values;  // size = components * particle count
};

class ParticleStore {
 public:
  // Owned particles occupy [0, owned()); ghost copies (periodic images or, later, other
  // ranks' particles) follow. Today no ghosts are created: periodicity is handled by image
  // shifts in the pair list.
  std::size_t size() const { return id.size(); }
  std::size_t owned() const { return owned_count; }

  std::vector<GlobalId> id;
  std::vector<Vec3> position, velocity, angular_velocity, force, torque;
  std::vector<double> radius, mass, inertia;
  std::vector<std::int32_t> material;
  std::vector<std::uint8_t> flags;

  // Appends one particle and returns its local index; mass and inertia from density.
  Index add(const Vec3& x, double r, double density, std::int32_t material_index,
            const Vec3& v = Vec3::Zero(), const Vec3& w = Vec3::Zero(), std::uint8_t fl = 0);

  // Registers (or returns the existing) extension field; returns its slot for field().
  int register_field(const std::string& name, int components = 1, double initial = 0.0);
  int find_field(const std::string& name) const;  // -1 if absent
  std::span<double> field(int slot) { return fields_[slot].values; }
  std::span<const double> field(int slot) const { return fields_[slot].values; }
  const std::vector<ExtensionField>& fields() const { return fields_; }
  std::vector<ExtensionField>& fields() { return fields_; }

  // Reorders every array (core and extension) so that new index k holds old index order[k].
  void permute(std::span<const Index> order);

  // Local index of a global id; -1 if not here.
  Index local(GlobalId gid) const;
  void rebuild_id_map();

  bool is_fixed(Index i) const { return flags[i] & kFixed; }
  GlobalId next_id() const { return next_id_; }
  void set_next_id(GlobalId n) { next_id_ = n; }

  void clear_forces();
  std::size_t owned_count = 0;

 private:
  std::vector<ExtensionField> fields_;
  std::unordered_map<GlobalId, Index> id_to_local_;
  GlobalId next_id_ = 0;
};

}  // namespace granframe
