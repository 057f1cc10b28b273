// fhgpc_qp_* and fhgpc_miqp_* against Eigen:
//   - QP minimisers satisfy the KKT conditions as Eigen checks them (its own
//     NNLS multipliers over the active rows, eigen_kkt.hpp), and the reported
//     multipliers satisfy them too (sign, stationarity, complementarity);
//   - on problems of up to 3 variables the minimiser equals the exact
//     active-set enumeration of chapter5_oracle.hpp;
//   - INFEASIBLE problems come with a Farkas certificate that Eigen verifies;
//   - MIQP optima equal the best of all binary assignments, each solved
//     exactly in Eigen.
#include <Eigen/Dense>
#include <cstdio>
#include <cstring>
#include <random>

#include "chapter5_oracle.hpp"
#include "check.hpp"
#include "eigen_kkt.hpp"
#include "fhgpc.h"

namespace {

const double inf = std::numeric_limits<double>::infinity();

struct Random {
  std::mt19937 gen;
  explicit Random(unsigned seed) : gen(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen); }
  Eigen::MatrixXd matrix(int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i < r; ++i) m(i, j) = uniform(-1.0, 1.0);
    return m;
  }
};

// A feasible strictly convex QP around a random point x0: some rows and
// bounds tight at x0, some rows switched off with +INFINITY, some bounds absent.
eigen_kkt::Problem random_problem(Random &rnd, int n, int m, int m_eq, bool bounds) {
  eigen_kkt::Problem p;
  const Eigen::MatrixXd L = rnd.matrix(n, n);
  p.H = L * L.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  p.H = (0.5 * (p.H + p.H.transpose())).eval();
  p.f = 5.0 * rnd.matrix(n, 1);
  const Eigen::VectorXd x0 = rnd.matrix(n, 1);
  p.A = rnd.matrix(m, n);
  p.b.resize(m);
  for (int i = 0; i < m; ++i) {
    const double slack = (i % 3 == 0) ? 0.0 : rnd.uniform(0.0, 0.5);
    p.b(i) = (i % 7 == 6) ? inf : p.A.row(i).dot(x0) + slack;
  }
  p.A_eq = rnd.matrix(m_eq, n);
  p.b_eq = p.A_eq * x0;
  if (bounds) {
    p.lb.resize(n), p.ub.resize(n);
    for (int i = 0; i < n; ++i) {
      p.lb(i) = (i % 4 == 3) ? -inf : x0(i) - rnd.uniform(0.0, 0.3);
      p.ub(i) = (i % 5 == 4) ? inf : x0(i) + rnd.uniform(0.0, 0.3);
    }
  }
  return p;
}

FhgpcQpProblem view(const eigen_kkt::Problem &p) {
  FhgpcQpProblem q;
  std::memset(&q, 0, sizeof q);
  q.struct_size = sizeof(FhgpcQpProblem);
  q.n = static_cast<size_t>(p.n());
  q.m = static_cast<size_t>(p.A.rows());
  q.m_eq = static_cast<size_t>(p.A_eq.rows());
  q.h = p.H.data();
  q.f = p.f.data();
  q.a = q.m ? p.A.data() : nullptr;
  q.b = q.m ? p.b.data() : nullptr;
  q.a_eq = q.m_eq ? p.A_eq.data() : nullptr;
  q.b_eq = q.m_eq ? p.b_eq.data() : nullptr;
  q.lb = p.lb.size() ? p.lb.data() : nullptr;
  q.ub = p.ub.size() ? p.ub.data() : nullptr;
  return q;
}

// The problem's inequalities and equalities as rows C x <= d, for the
// enumeration (an equality is a pair of opposite rows).
void as_rows(const eigen_kkt::Problem &p, Eigen::MatrixXd &C, Eigen::VectorXd &d) {
  const int n = p.n();
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  for (Eigen::Index i = 0; i < p.A.rows(); ++i)
    if (std::isfinite(p.b(i))) rows.push_back(p.A.row(i)), rhs.push_back(p.b(i));
  for (Eigen::Index i = 0; i < p.A_eq.rows(); ++i) {
    rows.push_back(p.A_eq.row(i)), rhs.push_back(p.b_eq(i));
    rows.push_back(-p.A_eq.row(i)), rhs.push_back(-p.b_eq(i));
  }
  for (int i = 0; i < p.lb.size(); ++i) {
    Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(n);
    e(i) = 1.0;
    if (std::isfinite(p.lb(i))) rows.push_back(-e), rhs.push_back(-p.lb(i));
    if (std::isfinite(p.ub(i))) rows.push_back(e), rhs.push_back(p.ub(i));
  }
  C.resize(static_cast<Eigen::Index>(rows.size()), n);
  d.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) C.row(i) = rows[i], d(i) = rhs[i];
}

