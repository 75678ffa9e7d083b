// The split of a snapshot's particle-particle contact forces into the part that carries the load
// and a self-equilibrated part (private to the analysis plugin; docs/analysis.md, `self_stress`).
#pragma once
#include "analysis.hpp"

namespace granframe::analysis {

enum class SplitWeight { uniform, reduced_radius };

struct SplitSettings {
  SplitWeight weight = SplitWeight::uniform;
  double tangential_weight = 1.0;  // kt / kn of the norm
  double gap_weight = 1.0;         // w_c of a contact across a gap (a bridge without overlap), relative
  double tolerance = 1e-10;        // conjugate gradient: |A lambda - r| <= tolerance |r|
  std::int64_t max_iterations = 0; // 0: 10 x the number of equations
};

// B f = r: per particle with a contact, its net force and torque / l from the contacts (6 rows);
// f stacks the force on i from j of every active pair row. The load part is the minimum of
// sum_c f_c^T W_c^-1 f_c (W_c = w_c (n n^T + tangential_weight (I - n n^T))) under B f_load = B f,
// that is f_load = W B^T lambda with (B W B^T) lambda = B f; the self part f - f_load has B f_self = 0.
struct SelfStressSplit {
  std::vector<std::size_t> rows;  // pair-table rows split (active, both particles owned)
  std::vector<Vec3> force, load, self;  // force on i from j, per split row
  double length_scale = 0.0;    // l: torques enter B divided by it (m)
  double rhs_norm = 0.0;        // |B f| (N)
  double external_norm = 0.0;   // |F_ext|: wall forces and torques / l on the same rows (N)
  double unbalanced_norm = 0.0; // |B f + F_ext|: what is not balanced by walls (inertia) (N)
  double residual = 0.0;        // |B f_load - B f| / |B f| (0 when B f = 0)
  double self_residual = 0.0;   // max over particles |B f_self|_i / mean |f| of a contact
  std::int64_t iterations = 0;
  bool converged = true;
  std::int64_t n_equations = 0;  // 6 x particles with at least one split contact
  std::int64_t n_rattlers = 0;   // owned particles without one (no rows: nothing to solve)
};

SelfStressSplit split_self_stress(const Context& ctx, const SplitSettings& s);

}  // namespace granframe::analysis
