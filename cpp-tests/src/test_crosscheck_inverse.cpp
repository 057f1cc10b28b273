// fhgpc_inverse_* against direct formulas of the inverse of the singleton
// model f(u) = Σ μ_j(u) d_j (seed 4.10–4.13, 4.6.1.3):
//   - exact inverse: u on the knots (d_j, c_j), linear between them, the
//     extreme core (and the clipped flag) outside [min d, max d]; increasing
//     and decreasing models;
//   - a new adaptive inverse is the exact one (θ = c, z = 0);
//   - with consistent data (v_model = f(u_applied)) θ = c is a fixed point,
//     and z follows z ← clamp(z + ξ (v − v_model) / K(u_applied), ±(c_n − c_1)),
//     K the slope of the forward segment holding u_applied; the adaptive
//     inverse is then sat(exact(v) + z);
//   - with inconsistent data, from P = p0 I, the RLS step moves only the two
//     consequents whose sets hold v_model, in proportion to their
//     memberships, and shrinks the error without changing its sign;
//   - set_forward moves the antecedents (the exact inverse follows the new
//     consequents) and keeps θ and z.
#include <Eigen/Dense>
#include <cstdio>
#include <random>

#include "check.hpp"
#include "eigen_pwl.hpp"
#include "fhgpc.h"

namespace {

// u with f(u) = v on the piecewise-linear model through (c_j, d_j), d
// strictly monotone; clipped to the extreme core outside the range.
double direct_inverse(const Eigen::VectorXd &c, const Eigen::VectorXd &d, double v, bool &clipped) {
  const Eigen::Index n = c.size();
  const bool increasing = d(n - 1) > d(0);
  const double lo = std::min(d(0), d(n - 1)), hi = std::max(d(0), d(n - 1));
  clipped = v < lo || v > hi;
  if (v <= lo) return increasing ? c(0) : c(n - 1);
  if (v >= hi) return increasing ? c(n - 1) : c(0);
  for (Eigen::Index j = 0; j + 1 < n; ++j) {
    const double a = d(j), b = d(j + 1);
    if ((v >= std::min(a, b)) && (v <= std::max(a, b)))
      return c(j) + (v - a) * (c(j + 1) - c(j)) / (b - a);
  }
  return std::nan("");
}

void exact_inverse(const Eigen::VectorXd &c, const Eigen::VectorXd &d, const char *what) {
  FhgpcInverse *inv = nullptr;
  CHECK(fhgpc_inverse_new(c.data(), d.data(), static_cast<size_t>(c.size()), 0.6, &inv) ==
        FHGPC_STATUS_OK);
  if (!inv) return;
  const double lo = d.minCoeff(), hi = d.maxCoeff(), span = hi - lo;
  double worst = 0.0, worst_adaptive = 0.0;
  int flag_mismatch = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double v = lo - 0.1 * span + 1.2 * span * i / 1000.0;
    bool clipped_ref = false;
    const double u_ref = direct_inverse(c, d, v, clipped_ref);
    double u = std::nan(""), u_ad = std::nan("");
    uint32_t clipped = 7, clipped_ad = 7;
    CHECK(fhgpc_inverse_invert_exact(inv, v, &u, &clipped) == FHGPC_STATUS_OK);
    CHECK(fhgpc_inverse_invert(inv, v, &u_ad, &clipped_ad) == FHGPC_STATUS_OK);
    worst = std::max(worst, std::fabs(u - u_ref));
    worst_adaptive = std::max(worst_adaptive, std::fabs(u_ad - u_ref));
    if ((clipped != 0) != clipped_ref) ++flag_mismatch;
    if (!clipped_ref && std::fabs(eigen_pwl::value(c, d, u) - v) > 1e-12 * (1.0 + std::fabs(v)))
      ++flag_mismatch;
  }
  std::printf("inverse (%s): max |u_exact - direct| %.2e, max |u_adaptive(new) - direct| %.2e, "
              "clipped-flag or round-trip mismatches %d\n",
              what, worst, worst_adaptive, flag_mismatch);
  CHECK(worst <= 1e-12);
  CHECK(worst_adaptive <= 1e-12);
  CHECK(flag_mismatch == 0);
  fhgpc_inverse_free(inv);
}

