// The kinetic energy (translation and rotation) of the owned spheres, shared by the kernel's
// series and the guards.
#pragma once
#include <granframe/particles.hpp>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace granframe::kinetic {

// Summed per fixed chunk of spheres, then the chunks in order: the same bits for any thread
// count, and each thread reads the spheres it moves (one thread reading them all, every
// guard check and series row, made them travel between the cores).
constexpr std::size_t kKineticChunk = 1024;
inline std::size_t kinetic_chunk_count(const ParticleStore& p) { return (p.owned() + kKineticChunk - 1) / kKineticChunk; }
inline double chunk_kinetic_energy(const ParticleStore& p, std::size_t k) {
  double e = 0;
  for (std::size_t i = k * kKineticChunk; i < std::min(p.owned(), (k + 1) * kKineticChunk); ++i)
    e += 0.5 * p.mass[i] * p.velocity[i].squaredNorm() + 0.5 * p.inertia[i] * p.angular_velocity[i].squaredNorm();
  return e;
}
// The chunks' partial sums in chunk order (Simulation::kinetic_energy, Guards::check).
inline double sum_in_order(const std::vector<double>& partial) {
  double e = 0;
  for (double v : partial) e += v;
  return e;
}

// The owned spheres' kinetic energy over `chunks` (scratch kept by the caller).
inline double total(const ParticleStore& p, std::vector<double>& chunks) {
  const std::size_t n = kinetic_chunk_count(p);
  chunks.assign(n, 0.0);
  double* partial = chunks.data();
#pragma omp parallel for schedule(static) if (p.owned() > 4096)
  for (std::size_t k = 0; k < n; ++k) partial[k] = chunk_kinetic_energy(p, k);
  return sum_in_order(chunks);
}

}  // namespace granframe::kinetic