struct Worst {
  double kkt = 0, primal = 0, reported_stationarity = 0, reported_sign = 0, complementarity = 0,
         enumeration = 0;
};

void solve_and_check(FhgpcQp *qp, const eigen_kkt::Problem &p, Worst &w) {
  const int n = p.n();
  const int m = static_cast<int>(p.A.rows()), m_eq = static_cast<int>(p.A_eq.rows());
  const FhgpcQpProblem q = view(p);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, std::nan(""));
  uint32_t iters = 0;
  const FhgpcStatus st = fhgpc_qp_solve(qp, &q, x.data(), static_cast<size_t>(n), &iters);
  CHECK(st == FHGPC_STATUS_OK);
  if (st != FHGPC_STATUS_OK) return;

  const eigen_kkt::Report r = eigen_kkt::check(p, x, 1e-8);
  w.kkt = std::max(w.kkt, r.stationarity);
  w.primal = std::max(w.primal, r.primal_violation);

  // The reported multipliers: y >= 0 on inequalities, stationarity
  // H x + f + A_eq' y_eq + A' y_A - y_lb + y_ub = 0, complementarity.
  const int total = m_eq + m + 2 * n;
  Eigen::VectorXd y(total);
  CHECK(fhgpc_qp_multipliers(qp, y.data(), static_cast<size_t>(total)) == FHGPC_STATUS_OK);
  const Eigen::VectorXd y_eq = y.head(m_eq), y_a = y.segment(m_eq, m),
                        y_lb = y.segment(m_eq + m, n), y_ub = y.tail(n);
  Eigen::VectorXd grad = p.H * x + p.f;
  Eigen::VectorXd res = grad - y_lb + y_ub;
  if (m_eq) res += p.A_eq.transpose() * y_eq;
  if (m) res += p.A.transpose() * y_a;
  w.reported_stationarity = std::max(w.reported_stationarity, res.norm() / (1.0 + grad.norm()));
  if (total > m_eq)
    w.reported_sign = std::max(w.reported_sign, -y.tail(total - m_eq).minCoeff());
  const double scale = 1.0 + y.cwiseAbs().maxCoeff();
  for (int i = 0; i < m; ++i)
    if (std::isfinite(p.b(i)))
      w.complementarity = std::max(w.complementarity,
                                   std::fabs(y_a(i) * (p.A.row(i).dot(x) - p.b(i))) / scale);
    else
      w.complementarity = std::max(w.complementarity, std::fabs(y_a(i)) / scale);
  for (int i = 0; i < p.lb.size(); ++i) {
    const double gl = std::isfinite(p.lb(i)) ? y_lb(i) * (p.lb(i) - x(i)) : y_lb(i);
    const double gu = std::isfinite(p.ub(i)) ? y_ub(i) * (x(i) - p.ub(i)) : y_ub(i);
    w.complementarity = std::max({w.complementarity, std::fabs(gl) / scale, std::fabs(gu) / scale});
  }

  if (n <= 3) {
    Eigen::MatrixXd C;
    Eigen::VectorXd d;
    as_rows(p, C, d);
    const Eigen::VectorXd xe = chapter5::qp_by_enumeration(p.H, p.f, C, d, 1e-9);
    w.enumeration = std::max(w.enumeration, (x - xe).cwiseAbs().maxCoeff() / (1.0 + xe.norm()));
  }
}

