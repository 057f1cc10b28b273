// fhgpc_identifier_* against an Eigen batch least-squares fit on the same data.
//   - With forgetting 1 the RLS estimate of the generalised model (3.20) is
//     the ridge least-squares fit (ΦᵀΦ + I/p0)⁻¹ΦᵀY of y(k) on the regressor
//     (y(k−1) … y(k−na), μ(u(k−nd−1)), …, μ(u(k−nd−nb))): checked on noisy
//     data from a plant the model cannot represent exactly (log_a), where
//     nothing but the least-squares algebra makes the two agree.
//   - On noise-free data from a plant the model represents exactly (f
//     piecewise linear through the cores), the factors a, b, d extracted in
//     Eigen from the batch fit (c_js = b_j d_s up to the offsets the
//     collinear regressor leaves free, unity gain) and the identifier's
//     a, b, d agree, and both equal the plant.
//   - The one-step prediction equals the identified model's formula.
#include <Eigen/Dense>
#include <cstdio>
#include <random>

#include "check.hpp"
#include "fhgpc.h"

namespace {

// Ruspini memberships over the cores (as in test_crosscheck_fuzzy.cpp).
Eigen::VectorXd mu(const Eigen::VectorXd &c, double u) {
  const Eigen::Index n = c.size();
  Eigen::VectorXd m = Eigen::VectorXd::Zero(n);
  if (u <= c(0)) {
    m(0) = 1.0;
  } else if (u >= c(n - 1)) {
    m(n - 1) = 1.0;
  } else {
    Eigen::Index j = 0;
    while (!(u >= c(j) && u < c(j + 1))) ++j;
    m(j) = (c(j + 1) - u) / (c(j + 1) - c(j));
    m(j + 1) = 1.0 - m(j);
  }
  return m;
}

struct Data {
  std::vector<double> u, y;  // u(k), y(k), k = 0 .. N
};

// y(k) = Σ a_i y(k−i) + Σ b_j g(u(k−nd−j)), zero initial state, random
// piecewise-constant excitation in [0, 1].
template <class G>
Data simulate(const Eigen::VectorXd &a, const Eigen::VectorXd &b, int nd, G g, int n,
              double noise, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> E(0.0, 1.0);
  Data d;
  d.u.resize(n + 1), d.y.resize(n + 1);
  std::vector<double> x(n + 1, 0.0);
  double level = 0.0;
  for (int k = 0; k <= n; ++k) {
    if (k % 7 == 0) level = U(gen);
    d.u[k] = level;
  }
  for (int k = 0; k <= n; ++k) {
    double s = 0.0;
    for (int i = 1; i <= a.size(); ++i)
      if (k - i >= 0) s += a(i - 1) * x[k - i];
    for (int j = 1; j <= b.size(); ++j)
      if (k - nd - j >= 0) s += b(j - 1) * g(d.u[k - nd - j]);
    x[k] = s;
    d.y[k] = s + noise * E(gen);
  }
  return d;
}

struct Fit {
  Eigen::VectorXd theta;
  int rows;
};

// The ridge least-squares fit over every sample k whose regressor can be
// formed from the data the identifier was fed (calls k = 1 .. N passing
// u(k−1), y(k)): y(k−na) needs k >= na + 1, u(k−nd−nb) needs k >= nd + nb.
Fit batch_fit(const Data &d, const Eigen::VectorXd &cores, int na, int nb, int nd, double p0) {
  const int n_sets = static_cast<int>(cores.size());
  const int np = na + nb * n_sets;
  const int N = static_cast<int>(d.y.size()) - 1;
  const int k0 = std::max(na + 1, nd + nb);
  Eigen::MatrixXd Phi(N - k0 + 1, np);
  Eigen::VectorXd Y(N - k0 + 1);
  for (int k = k0; k <= N; ++k) {
    Eigen::VectorXd phi(np);
    for (int i = 1; i <= na; ++i) phi(i - 1) = d.y[k - i];
    for (int j = 1; j <= nb; ++j) phi.segment(na + (j - 1) * n_sets, n_sets) = mu(cores, d.u[k - nd - j]);
    Phi.row(k - k0) = phi.transpose();
    Y(k - k0) = d.y[k];
  }
  const Eigen::MatrixXd M = Phi.transpose() * Phi + Eigen::MatrixXd::Identity(np, np) / p0;
  return {M.ldlt().solve(Phi.transpose() * Y), static_cast<int>(Y.size())};
}

FhgpcIdentifier *feed(const Data &d, const Eigen::VectorXd &cores, int na, int nb, int nd,
                      double forgetting, double p0) {
  FhgpcIdentifier *id = nullptr;
  CHECK(fhgpc_identifier_new(na, nb, nd, cores.data(), static_cast<size_t>(cores.size()),
                             forgetting, p0, &id) == FHGPC_STATUS_OK);
  if (!id) return nullptr;
  for (std::size_t k = 1; k < d.y.size(); ++k)
    CHECK(fhgpc_identifier_update(id, d.u[k - 1], d.y[k]) == FHGPC_STATUS_OK);
  return id;
}

void theta_equals_least_squares() {
  const Eigen::VectorXd cores = Eigen::VectorXd::LinSpaced(6, 0.0, 1.0);
  struct Case {
    int na, nb, nd;
    double noise, p0;
  };
  const Case cases[] = {{1, 2, 10, 0.01, 100.0}, {2, 1, 0, 0.005, 1000.0}, {1, 3, 4, 0.02, 10.0}};
  for (const Case &c : cases) {
    Eigen::VectorXd a(c.na), b(c.nb);
    a.setZero();
    a(0) = 0.95;
    if (c.na > 1) a(0) = 1.2, a(1) = -0.3;
    b.setConstant((1.0 - a.sum()) / c.nb);
    const Data d = simulate(a, b, c.nd, [](double u) { return std::log(30.0 * u + 1.0) / 3.43; },
                            3000, c.noise, 17u + c.nd);
    FhgpcIdentifier *id = feed(d, cores, c.na, c.nb, c.nd, 1.0, c.p0);
    if (!id) continue;
    const int np = c.na + c.nb * 6;
    Eigen::VectorXd theta(np);
    CHECK(fhgpc_identifier_theta(id, theta.data(), np) == FHGPC_STATUS_OK);
    const Fit fit = batch_fit(d, cores, c.na, c.nb, c.nd, c.p0);
    const double err = (theta - fit.theta).cwiseAbs().maxCoeff();
    std::printf("identifier na %d nb %d nd %d noise %.3f p0 %g: %d rows, max |theta_rls - "
                "theta_ls| %.2e (|theta_ls| max %.3f)\n",
                c.na, c.nb, c.nd, c.noise, c.p0, fit.rows, err, fit.theta.cwiseAbs().maxCoeff());
    CHECK(err <= 1e-8 * (1.0 + fit.theta.cwiseAbs().maxCoeff()));
    fhgpc_identifier_free(id);
  }
}

void exact_plant_recovered() {
  const Eigen::VectorXd cores = Eigen::VectorXd::LinSpaced(6, 0.0, 1.0);
  Eigen::VectorXd d_true(6);
  d_true << 0.0, 0.30, 0.52, 0.70, 0.83, 0.95;
  auto g = [&](double u) { return mu(cores, u).dot(d_true); };
  const int na = 1, nb = 2, nd = 3;
  Eigen::VectorXd a(1), b(2);
  a << 0.9;
  b << 0.06, 0.04;  // unity gain
  const Data data = simulate(a, b, nd, g, 2000, 0.0, 3u);
  FhgpcIdentifier *id = feed(data, cores, na, nb, nd, 1.0, 1e6);
  if (!id) return;
  Eigen::VectorXd ai(1), bi(2), di(6);
  CHECK(fhgpc_identifier_model(id, ai.data(), 1, bi.data(), 2, di.data(), 6) == FHGPC_STATUS_OK);

  // Eigen: the batch fit, then the factors of c_js = b_j d_s. The gFH
  // regressor is collinear (each block of memberships sums to 1), so θ fixes
  // the c_j only up to offsets γ_j with Σ γ_j = 0: c_js = b_j d_s + γ_j.
  // Summing over j removes them, d = Σ_j c_j / Σ b with Σ b = 1 − Σ a, and
  // each b_j (with γ_j) is the least-squares fit of c_j on (d, 1).
  const Fit fit = batch_fit(data, cores, na, nb, nd, 1e6);
  const double a_ls = fit.theta(0);
  Eigen::VectorXd d_ls = Eigen::VectorXd::Zero(6);
  for (int j = 0; j < nb; ++j) d_ls += fit.theta.segment(na + j * 6, 6);
  d_ls /= 1.0 - a_ls;
  Eigen::MatrixXd D(6, 2);
  D << d_ls, Eigen::VectorXd::Ones(6);
  Eigen::VectorXd b_ls(nb);
  double worst_rank_one = 0.0;
  for (int j = 0; j < nb; ++j) {
    const Eigen::VectorXd cj = fit.theta.segment(na + j * 6, 6);
    const Eigen::Vector2d coef = (D.transpose() * D).ldlt().solve(D.transpose() * cj);
    b_ls(j) = coef(0);
    worst_rank_one = std::max(worst_rank_one, (D * coef - cj).cwiseAbs().maxCoeff());
  }
  CHECK(worst_rank_one <= 1e-6);  // the data are exact: c is rank one up to the offsets
  std::printf("exact plant: a %.6f / batch %.6f / true %.6f; b [%.6f %.6f] / batch [%.6f %.6f]; "
              "max |d - d_batch| %.2e, max |d - d_true| %.2e\n",
              ai(0), a_ls, a(0), bi(0), bi(1), b_ls(0), b_ls(1),
              (di - d_ls).cwiseAbs().maxCoeff(), (di - d_true).cwiseAbs().maxCoeff());
  CHECK_NEAR(ai(0), a_ls, 1e-6);
  CHECK((bi - b_ls).cwiseAbs().maxCoeff() <= 1e-6);
  CHECK((di - d_ls).cwiseAbs().maxCoeff() <= 1e-6);
  CHECK_NEAR(a_ls, a(0), 1e-6);
  CHECK((d_ls - d_true).cwiseAbs().maxCoeff() <= 1e-6);
  CHECK((b_ls - b).cwiseAbs().maxCoeff() <= 1e-6);
  CHECK_NEAR(bi.sum(), 1.0 - ai.sum(), 1e-12);

  // One-step prediction of the identified model: y^(k+1) = a y(k) +
  // b_1 f^(u(k−nd)) + b_2 f^(u(k−nd−1)), f^ = Σ d_s μ_s.
  const int N = static_cast<int>(data.y.size()) - 1;  // last update was y(N) with u(N−1)
  double y_next = std::nan("");
  CHECK(fhgpc_identifier_predict(id, data.u[N], &y_next) == FHGPC_STATUS_OK);
  const double expect = ai(0) * data.y[N] + bi(0) * mu(cores, data.u[N + 1 - nd - 1]).dot(di) +
                        bi(1) * mu(cores, data.u[N + 1 - nd - 2]).dot(di);
  std::printf("exact plant: predict %.12f, formula %.12f\n", y_next, expect);
  CHECK_NEAR(y_next, expect, 1e-10);
  fhgpc_identifier_free(id);
}

}  // namespace

int main() {
  theta_equals_least_squares();
  exact_plant_recovered();
  return fhgpc_test::finish("test_crosscheck_identifier");
}
