// fhgpc_fuzzy_* against the direct formulas of the 0th-order TS model over a
// triangular Ruspini partition (seed 3.10, 3.12; eigen_pwl.hpp), on even and
// uneven cores: memberships, f(u) = sum_j mu_j(u) d_j, and the slope of the
// segment u lies on.
#include <Eigen/Dense>
#include <cstdio>
#include <random>

#include "check.hpp"
#include "eigen_pwl.hpp"
#include "fhgpc.h"

namespace {

void check_model(const Eigen::VectorXd &c, const Eigen::VectorXd &d, std::mt19937 &gen) {
  const std::size_t n = static_cast<std::size_t>(c.size());
  FhgpcFuzzy *fz = nullptr;
  const FhgpcStatus st = fhgpc_fuzzy_new(c.data(), d.data(), n, &fz);
  CHECK(st == FHGPC_STATUS_OK && fz != nullptr);
  if (fz == nullptr) return;
  std::size_t n_out = 0;
  CHECK(fhgpc_fuzzy_n_sets(fz, &n_out) == FHGPC_STATUS_OK && n_out == n);
  Eigen::VectorXd back(n);
  CHECK(fhgpc_fuzzy_consequents(fz, back.data(), n) == FHGPC_STATUS_OK);
  CHECK((back - d).cwiseAbs().maxCoeff() == 0.0);

  const double span = c(c.size() - 1) - c(0);
  std::uniform_real_distribution<double> U(c(0) - 0.2 * span, c(c.size() - 1) + 0.2 * span);
  double worst_mu = 0.0, worst_f = 0.0, worst_slope = 0.0;
  std::vector<double> points;
  for (int i = 0; i < 2000; ++i) points.push_back(U(gen));
  for (Eigen::Index j = 0; j < c.size(); ++j) points.push_back(c(j));  // the cores themselves
  for (double u : points) {
    Eigen::VectorXd mu(n);
    CHECK(fhgpc_fuzzy_memberships(fz, u, mu.data(), n) == FHGPC_STATUS_OK);
    const Eigen::VectorXd mu_ref = eigen_pwl::memberships(c, u);
    worst_mu = std::max(worst_mu, (mu - mu_ref).cwiseAbs().maxCoeff());
    CHECK(std::fabs(mu.sum() - 1.0) <= 1e-14);
    CHECK((mu.array() >= 0.0).all());
    CHECK((mu.array() != 0.0).count() <= 2);

    double value = 0.0, slope = 0.0;
    CHECK(fhgpc_fuzzy_eval(fz, u, &value) == FHGPC_STATUS_OK);
    CHECK(fhgpc_fuzzy_slope(fz, u, &slope) == FHGPC_STATUS_OK);
    const double scale = 1.0 + d.cwiseAbs().maxCoeff();
    worst_f = std::max(worst_f, std::fabs(value - mu_ref.dot(d)) / scale);
    const double slope_ref = eigen_pwl::slope(c, d, u);
    worst_slope = std::max(worst_slope, std::fabs(slope - slope_ref) / (1.0 + std::fabs(slope_ref)));
  }
  // Exactly d_j at core c_j.
  for (Eigen::Index j = 0; j < c.size(); ++j) {
    double value = 0.0;
    CHECK(fhgpc_fuzzy_eval(fz, c(j), &value) == FHGPC_STATUS_OK);
    CHECK(value == d(j));
  }
  std::printf("n_sets %zu: max |mu - direct| %.2e, max rel |f - direct| %.2e, "
              "max rel |slope - direct| %.2e\n",
              n, worst_mu, worst_f, worst_slope);
  CHECK(worst_mu <= 1e-13);
  CHECK(worst_f <= 1e-13);
  CHECK(worst_slope <= 1e-9);

  // New consequents in place: evaluation follows them.
  const Eigen::VectorXd d2 = d.reverse();
  CHECK(fhgpc_fuzzy_set_consequents(fz, d2.data(), n) == FHGPC_STATUS_OK);
  const double u_mid = 0.5 * (c(0) + c(1));
  double value = 0.0;
  CHECK(fhgpc_fuzzy_eval(fz, u_mid, &value) == FHGPC_STATUS_OK);
  CHECK_NEAR(value, 0.5 * (d2(0) + d2(1)), 1e-14 * (1.0 + d2.cwiseAbs().maxCoeff()));
  fhgpc_fuzzy_free(fz);
}

}  // namespace

int main() {
  std::mt19937 gen(2024);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  // The chapter 5 partition: 6 cores evenly spaced over [0, 1], d = f at the cores.
  {
    Eigen::VectorXd c = Eigen::VectorXd::LinSpaced(6, 0.0, 1.0);
    Eigen::VectorXd d(6);
    for (int j = 0; j < 6; ++j) d(j) = std::log(30.0 * c(j) + 1.0) / 3.43;
    check_model(c, d, gen);
  }
  // Uneven cores and arbitrary (non-monotone) consequents, several sizes.
  for (int n : {2, 3, 7, 16}) {
    Eigen::VectorXd gaps = (Eigen::VectorXd::Random(n).array() + 1.1).matrix();
    Eigen::VectorXd c(n);
    c(0) = U(gen);
    for (int j = 1; j < n; ++j) c(j) = c(j - 1) + gaps(j);
    Eigen::VectorXd d(n);
    for (int j = 0; j < n; ++j) d(j) = U(gen);
    check_model(c, d, gen);
  }
  return fhgpc_test::finish("test_crosscheck_fuzzy");
}
