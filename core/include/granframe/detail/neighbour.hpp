// Neighbour search: a cell list with a Verlet skin. Produces candidate particle pairs and
// particle-wall pairs for the contact table, and tells when the list must be rebuilt.
#pragma once
#include <granframe/contacts.hpp>
#include <granframe/domain.hpp>
#include <granframe/particles.hpp>

#include <vector>

namespace granframe {

struct NeighbourStats {
  std::int64_t builds = 0;
  std::size_t candidate_pairs = 0;
  std::size_t candidate_wall_pairs = 0;
  std::array<int, 3> cells{0, 0, 0};
};

class NeighbourSearch {
 public:
  // skin: extra distance beyond the interaction cut-off; range: the largest distance beyond
  // contact at which any active law acts (capillary bridges), so a pair (i, j) is a candidate
  // when |x_j + shift·L - x_i| < R_i + R_j + range + skin.
  void set_skin(double skin) { skin_ = skin; }
  double skin() const { return skin_; }

  // Builds both candidate lists from scratch. Particles must lie inside the box in periodic
  // directions (the kernel wraps them first). Pairs come out with i < j, each pair once, with
  // the image shift that gives the nearest image; throws UsageError when a periodic box is
  // shorter than two cut-offs (a pair could then meet more than one image).
  // A particle-wall pair is a candidate when (x - point)·normal < R + range + skin.
  void build(const ParticleStore& particles, const Domain& domain, double range,
             std::vector<PairCandidate>& pairs, std::vector<PairCandidate>& wall_pairs);

  // True when some pair may have come within the cut-off since the last build: twice the
  // largest particle displacement, plus the largest wall displacement, plus the growth of
  // `range`, exceeds the skin. Cheap (one pass over positions); the kernel calls it every step.
  bool needs_rebuild(const ParticleStore& particles, const Domain& domain, double range) const;

  const NeighbourStats& stats() const { return stats_; }

 private:
  double skin_ = 0.0;
  double range_at_build_ = 0.0;
  std::vector<Vec3> position_at_build_;
  std::vector<Vec3> wall_point_at_build_;
  NeighbourStats stats_;
  // Scratch kept between builds so that a rebuild allocates nothing once sizes settle.
  // Particles are counting-sorted by cell so that the pair loop reads contiguous memory:
  // cell c holds sorted slots [cell_start_[c], cell_start_[c + 1]).
  struct SortedParticle {
    double x, y, z, radius;
  };
  std::vector<Index> cell_start_, cell_of_, sorted_index_;
  std::vector<SortedParticle> sorted_;
  // A periodic box that changes length moves every image pair, so the rebuild test needs it.
  Vec3 box_length_at_build_ = Vec3::Zero();
};

}  // namespace granframe
