// Direct formulas of the 0th-order TS model over a triangular Ruspini
// partition with cores c_0 < ... < c_{n-1} (seed 3.10, 3.12), the reference
// the fuzzy and inverse cross-checks compare the library against:
//   mu_j(u) = (c_{j+1} - u) / (c_{j+1} - c_j),  mu_{j+1}(u) = (u - c_j) / (c_{j+1} - c_j)
//   on [c_j, c_{j+1}], flat shoulders beyond the outer cores;
//   f(u) = sum_j mu_j(u) d_j, piecewise linear through the knots (c_j, d_j).
#pragma once
#include <Eigen/Dense>

namespace eigen_pwl {

// The segment [c_j, c_{j+1}) holding u: the first before c_0, the last from
// c_{n-1} on.
inline Eigen::Index segment_of(const Eigen::VectorXd &c, double u) {
  const Eigen::Index n = c.size();
  if (u >= c(n - 1)) return n - 2;
  Eigen::Index j = 0;
  if (u > c(0)) {
    while (!(u >= c(j) && u < c(j + 1))) ++j;
  }
  return j;
}

inline Eigen::VectorXd memberships(const Eigen::VectorXd &c, double u) {
  const Eigen::Index n = c.size();
  Eigen::VectorXd mu = Eigen::VectorXd::Zero(n);
  if (u <= c(0)) {
    mu(0) = 1.0;
  } else if (u >= c(n - 1)) {
    mu(n - 1) = 1.0;
  } else {
    const Eigen::Index j = segment_of(c, u);
    const double h = c(j + 1) - c(j);
    mu(j) = (c(j + 1) - u) / h;
    mu(j + 1) = (u - c(j)) / h;
  }
  return mu;
}

// f(u): d_0 / d_{n-1} beyond the outer cores.
inline double value(const Eigen::VectorXd &c, const Eigen::VectorXd &d, double u) {
  const Eigen::Index n = c.size();
  if (u <= c(0)) return d(0);
  if (u >= c(n - 1)) return d(n - 1);
  const Eigen::Index j = segment_of(c, u);
  const double t = (u - c(j)) / (c(j + 1) - c(j));
  return (1.0 - t) * d(j) + t * d(j + 1);
}

// The slope of the segment u lies on; the outer segments' slopes beyond the
// outer cores.
inline double slope(const Eigen::VectorXd &c, const Eigen::VectorXd &d, double u) {
  const Eigen::Index j = segment_of(c, u);
  return (d(j + 1) - d(j)) / (c(j + 1) - c(j));
}

}  // namespace eigen_pwl