void adaptation() {
  const Eigen::VectorXd c = Eigen::VectorXd::LinSpaced(6, 0.0, 1.0);
  Eigen::VectorXd d(6);
  for (int j = 0; j < 6; ++j) d(j) = std::log(30.0 * c(j) + 1.0) / 3.43;  // log_a at the cores
  const double xi = 0.6;
  FhgpcInverse *inv = nullptr;
  CHECK(fhgpc_inverse_new(c.data(), d.data(), 6, xi, &inv) == FHGPC_STATUS_OK);
  if (!inv) return;
  Eigen::VectorXd theta(6);
  double z = std::nan("");
  CHECK(fhgpc_inverse_state(inv, theta.data(), 6, &z) == FHGPC_STATUS_OK);
  CHECK((theta - c).cwiseAbs().maxCoeff() == 0.0);
  CHECK(z == 0.0);

  // Consistent data: the actuator applies u_a, the forward model says
  // f(u_a), the demand was v. z integrates; θ stays at c.
  std::mt19937 gen(4);
  // u_a away from the bounds and v within reach, so anti-windup never holds z.
  std::uniform_real_distribution<double> U(0.05, 0.9), E(-0.02, 0.02);
  double z_ref = 0.0, worst_z = 0.0, worst_u = 0.0, worst_theta = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double u_a = U(gen);
    const double v_model = eigen_pwl::value(c, d, u_a);
    const double v = v_model + E(gen);
    CHECK(fhgpc_inverse_adapt(inv, v, u_a, v_model) == FHGPC_STATUS_OK);
    z_ref = std::clamp(z_ref + xi * (v - v_model) / eigen_pwl::slope(c, d, u_a), -1.0, 1.0);
    CHECK(fhgpc_inverse_state(inv, theta.data(), 6, &z) == FHGPC_STATUS_OK);
    worst_z = std::max(worst_z, std::fabs(z - z_ref));
    worst_theta = std::max(worst_theta, (theta - c).cwiseAbs().maxCoeff());
    // The adaptive inverse is the exact one shifted by z, saturated to the cores.
    const double v_next = eigen_pwl::value(c, d, U(gen));
    bool clipped = false;
    const double u_expect = std::clamp(direct_inverse(c, d, v_next, clipped) + z_ref, 0.0, 1.0);
    double u = std::nan("");
    CHECK(fhgpc_inverse_invert(inv, v_next, &u, nullptr) == FHGPC_STATUS_OK);
    worst_u = std::max(worst_u, std::fabs(u - u_expect));
  }
  std::printf("adaptive inverse, consistent data: max |z - formula| %.2e (final z %.4f), "
              "max |theta - c| %.2e, max |u - sat(exact + z)| %.2e\n",
              worst_z, z_ref, worst_theta, worst_u);
  CHECK(worst_z <= 1e-12);
  CHECK(worst_theta <= 1e-12);
  CHECK(worst_u <= 1e-12);

  // Inconsistent data on a fresh inverse (P = p0 I): u_a is not the inverse
  // of v_model. The RLS step moves only the consequents of the two sets
  // holding v_model, in proportion to their memberships, towards u_a.
  {
    FhgpcInverse *fresh = nullptr;
    CHECK(fhgpc_inverse_new(c.data(), d.data(), 6, xi, &fresh) == FHGPC_STATUS_OK);
    if (fresh) {
      const double v_model = eigen_pwl::value(c, d, 0.5);  // between d(2) and d(3)
      const double w2 = (d(3) - v_model) / (d(3) - d(2)), w3 = 1.0 - w2;
      const double u_a = 0.55;
      const double e_before = u_a - 0.5;  // g_θ(v_model) = 0.5 at θ = c
      CHECK(fhgpc_inverse_adapt(fresh, v_model, u_a, v_model) == FHGPC_STATUS_OK);
      CHECK(fhgpc_inverse_state(fresh, theta.data(), 6, nullptr) == FHGPC_STATUS_OK);
      const Eigen::VectorXd moved = theta - c;
      const double e_after = u_a - eigen_pwl::value(d, theta, v_model);  // sets cored at d, consequents θ
      int changed = 0;
      for (int j = 0; j < 6; ++j) changed += moved(j) != 0.0;
      std::printf("adaptive inverse, inconsistent pair from P = p0 I: error %.4f -> %.2e, "
                  "%d consequents moved, moved/membership %.6f %.6f\n",
                  e_before, e_after, changed, moved(2) / w2, moved(3) / w3);
      CHECK(changed == 2);
      CHECK(moved(2) > 0.0 && moved(3) > 0.0);
      CHECK_NEAR(moved(2) / w2, moved(3) / w3, 1e-12);
      CHECK(e_after > 0.0 && e_after < e_before);
      fhgpc_inverse_free(fresh);
    }
  }

  // New forward consequents: the exact inverse follows them; θ and z are kept.
  double z_kept = 0.0;
  Eigen::VectorXd theta_before(6);
  CHECK(fhgpc_inverse_state(inv, theta_before.data(), 6, &z_kept) == FHGPC_STATUS_OK);
  Eigen::VectorXd d2(6);
  for (int j = 0; j < 6; ++j) d2(j) = c(j) * std::exp(0.9 * c(j));  // exp_b at the cores
  CHECK(fhgpc_inverse_set_forward(inv, d2.data(), 6) == FHGPC_STATUS_OK);
  CHECK(fhgpc_inverse_state(inv, theta.data(), 6, &z) == FHGPC_STATUS_OK);
  CHECK((theta - theta_before).cwiseAbs().maxCoeff() == 0.0);
  CHECK(z == z_kept);
  double worst = 0.0;
  for (int i = 0; i <= 200; ++i) {
    const double v = d2(5) * i / 200.0;
    bool clipped = false;
    double u = std::nan("");
    CHECK(fhgpc_inverse_invert_exact(inv, v, &u, nullptr) == FHGPC_STATUS_OK);
    worst = std::max(worst, std::fabs(u - direct_inverse(c, d2, v, clipped)));
  }
  std::printf("after set_forward: max |u_exact - direct| %.2e\n", worst);
  CHECK(worst <= 1e-12);
  fhgpc_inverse_free(inv);
}

}  // namespace

int main() {
  const Eigen::VectorXd c = Eigen::VectorXd::LinSpaced(6, 0.0, 1.0);
  Eigen::VectorXd d(6);
  for (int j = 0; j < 6; ++j) d(j) = std::log(30.0 * c(j) + 1.0) / 3.43;
  exact_inverse(c, d, "log_a, increasing");
  Eigen::VectorXd cu(5), du(5);
  cu << -2.0, -0.5, 0.1, 1.0, 4.0;
  du << 3.0, 2.2, 2.1, -0.4, -1.0;
  exact_inverse(cu, du, "uneven cores, decreasing");
  adaptation();
  return fhgpc_test::finish("test_crosscheck_inverse");
}
