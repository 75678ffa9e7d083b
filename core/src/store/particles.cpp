// Particle store bookkeeping: adding, extension fields, permutation, id lookup.
#include <granframe/particles.hpp>

#include <numbers>

namespace granframe {

Index ParticleStore::add(const Vec3& x, double r, double density, std::int32_t material_index,
                         const Vec3& v, const Vec3& w, std::uint8_t fl) {
  const Index k = static_cast<Index>(size());
  id.push_back(next_id_++);
  position.push_back(x);
  velocity.push_back(v);
  angular_velocity.push_back(w);
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  radius.push_back(r);
  const double m = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  mass.push_back(m);
  inertia.push_back(0.4 * m * r * r);  // solid sphere
  material.push_back(material_index);
  flags.push_back(fl);
  for (auto& f : fields_) f.values.resize(size() * f.components, f.initial);
  id_to_local_[id.back()] = k;
  owned_count = size();
  return k;
}

int ParticleStore::register_field(const std::string& name, int components, double initial) {
  if (int s = find_field(name); s >= 0) return s;
  ExtensionField f{name, components, initial, {}};
  f.values.assign(size() * components, initial);
  fields_.push_back(std::move(f));
  return static_cast<int>(fields_.size()) - 1;
}

int ParticleStore::find_field(const std::string& name) const {
  for (std::size_t s = 0; s < fields_.size(); ++s)
    if (fields_[s].name == name) return static_cast<int>(s);
  return -1;
}

namespace {
template <class T>
void apply_order(std::vector<T>& v, std::span<const Index> order, std::vector<T>& scratch) {
  scratch.resize(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = v[order[k]];
  v.swap(scratch);
}
}  // namespace

void ParticleStore::permute(std::span<const Index> order) {
  {
    std::vector<GlobalId> s;
    apply_order(id, order, s);
  }
  {
    std::vector<Vec3> s;
    apply_order(position, order, s);
    apply_order(velocity, order, s);
    apply_order(angular_velocity, order, s);
    apply_order(force, order, s);
    apply_order(torque, order, s);
  }
  {
    std::vector<double> s;
    apply_order(radius, order, s);
    apply_order(mass, order, s);
    apply_order(inertia, order, s);
  }
  {
    std::vector<std::int32_t> s;
    apply_order(material, order, s);
  }
  {
    std::vector<std::uint8_t> s;
    apply_order(flags, order, s);
  }
  for (auto& f : fields_) {
    std::vector<double> s(f.values.size());
    const int c = f.components;
    for (std::size_t k = 0; k < order.size(); ++k)
      for (int q = 0; q < c; ++q) s[k * c + q] = f.values[order[k] * c + q];
    f.values.swap(s);
  }
  rebuild_id_map();
}

Index ParticleStore::local(GlobalId gid) const {
  auto it = id_to_local_.find(gid);
  return it == id_to_local_.end() ? -1 : it->second;
}

void ParticleStore::rebuild_id_map() {
  id_to_local_.clear();
  for (std::size_t k = 0; k < id.size(); ++k) id_to_local_[id[k]] = static_cast<Index>(k);
}

// Parallel with the same static split over spheres as the integrator and the force scatter: each
// thread clears the rows it will write, so they stay in its core's cache (cleared by one thread,
// the other's rows had to travel back between cores every step).
void ParticleStore::clear_forces() {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(force.size());
  double* __restrict f = reinterpret_cast<double*>(force.data());
  double* __restrict t = reinterpret_cast<double*>(torque.data());
#pragma omp parallel for schedule(static) if (n > 2048)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    f[3 * i] = f[3 * i + 1] = f[3 * i + 2] = 0.0;
    t[3 * i] = t[3 * i + 1] = t[3 * i + 2] = 0.0;
  }
}

}  // namespace granframe