void qp_cases() {
  Random rnd(11);
  FhgpcQp *qp = nullptr;
  CHECK(fhgpc_qp_new(40, 80, 0, &qp) == FHGPC_STATUS_OK && qp != nullptr);
  if (!qp) return;
  Worst w;
  int cases = 0;
  for (int rep = 0; rep < 40; ++rep) {
    for (int n : {1, 2, 3, 6, 15, 40}) {
      const int m = (rep % 4) * n / 2 + (rep % 3);
      const int m_eq = (rep % 5 == 0 && n > 1) ? std::max(1, n / 3) : 0;
      const bool bounds = rep % 2 == 0;
      if (m + m_eq > 80) continue;
      solve_and_check(qp, random_problem(rnd, n, m, m_eq, bounds), w);
      ++cases;
    }
  }
  std::printf("QP: %d problems; worst Eigen KKT stationarity %.2e, primal violation %.2e; "
              "reported multipliers: stationarity %.2e, most negative %.2e, complementarity %.2e; "
              "vs enumeration (n <= 3) %.2e\n",
              cases, w.kkt, w.primal, w.reported_stationarity, w.reported_sign,
              w.complementarity, w.enumeration);
  CHECK(w.kkt <= 1e-9);
  CHECK(w.primal <= 1e-9);
  CHECK(w.reported_stationarity <= 1e-9);
  CHECK(w.reported_sign <= 1e-12);
  CHECK(w.complementarity <= 1e-9);
  CHECK(w.enumeration <= 1e-9);

  // A problem whose rows contradict its bounds: x_0 <= 0 by bound, x_0 + x_1 >= 1
  // and x_1 <= 0.5 by rows. The certificate must prove it in Eigen.
  eigen_kkt::Problem p;
  p.H = Eigen::Matrix2d::Identity();
  p.f = Eigen::Vector2d(0.3, -0.2);
  p.A.resize(2, 2);
  p.A << -1, -1, 0, 1;
  p.b = Eigen::Vector2d(-1.0, 0.5);
  p.A_eq.resize(0, 2);
  p.b_eq.resize(0);
  p.lb = Eigen::Vector2d(-inf, -inf);
  p.ub = Eigen::Vector2d(0.0, inf);
  const FhgpcQpProblem q = view(p);
  double x[2] = {0, 0};
  CHECK(fhgpc_qp_solve(qp, &q, x, 2, nullptr) == FHGPC_STATUS_INFEASIBLE);
  Eigen::VectorXd y(6);
  CHECK(fhgpc_qp_certificate(qp, y.data(), 6) == FHGPC_STATUS_OK);
  const Eigen::VectorXd y_a = y.head(2), y_lb = y.segment(2, 2), y_ub = y.tail(2);
  const Eigen::VectorXd combo = p.A.transpose() * y_a - y_lb + y_ub;
  double rhs = p.b.dot(y_a);
  for (int i = 0; i < 2; ++i) {
    if (std::isfinite(p.lb(i))) rhs -= p.lb(i) * y_lb(i);
    if (std::isfinite(p.ub(i))) rhs += p.ub(i) * y_ub(i);
  }
  std::printf("QP infeasible: certificate min %.2e, |A'y - y_lb + y_ub| %.2e, b'y %.6f\n",
              y.minCoeff(), combo.norm(), rhs);
  CHECK(y.minCoeff() >= -1e-12);
  CHECK(combo.norm() <= 1e-9);
  CHECK_NEAR(rhs, -1.0, 1e-9);
  CHECK(y(2) == 0.0 && y(3) == 0.0 && y(5) == 0.0);  // absent bounds
  fhgpc_qp_free(qp);
}

