// The pair pipeline: each step, the geometry of every candidate row and the scatter of the rows'
// forces to the spheres, over thread shares planned at each rebuild of the pair table. A share
// reads another share's spheres only through packed ghost records and hands its forces on them
// over packed: the two exchanges MPI ranks will make across processes.
#pragma once
#include <granframe/component.hpp>

#include <cstdint>
#include <vector>

namespace granframe {

class PairPipeline {
 public:
  struct Options {
    // The inner boundaries of the shares as fractions of the spheres (RunOptions::thread_split).
    std::vector<double> thread_split;
    // Prefetch sphere j's data in the pair loops: 1, 0, or -1 to decide by the L2's size.
    int prefetch = -1;
  };
  explicit PairPipeline(Options options) : options_(std::move(options)) {}

  // The share plan for the table's current rows, and their reduced masses (constant between
  // rebuilds). Called at each rebuild, and when a component rebuilt the table (planned_for).
  void plan(const ParticleStore& particles, ContactTable& pairs);
  bool planned_for(const ContactTable& pairs) const { return planned_generation_ == pairs.generation(); }

  // Gap, normal, relative velocity and `active` of every pair row; the force columns named by
  // `clear_columns` (Interaction::ForceColumn bits) are cleared in the same pass.
  void geometry(const ParticleStore& particles, const Domain& domain, ContactTable& pairs, unsigned clear_columns);
  // The same for the particle-wall rows (and their reduced masses, the sphere's).
  static void wall_geometry(const ParticleStore& particles, const Domain& domain, ContactTable& walls);

  // The pair rows' forces and torques added to the spheres, each sphere's sum in table order
  // whatever the thread count. `set_forces`: nothing wrote the spheres' forces this step, the
  // scatter sets them. `capture_events`: each share also lists its made and broken rows (and
  // brings was_active up to date), read by detect_events. `cohesion_zero`: fn_cohesion holds 0.
  void scatter(ParticleStore& particles, ContactTable& pairs, bool cohesion_zero, bool set_forces,
               bool capture_events);
  // The wall rows' forces to their spheres and walls.
  static void scatter_walls(ParticleStore& particles, const ContactTable& walls, Domain& domain);

  // The pair table's made and broken rows of this step (ContactTable::made/broken), then the end
  // of the step's bookkeeping (was_active), both taking what the scatter captured.
  void detect_events(ContactTable& pairs);
  void end_step(ContactTable& pairs);

  // The plan, for the guards' scans and the run summary.
  int shares() const { return static_cast<int>(share_sphere_.size()) - 1; }
  std::size_t share_sphere(int k) const { return share_sphere_[k]; }
  std::size_t share_row(int k) const { return share_row_[k]; }
  std::size_t handover_rows() const { return foreign_row_.size(); }
  std::size_t ghost_spheres() const { return ghost_sphere_.size(); }

 private:
  void capture_share_events(ContactTable& pairs, int share);

  Options options_;
  std::uint64_t planned_generation_ = ~std::uint64_t{0};  // pair-table generation the plan was made for
  // Thread share k sums the forces of spheres [share_sphere_[k], share_sphere_[k+1]) over the
  // rows [share_row_[k], share_row_[k+1]); foreign_row_ lists per sphere (CSR, foreign_start_)
  // the rows of other shares that name it as j, in table order (empty with one share).
  std::vector<std::size_t> share_sphere_, share_row_;
  std::vector<std::uint32_t> foreign_start_;
  std::vector<std::uint32_t> foreign_row_;
  // The hand-over: share k's outgoing rows [handover_start_[k], handover_start_[k+1]) of
  // handover_row_ fill slot handover_slot_ (a position in foreign_row_) of handover_load_
  // (6 doubles) and handover_active_, each step before the shares sum.
  std::vector<std::uint32_t> handover_start_, handover_row_, handover_slot_;
  std::vector<double> handover_load_;
  std::vector<std::uint8_t> handover_active_;
  // Ghosts: share k's spheres named by other shares' rows, ghost_sphere_[ghost_start_[k] ..
  // ghost_start_[k+1]); ghost_of_handover_ gives each outgoing row its j's record in ghost_copy_
  // (9 doubles: x, v, w, copied by the owner before the geometry).
  std::vector<std::uint32_t> ghost_sphere_, ghost_start_, ghost_of_handover_;
  std::vector<double> ghost_copy_;
  std::vector<double> scatter_sum_;  // 6 per particle: force and torque sums
  bool sums_zeroed_ = false;         // the last scatter left every element of scatter_sum_ at 0
  // The made and broken rows of a step, found per share by the thread that scattered its forces;
  // `events_captured_`: done for this step, for the table generation `captured_generation_`.
  struct alignas(64) ShareEvents {
    std::vector<std::size_t> made, broken;
  };
  std::vector<ShareEvents> share_events_;
  bool events_captured_ = false;
  std::uint64_t captured_generation_ = 0;
};

}  // namespace granframe
