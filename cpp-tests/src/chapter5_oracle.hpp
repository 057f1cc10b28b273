// The known-model reference controller (ORACLE) of the chapter 5 harness,
// written with Eigen and nothing of the library: a GPC on the virtual input v
// that knows the plant exactly,
//
//   y(k) = a y(k-1) + (1 - a) v(k - nd - 1),   nd = delay,
//
// minimising  sum_{j=nd+1}^{nd+hp} (y^(k+j) - r(k))^2 + lambda sum_{i<hc} dv(k+i)^2
// subject to |dv| <= dv_max and v in [f(u_min), f(u_max)] over the moves
// (the set point is held over the window), solved exactly by enumerating active
// sets; then u = f^-1(v) by bisection and, with backlash of width w, the exact
// inverse: command u_a* +- w/2 in the direction of motion.
#pragma once
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "chapter5_plants.hpp"

namespace chapter5 {

// u in [lo, hi] with f(u) = v for an increasing f, by bisection to the last bit.
inline double f_inverse(Nonlinearity n, double v, double lo, double hi) {
  if (v <= f(n, lo)) return lo;
  if (v >= f(n, hi)) return hi;
  for (int it = 0; it < 200 && hi - lo > 0.0; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (f(n, mid) < v ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// min 1/2 x'Hx + g'x  s.t.  C x <= d, H positive definite, by enumerating every
// set of at most n active rows: each candidate solves its KKT system, and the
// feasible candidate of least cost is the optimum (the problem is strictly
// convex, so the optimum is the equality-constrained solution of its own
// active set). Exponential in n: meant for n <= 3.
inline Eigen::VectorXd qp_by_enumeration(const Eigen::MatrixXd &H, const Eigen::VectorXd &g,
                                         const Eigen::MatrixXd &C, const Eigen::VectorXd &d,
                                         double feas_tol = 1e-10) {
  const int n = static_cast<int>(H.rows());
  const int m = static_cast<int>(C.rows());
  if (n > 3 || m > 24) throw std::invalid_argument("qp_by_enumeration: n > 3 or m > 24");
  // Bounded sizes keep the candidates on the stack: the ORACLE solves
  // millions of these small systems per run.
  using Kkt = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  using KktVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;
  Vec best;
  double best_cost = std::numeric_limits<double>::infinity();
  int rows[3];
  // Every subset of {0..m-1} of size <= n, as a bit mask.
  for (unsigned long mask = 0; mask < (1ul << m); ++mask) {
    int s = 0;
    for (int i = 0; i < m && s <= n; ++i)
      if (mask & (1ul << i)) {
        if (s < n) rows[s] = i;
        ++s;
      }
    if (s > n) continue;
    Kkt K = Kkt::Zero(n + s, n + s);
    KktVec rhs(n + s);
    K.topLeftCorner(n, n) = H;
    rhs.head(n) = -g;
    for (int i = 0; i < s; ++i) {
      K.block(n + i, 0, 1, n) = C.row(rows[i]);
      K.block(0, n + i, n, 1) = C.row(rows[i]).transpose();
      rhs(n + i) = d(rows[i]);
    }
    Eigen::FullPivLU<Kkt> lu(K);
    if (lu.rank() < n + s) continue;  // dependent active rows
    const KktVec sol = lu.solve(rhs);
    const Vec x = sol.head(n);
    bool feasible = true;
    for (int i = 0; i < m && feasible; ++i) feasible = C.row(i).dot(x) - d(i) <= feas_tol;
    if (!feasible) continue;
    const double cost = 0.5 * x.dot(H * x) + g.dot(x);
    if (cost < best_cost) {
      best_cost = cost;
      best = x;
    }
  }
  if (best.size() == 0) throw std::runtime_error("qp_by_enumeration: infeasible");
  return best;
}

class Oracle {
 public:
  explicit Oracle(const Scenario &s)
      : s_(s), actuator_(s.u_min, s.u_max, s.du_max, s.backlash, s.u_init),
        v_past_(s.delay, f(s.nonlinearity_at(0), s.u_init)), u_prev_(s.u_init) {
    if (s.hc > 3 || s.hc < 1 || s.hp < 1) throw std::invalid_argument("Oracle: horizons");
    v_prev_ = v_past_.empty() ? f(s.nonlinearity_at(0), s.u_init) : v_past_.back();
  }

  // u(k) from y(k) and r(k).
  double control(std::size_t k, double r, double y) {
    const Nonlinearity fk = s_.nonlinearity_at(k);
    const double a = s_.pole_at(k);
    const double v_lo = f(fk, s_.u_min), v_hi = f(fk, s_.u_max);
    const int hp = static_cast<int>(s_.hp), hc = static_cast<int>(s_.hc);

    // Free response (v held at v(k-1)) and the effect of each move, both by
    // simulating the model forward from y(k) over y(k+1) .. y(k+nd+hp).
    const Eigen::VectorXd y0 = simulate(a, y, Eigen::VectorXd::Zero(hc)).tail(hp);
    Eigen::MatrixXd G(hp, hc);
    for (int i = 0; i < hc; ++i) {
      const Eigen::VectorXd unit = Eigen::VectorXd::Unit(hc, i);
      G.col(i) = simulate(a, y, unit).tail(hp) - y0;
    }
    const Eigen::VectorXd e0 = y0 - Eigen::VectorXd::Constant(hp, r);
    const Eigen::MatrixXd H =
        2.0 * (G.transpose() * G + s_.lambda * Eigen::MatrixXd::Identity(hc, hc));
    const Eigen::VectorXd g = 2.0 * G.transpose() * e0;

    // |dv_i| <= dv_max and v_lo <= v(k-1) + sum_{m<=i} dv_m <= v_hi.
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(4 * hc, hc);
    Eigen::VectorXd d(4 * hc);
    for (int i = 0; i < hc; ++i) {
      C(4 * i, i) = 1.0, d(4 * i) = s_.dv_max;
      C(4 * i + 1, i) = -1.0, d(4 * i + 1) = s_.dv_max;
      C.block(4 * i + 2, 0, 1, i + 1).setOnes(), d(4 * i + 2) = v_hi - v_prev_;
      C.block(4 * i + 3, 0, 1, i + 1).setConstant(-1.0), d(4 * i + 3) = v_prev_ - v_lo;
    }
    const Eigen::VectorXd dv = qp_by_enumeration(H, g, C, d);
    const double v = std::clamp(v_prev_ + dv(0), v_lo, v_hi);

    // Exact inverse of f, then of the backlash.
    const double u_a_target = f_inverse(fk, v, s_.u_min, s_.u_max);
    double u = u_a_target;
    if (s_.backlash > 0.0) {
      const double half = 0.5 * s_.backlash;
      const double u_a_prev = actuator_.output();
      if (u_a_target > u_a_prev)
        u = u_a_target + half;
      else if (u_a_target < u_a_prev)
        u = u_a_target - half;
      else
        u = u_prev_;
      u = std::clamp(u, s_.u_min, s_.u_max);
    }
    u_prev_ = u;

    // The virtual input the plant actually receives (it differs from the plan
    // only where the backlash leaves u_a short of its target).
    const double v_applied = f(fk, actuator_.apply(u));
    v_planned_ = v;
    if (!v_past_.empty()) {
      std::rotate(v_past_.begin(), v_past_.begin() + 1, v_past_.end());
      v_past_.back() = v_applied;
    }
    v_prev_ = v_applied;
    return u;
  }
  double virtual_v() const { return v_prev_; }
  double planned_v() const { return v_planned_; }

 private:
  // y(k+1) .. y(k+nd+hp) of the model from y(k), the past v and the moves.
  Eigen::VectorXd simulate(double a, double y_k, const Eigen::VectorXd &moves) const {
    const int nd = static_cast<int>(s_.delay), hp = static_cast<int>(s_.hp);
    const int hc = static_cast<int>(moves.size());
    Eigen::VectorXd out(nd + hp);
    double y = y_k, v_future = v_prev_;
    for (int j = 1; j <= nd + hp; ++j) {
      // y(k+j) = a y(k+j-1) + (1-a) v(k+j-1-nd): index i = j-1-nd relative to k.
      const int i = j - 1 - nd;
      double v;
      if (i < 0) {
        v = v_past_[v_past_.size() + i];  // v(k+i), i in [-nd, -1]
      } else {
        if (i < hc) v_future += moves(i);
        v = v_future;
      }
      y = a * y + (1.0 - a) * v;
      out(j - 1) = y;
    }
    return out;
  }

  Scenario s_;
  Actuator actuator_;
  std::vector<double> v_past_;  // v(k-nd) .. v(k-1), oldest first
  double u_prev_;
  double v_prev_;
  double v_planned_ = 0.0;
};

}  // namespace chapter5