// MIQP: the optimum over binaries against all 2^nb assignments, each one a
// continuous QP in at most 3 variables solved exactly by enumeration.
void miqp_cases() {
  Random rnd(5);
  FhgpcMiqp *miqp = nullptr;
  CHECK(fhgpc_miqp_new(8, 16, 0, 0, &miqp) == FHGPC_STATUS_OK && miqp != nullptr);
  if (!miqp) return;
  double worst_obj = 0.0, worst_x = 0.0;
  int cases = 0;
  for (int rep = 0; rep < 30; ++rep) {
    const int nc = 1 + rep % 3, nbin = 1 + rep % 4, n = nc + nbin;
    eigen_kkt::Problem p = random_problem(rnd, n, 2 + rep % 4, 0, false);
    // Binaries in [0, 1]; continuous variables boxed so every assignment is feasible.
    p.lb = Eigen::VectorXd::Constant(n, -2.0);
    p.ub = Eigen::VectorXd::Constant(n, 2.0);
    for (int i = nc; i < n; ++i) p.lb(i) = 0.0, p.ub(i) = 1.0;
    for (Eigen::Index i = 0; i < p.A.rows(); ++i)
      if (std::isfinite(p.b(i))) p.b(i) = p.A.row(i).cwiseAbs().sum() * 2.5;  // loose rows
    // One row couples the binaries with the continuous part: sum binaries <= 1 + x_0.
    Eigen::RowVectorXd coupling = Eigen::RowVectorXd::Zero(n);
    coupling(0) = -1.0;
    coupling.tail(nbin).setOnes();
    p.A.conservativeResize(p.A.rows() + 1, n);
    p.A.row(p.A.rows() - 1) = coupling;
    p.b.conservativeResize(p.b.size() + 1);
    p.b(p.b.size() - 1) = 1.0;

    std::vector<size_t> binaries;
    for (int i = nc; i < n; ++i) binaries.push_back(static_cast<size_t>(i));
    const FhgpcQpProblem q = view(p);
    Eigen::VectorXd x(n);
    uint32_t nodes = 0;
    const FhgpcStatus st = fhgpc_miqp_solve(miqp, &q, binaries.data(), binaries.size(), nullptr,
                                            x.data(), static_cast<size_t>(n), &nodes);
    CHECK(st == FHGPC_STATUS_OK);
    if (st != FHGPC_STATUS_OK) continue;
    ++cases;

    // Brute force: fix the binaries, reduce to the continuous variables.
    double best = inf;
    Eigen::VectorXd best_x;
    for (unsigned mask = 0; mask < (1u << nbin); ++mask) {
      Eigen::VectorXd z(nbin);
      for (int i = 0; i < nbin; ++i) z(i) = (mask >> i) & 1u;
      const Eigen::MatrixXd Hcc = p.H.topLeftCorner(nc, nc);
      const Eigen::VectorXd fc = p.f.head(nc) + p.H.topRightCorner(nc, nbin) * z;
      Eigen::MatrixXd C(p.A.rows() + 2 * nc, nc);
      Eigen::VectorXd d(p.A.rows() + 2 * nc);
      C.topRows(p.A.rows()) = p.A.leftCols(nc);
      d.head(p.A.rows()) = p.b - p.A.rightCols(nbin) * z;
      for (int i = 0; i < nc; ++i) {
        C.row(p.A.rows() + 2 * i).setZero(), C(p.A.rows() + 2 * i, i) = 1.0;
        d(p.A.rows() + 2 * i) = p.ub(i);
        C.row(p.A.rows() + 2 * i + 1).setZero(), C(p.A.rows() + 2 * i + 1, i) = -1.0;
        d(p.A.rows() + 2 * i + 1) = -p.lb(i);
      }
      Eigen::VectorXd xc;
      try {
        xc = chapter5::qp_by_enumeration(Hcc, fc, C, d, 1e-12);
      } catch (const std::runtime_error &) {
        continue;  // this assignment is infeasible
      }
      Eigen::VectorXd full(n);
      full << xc, z;
      const double obj = p.objective(full);
      if (obj < best) best = obj, best_x = full;
    }
    CHECK(std::isfinite(best));
    for (int i = nc; i < n; ++i) CHECK(std::fabs(x(i) - std::round(x(i))) <= 1e-9);
    const double obj = p.objective(x);
    worst_obj = std::max(worst_obj, std::fabs(obj - best) / (1.0 + std::fabs(best)));
    worst_x = std::max(worst_x, (x - best_x).cwiseAbs().maxCoeff());
  }
  std::printf("MIQP: %d problems; worst relative objective gap to brute force %.2e, "
              "worst |x - x_brute| %.2e\n",
              cases, worst_obj, worst_x);
  CHECK(cases == 30);
  CHECK(worst_obj <= 1e-8);
  CHECK(worst_x <= 1e-6);
  fhgpc_miqp_free(miqp);
}

}  // namespace

int main() {
  qp_cases();
  miqp_cases();
  return fhgpc_test::finish("test_crosscheck_qp");
}
