// The load / self-stress split of the contact forces (self_stress.hpp; docs/analysis.md).
#include "self_stress.hpp"

#include <granframe/snapshot.hpp>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>

#include <algorithm>
#include <cmath>

namespace granframe::analysis {

namespace {

using Mat63 = Eigen::Matrix<double, 6, 3>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

Mat3 cross_matrix(const Vec3& b) {
  Mat3 m;
  m << 0, -b.z(), b.y(), b.z(), 0, -b.x(), -b.y(), b.x(), 0;
  return m;
}

// Columns of B for a force f applied at the end of branch b: the force, and its torque b x f / l.
Mat63 force_and_torque(const Vec3& b, double sign, double inv_l) {
  Mat63 m;
  m.topRows<3>() = sign * Mat3::Identity();
  m.bottomRows<3>() = sign * inv_l * cross_matrix(b);
  return m;
}

}  // namespace

SelfStressSplit split_self_stress(const Context& ctx, const SplitSettings& s) {
  const auto& p = ctx.particles;
  const auto& t = ctx.pairs;
  const std::size_t n = p.owned();
  SelfStressSplit out;

  // Rows: active pairs of owned particles; equations: the particles they touch. A particle
  // without a contact (a rattler) has no row of B, so no zero pivot or empty row to solve.
  std::vector<std::int64_t> block(n, -1);
  std::int64_t blocks = 0;
  double radius_sum = 0;
  for (std::size_t c = 0; c < t.size(); ++c) {
    if (!t.active[c] || static_cast<std::size_t>(t.i[c]) >= n || static_cast<std::size_t>(t.j[c]) >= n) continue;
    out.rows.push_back(c);
    for (Index k : {t.i[c], t.j[c]})
      if (block[k] < 0) {
        block[k] = blocks++;
        radius_sum += p.radius[k];
      }
  }
  out.n_rattlers = static_cast<std::int64_t>(n) - blocks;
  out.n_equations = 6 * blocks;
  const std::size_t m = out.rows.size();
  out.force.resize(m);
  out.load.assign(m, Vec3::Zero());
  out.self.resize(m);
  if (m == 0) return out;
  // Torques divided by the mean radius weigh like forces: the same solution, a better-scaled matrix.
  out.length_scale = radius_sum / static_cast<double>(blocks);
  const double inv_l = 1.0 / out.length_scale;

  // Per row: B's two 6x3 blocks (the kernel's branch vectors, mid-gap, as it applies torques) and W.
  std::vector<Mat63> bi(m), bj(m);
  std::vector<Mat3> w(m);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(out.n_equations);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(m * 4 * 36);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t c = out.rows[k];
    const Index i = t.i[c], j = t.j[c];
    const Vec3& nrm = t.normal[c];
    bi[k] = force_and_torque(granframe::branch_i(p.radius[i], t.gap[c], nrm), 1.0, inv_l);
    bj[k] = force_and_torque(granframe::branch_j(p.radius[j], t.gap[c], nrm), -1.0, inv_l);
    double wn = 1.0;
    if (s.weight == SplitWeight::reduced_radius) wn = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]) * inv_l;
    if (t.gap[c] > 0) wn *= s.gap_weight;
    const Mat3 nn = nrm * nrm.transpose();
    w[k] = wn * (nn + s.tangential_weight * (Mat3::Identity() - nn));
    out.force[k] = -t.normal_force(c) * nrm + t.ft[c];
    const std::int64_t oi = 6 * block[i], oj = 6 * block[j];
    rhs.segment<6>(oi) += bi[k] * out.force[k];
    rhs.segment<6>(oj) += bj[k] * out.force[k];
    const Eigen::Matrix<double, 6, 3> wi = bi[k] * w[k], wj = bj[k] * w[k];
    const Eigen::Matrix<double, 6, 6> aii = wi * bi[k].transpose(), aij = wi * bj[k].transpose(),
                                      ajj = wj * bj[k].transpose();
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) {
        entries.emplace_back(oi + a, oi + b, aii(a, b));
        entries.emplace_back(oj + a, oj + b, ajj(a, b));
        entries.emplace_back(oi + a, oj + b, aij(a, b));
        entries.emplace_back(oj + b, oi + a, aij(a, b));
      }
  }
  out.rhs_norm = rhs.norm();

  // The walls' forces and torques on the same rows: B f = -F_ext at static equilibrium.
  Eigen::VectorXd external = Eigen::VectorXd::Zero(out.n_equations);
  const auto& wt = ctx.wall_contacts;
  for (std::size_t c = 0; c < wt.size(); ++c) {
    const Index i = wt.i[c];
    if (!wt.active[c] || static_cast<std::size_t>(i) >= n || block[i] < 0) continue;
    const Vec3 f = -wt.normal_force(c) * wt.normal[c] + wt.ft[c];
    external.segment<6>(6 * block[i]) += force_and_torque(granframe::branch_i(p.radius[i], wt.gap[c], wt.normal[c]), 1.0, inv_l) * f;
  }
  out.external_norm = external.norm();
  out.unbalanced_norm = (rhs + external).norm();

  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(out.n_equations);
  if (out.rhs_norm > 0) {
    Eigen::SparseMatrix<double> a(out.n_equations, out.n_equations);
    a.setFromTriplets(entries.begin(), entries.end());
    entries = {};
    // B W B^T is singular (each cluster's rigid motions, mechanisms of particles with few
    // contacts) but B f lies in its range, so conjugate gradients converge there, never
    // dividing by a null pivot; the null components of lambda are killed by B^T below.
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setTolerance(s.tolerance);
    cg.setMaxIterations(s.max_iterations > 0 ? s.max_iterations : 10 * out.n_equations);
    cg.compute(a);
    lambda = cg.solve(rhs);
    out.iterations = cg.iterations();
    out.converged = cg.info() == Eigen::Success;
  }

  // f_load = W B^T lambda; the residual is measured on B f_load itself, not taken from the solver.
  Eigen::VectorXd achieved = Eigen::VectorXd::Zero(out.n_equations), self_net = achieved;
  double magnitude = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const Index i = t.i[out.rows[k]], j = t.j[out.rows[k]];
    const std::int64_t oi = 6 * block[i], oj = 6 * block[j];
    out.load[k] = w[k] * (bi[k].transpose() * lambda.segment<6>(oi) + bj[k].transpose() * lambda.segment<6>(oj));
    out.self[k] = out.force[k] - out.load[k];
    achieved.segment<6>(oi) += bi[k] * out.load[k];
    achieved.segment<6>(oj) += bj[k] * out.load[k];
    self_net.segment<6>(oi) += bi[k] * out.self[k];
    self_net.segment<6>(oj) += bj[k] * out.self[k];
    magnitude += out.force[k].norm();
  }
  out.residual = out.rhs_norm > 0 ? (achieved - rhs).norm() / out.rhs_norm : 0.0;
  // On the scale of a contact force: a particle whose own forces are ~0 must not blow it up.
  magnitude /= static_cast<double>(m);
  if (magnitude > 0)
    for (std::int64_t b = 0; b < blocks; ++b)
      out.self_residual = std::max(out.self_residual, self_net.segment<6>(6 * b).norm() / magnitude);
  return out;
}

}  // namespace granframe::analysis
