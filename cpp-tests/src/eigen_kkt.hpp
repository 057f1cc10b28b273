// Optimality of a convex QP's solution checked in Eigen from the KKT
// conditions alone, without trusting any multipliers the solver reports:
//
//   minimise ½ xᵀHx + fᵀx   s.t.  A_eq x = b_eq,  A x <= b,  lb <= x <= ub
//
// All inequalities are stacked as G x <= h. At x, the rows with residual
// within `active_tol` are taken as active, and the multipliers are the
// non-negative least-squares solution of
//   H x + f + A_eqᵀ λ_eq + G_actᵀ μ = 0,  μ >= 0  (λ_eq free),
// so a small stationarity residual proves x optimal (convexity), and a large
// one proves it is not.
#pragma once
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace eigen_kkt {

// Lawson-Hanson NNLS: min |M z - t| over z with z_i >= 0 for i >= n_free
// (the first n_free entries are free).
inline Eigen::VectorXd nnls(const Eigen::MatrixXd &M, const Eigen::VectorXd &t, int n_free) {
  const int n = static_cast<int>(M.cols());
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(n, false);
  for (int i = 0; i < n_free; ++i) passive[i] = true;
  auto solve_passive = [&](Eigen::VectorXd &s) {
    std::vector<int> idx;
    for (int i = 0; i < n; ++i)
      if (passive[i]) idx.push_back(i);
    s = Eigen::VectorXd::Zero(n);
    if (idx.empty()) return;
    Eigen::MatrixXd Mp(M.rows(), static_cast<Eigen::Index>(idx.size()));
    for (std::size_t j = 0; j < idx.size(); ++j) Mp.col(j) = M.col(idx[j]);
    const Eigen::VectorXd sp = Mp.completeOrthogonalDecomposition().solve(t);
    for (std::size_t j = 0; j < idx.size(); ++j) s(idx[j]) = sp(j);
  };
  solve_passive(z);
  for (int outer = 0; outer < 3 * n + 10; ++outer) {
    const Eigen::VectorXd w = M.transpose() * (t - M * z);
    int best = -1;
    double best_w = 1e-14 * (1.0 + M.norm() * t.norm());
    for (int i = n_free; i < n; ++i)
      if (!passive[i] && w(i) > best_w) best_w = w(i), best = i;
    if (best < 0) break;
    passive[best] = true;
    for (int inner = 0; inner < 3 * n + 10; ++inner) {
      Eigen::VectorXd s;
      solve_passive(s);
      bool ok = true;
      for (int i = n_free; i < n; ++i)
        if (passive[i] && s(i) <= 0.0) ok = false;
      if (ok) {
        z = s;
        break;
      }
      double alpha = 1.0;
      int blocking = -1;
      for (int i = n_free; i < n; ++i)
        if (passive[i] && s(i) <= 0.0 && z(i) / (z(i) - s(i)) <= alpha)
          alpha = z(i) / (z(i) - s(i)), blocking = i;
      z += alpha * (s - z);
      if (blocking >= 0) z(blocking) = 0.0;
      for (int i = n_free; i < n; ++i)
        if (passive[i] && z(i) <= 0.0) passive[i] = false, z(i) = 0.0;
    }
  }
  return z;
}

struct Problem {
  Eigen::MatrixXd H;
  Eigen::VectorXd f;
  Eigen::MatrixXd A_eq;  // m_eq x n (may have 0 rows)
  Eigen::VectorXd b_eq;
  Eigen::MatrixXd A;     // m x n (may have 0 rows)
  Eigen::VectorXd b;
  Eigen::VectorXd lb, ub;  // n each, +-infinity where absent (or empty: none)

  int n() const { return static_cast<int>(H.rows()); }
  double objective(const Eigen::VectorXd &x) const { return 0.5 * x.dot(H * x) + f.dot(x); }
};

struct Report {
  double primal_violation = 0.0;  // max over all constraints of the violation
  double stationarity = 0.0;      // |Hx + f + A_eqᵀλ + G_actᵀμ|, μ >= 0, relative to 1 + |Hx + f|
  int active = 0;
  Eigen::VectorXd mu;             // multipliers of the active inequality rows
};

inline Report check(const Problem &p, const Eigen::VectorXd &x, double active_tol) {
  const int n = p.n();
  Report r;
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  for (Eigen::Index i = 0; i < p.A.rows(); ++i) {
    if (std::isinf(p.b(i))) continue;
    rows.push_back(p.A.row(i)), rhs.push_back(p.b(i));
  }
  for (int i = 0; i < p.lb.size(); ++i)
    if (std::isfinite(p.lb(i))) {
      Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(n);
      e(i) = -1.0;
      rows.push_back(e), rhs.push_back(-p.lb(i));
    }
  for (int i = 0; i < p.ub.size(); ++i)
    if (std::isfinite(p.ub(i))) {
      Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(n);
      e(i) = 1.0;
      rows.push_back(e), rhs.push_back(p.ub(i));
    }
  std::vector<int> act;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double res = rows[i].dot(x) - rhs[i];
    r.primal_violation = std::max(r.primal_violation, res);
    if (res >= -active_tol * (1.0 + std::fabs(rhs[i]))) act.push_back(static_cast<int>(i));
  }
  if (p.A_eq.rows() > 0)
    r.primal_violation =
        std::max(r.primal_violation, (p.A_eq * x - p.b_eq).cwiseAbs().maxCoeff());
  const int m_eq = static_cast<int>(p.A_eq.rows());
  const int na = static_cast<int>(act.size());
  Eigen::MatrixXd M(n, m_eq + na);
  if (m_eq > 0) M.leftCols(m_eq) = p.A_eq.transpose();
  for (int j = 0; j < na; ++j) M.col(m_eq + j) = rows[act[j]].transpose();
  const Eigen::VectorXd grad = p.H * x + p.f;
  const Eigen::VectorXd z = nnls(M, -grad, m_eq);
  r.stationarity = (grad + M * z).norm() / (1.0 + grad.norm());
  r.active = na;
  r.mu = z.tail(na);
  return r;
}

}  // namespace eigen_kkt
