// fhgpc_gpc_* against an Eigen forward simulation of the CARIMA model
// (eigen_carima.hpp): for every model the prediction matrices H, P, Q must
// reproduce the simulated ŷ(k+nd+1) … ŷ(k+nd+hp) column by column and for
// random pasts and moves; the unconstrained move must equal Eigen's
// (HᵀH + λI)⁻¹Hᵀ(w − P Δv_p − Q y_p); the constrained move (rate and
// amplitude limits) must equal the exact active-set enumeration of
// chapter5_oracle.hpp on Eigen's own matrices.
#include <Eigen/Dense>
#include <cstdio>
#include <cstring>
#include <random>

#include "chapter5_oracle.hpp"
#include "check.hpp"
#include "eigen_carima.hpp"
#include "fhgpc.h"

namespace {

struct Model {
  const char *name;
  std::vector<double> a, b;
  unsigned nd, hp, hc;
  double lambda;
};

struct Worst {
  double matrices = 0, random = 0, unconstrained = 0, constrained = 0, plan = 0, free = 0,
         updated = 0;
};

Eigen::VectorXd vec(const std::vector<double> &v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

void check_model(const Model &m, std::mt19937 &gen, Worst &w) {
  const Eigen::VectorXd a = vec(m.a), b = vec(m.b);
  const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
  const int nd = static_cast<int>(m.nd), hp = static_cast<int>(m.hp), hc = static_cast<int>(m.hc);
  FhgpcGpc *g = nullptr;
  const FhgpcStatus st = fhgpc_gpc_new(na ? a.data() : nullptr, static_cast<size_t>(na), b.data(),
                                       static_cast<size_t>(nb), m.nd, m.hp, m.hc, m.lambda, &g);
  CHECK(st == FHGPC_STATUS_OK && g != nullptr);
  if (!g) return;
  size_t s_hp = 0, s_hc = 0, s_dv = 0, s_y = 0;
  CHECK(fhgpc_gpc_sizes(g, &s_hp, &s_hc, &s_dv, &s_y) == FHGPC_STATUS_OK);
  CHECK(s_hp == m.hp && s_hc == m.hc);
  CHECK(s_dv == static_cast<size_t>(nd + nb - 1) && s_y == static_cast<size_t>(na + 1));
  const int ndv = nd + nb - 1, ny = na + 1;
  Eigen::MatrixXd H(hp, hc), P(hp, ndv), Q(hp, ny);
  CHECK(fhgpc_gpc_matrices(g, H.data(), H.size(), P.data(), P.size(), Q.data(), Q.size()) ==
        FHGPC_STATUS_OK);

  // Column by column: the response to one unit entry, all else zero.
  auto window = [&](const Eigen::VectorXd &dvf, const Eigen::VectorXd &dvp,
                    const Eigen::VectorXd &yp) {
    return eigen_carima::forecast(a, b, nd, dvf, dvp, yp, nd + hp).tail(hp).eval();
  };
  const Eigen::VectorXd z_f = Eigen::VectorXd::Zero(hc), z_p = Eigen::VectorXd::Zero(ndv),
                        z_y = Eigen::VectorXd::Zero(ny);
  Eigen::MatrixXd H_ref(hp, hc), P_ref(hp, ndv), Q_ref(hp, ny);
  for (int i = 0; i < hc; ++i) H_ref.col(i) = window(Eigen::VectorXd::Unit(hc, i), z_p, z_y);
  for (int i = 0; i < ndv; ++i) P_ref.col(i) = window(z_f, Eigen::VectorXd::Unit(ndv, i), z_y);
  for (int i = 0; i < ny; ++i) Q_ref.col(i) = window(z_f, z_p, Eigen::VectorXd::Unit(ny, i));
  const double scale = 1.0 + std::max({H_ref.cwiseAbs().maxCoeff(),
                                       ndv ? P_ref.cwiseAbs().maxCoeff() : 0.0,
                                       Q_ref.cwiseAbs().maxCoeff()});
  double err = (H - H_ref).cwiseAbs().maxCoeff();
  if (ndv) err = std::max(err, (P - P_ref).cwiseAbs().maxCoeff());
  err = std::max(err, (Q - Q_ref).cwiseAbs().maxCoeff());
  w.matrices = std::max(w.matrices, err / scale);

  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto random = [&](int n) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = U(gen);
    return v;
  };
  FhgpcGpcLimits lim;
  std::memset(&lim, 0, sizeof lim);
  lim.struct_size = sizeof(FhgpcGpcLimits);
  CHECK(fhgpc_gpc_limits_default(&lim) == FHGPC_STATUS_OK);
  lim.dv_max = 0.05;
  lim.v_min = -0.3;
  lim.v_max = 0.4;
  CHECK(fhgpc_gpc_set_limits(g, &lim) == FHGPC_STATUS_OK);

  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd dvf = random(hc), dvp = 0.1 * random(ndv), yp = random(ny);
    const Eigen::VectorXd y_sim = window(dvf, dvp, yp);
    const Eigen::VectorXd y_mat = H * dvf + P * dvp + Q * yp;
    w.random = std::max(w.random, (y_sim - y_mat).cwiseAbs().maxCoeff() /
                                      (1.0 + y_sim.cwiseAbs().maxCoeff()));

    // Reference: constant, or a profile over the window.
    const bool profile = trial % 2 == 1;
    const Eigen::VectorXd wr =
        profile ? Eigen::VectorXd(random(hp)) : Eigen::VectorXd::Constant(hp, U(gen));
    const size_t w_len = profile ? static_cast<size_t>(hp) : 1;
    const Eigen::VectorXd free_ref = P_ref * dvp + Q_ref * yp;
    const Eigen::MatrixXd Hs = H_ref.transpose() * H_ref +
                               m.lambda * Eigen::MatrixXd::Identity(hc, hc);
    const Eigen::VectorXd dv_unc = Hs.ldlt().solve(H_ref.transpose() * (wr - free_ref));
    double du = std::nan("");
    CHECK(fhgpc_gpc_unconstrained_move(g, dvp.data(), ndv, yp.data(), ny, wr.data(), w_len, &du) ==
          FHGPC_STATUS_OK);
    w.unconstrained = std::max(w.unconstrained, std::fabs(du - dv_unc(0)) / (1.0 + std::fabs(dv_unc(0))));

    // Constrained: |dv| <= dv_max, v_min <= v_prev + cumsum(dv) <= v_max.
    const double v_prev = 0.05 * U(gen);
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(4 * hc, hc);
    Eigen::VectorXd d(4 * hc);
    for (int i = 0; i < hc; ++i) {
      C(4 * i, i) = 1.0, d(4 * i) = lim.dv_max;
      C(4 * i + 1, i) = -1.0, d(4 * i + 1) = lim.dv_max;
      C.block(4 * i + 2, 0, 1, i + 1).setOnes(), d(4 * i + 2) = lim.v_max - v_prev;
      C.block(4 * i + 3, 0, 1, i + 1).setConstant(-1.0), d(4 * i + 3) = v_prev - lim.v_min;
    }
    const Eigen::VectorXd dv_con = chapter5::qp_by_enumeration(
        2.0 * Hs, -2.0 * H_ref.transpose() * (wr - free_ref), C, d, 1e-12);
    double dc = std::nan("");
    CHECK(fhgpc_gpc_move(g, dvp.data(), ndv, yp.data(), ny, v_prev, wr.data(), w_len, &dc) ==
          FHGPC_STATUS_OK);
    w.constrained = std::max(w.constrained, std::fabs(dc - dv_con(0)));
    Eigen::VectorXd plan(hc), fr(hp);
    CHECK(fhgpc_gpc_plan(g, plan.data(), hc) == FHGPC_STATUS_OK);
    CHECK(fhgpc_gpc_free_response(g, fr.data(), hp) == FHGPC_STATUS_OK);
    w.plan = std::max(w.plan, (plan - dv_con).cwiseAbs().maxCoeff());
    w.free = std::max(w.free, (fr - free_ref).cwiseAbs().maxCoeff() /
                                  (1.0 + free_ref.cwiseAbs().maxCoeff()));
    CHECK(std::fabs(dc) <= lim.dv_max + 1e-12);
  }

  // A new model in place (the controller's per-sample path): the matrices
  // follow it.
  const Eigen::VectorXd a2 = 0.9 * a, b2 = 1.1 * b;
  CHECK(fhgpc_gpc_set_model(g, na ? a2.data() : nullptr, static_cast<size_t>(na), b2.data(),
                            static_cast<size_t>(nb)) == FHGPC_STATUS_OK);
  CHECK(fhgpc_gpc_matrices(g, H.data(), H.size(), P.data(), P.size(), Q.data(), Q.size()) ==
        FHGPC_STATUS_OK);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd dvf = random(hc), dvp = 0.1 * random(ndv), yp = random(ny);
    const Eigen::VectorXd y_sim =
        eigen_carima::forecast(a2, b2, nd, dvf, dvp, yp, nd + hp).tail(hp);
    const Eigen::VectorXd y_mat = H * dvf + P * dvp + Q * yp;
    w.updated = std::max(w.updated, (y_sim - y_mat).cwiseAbs().maxCoeff() /
                                        (1.0 + y_sim.cwiseAbs().maxCoeff()));
  }
  fhgpc_gpc_free(g);
}

}  // namespace

int main() {
  std::mt19937 gen(99);
  const double a_sa = std::exp(-1.0 / 120.0);
  const Model models[] = {
      // The chapter 5 plants as the controller models them (nb = 2, b2 = 0).
      {"system_a", {a_sa}, {1.0 - a_sa, 0.0}, 10, 15, 2, 0.4},
      {"system_c", {std::exp(-1.0 / 60.0)}, {1.0 - std::exp(-1.0 / 60.0), 0.0}, 10, 2, 1, 0.1},
      // The seed's identified System A (not unity gain after rounding).
      {"seed_a", {0.992}, {0.004, 0.004}, 10, 15, 2, 0.4},
      // Oscillatory second order, no dead time, long window.
      {"oscillatory", {1.5, -0.7}, {0.1, 0.1}, 0, 30, 3, 0.05},
      // Third order, three b's, odd dead time.
      {"third_order", {0.6, 0.2, -0.1}, {0.2, -0.05, 0.15}, 7, 12, 3, 1.0},
      // FIR (na = 0), lambda = 0.
      {"fir", {}, {0.5, 0.3}, 3, 6, 2, 0.0},
      // An integrator.
      {"integrator", {1.0}, {0.3}, 2, 8, 1, 0.2},
  };
  Worst w;
  for (const Model &m : models) check_model(m, gen, w);
  std::printf("GPC: worst relative |H,P,Q - simulated columns| %.2e, |H dv_f + P dv_p + Q y_p - "
              "simulation| %.2e, unconstrained move %.2e, constrained move %.2e, plan %.2e, "
              "free response %.2e, after set_model %.2e\n",
              w.matrices, w.random, w.unconstrained, w.constrained, w.plan, w.free, w.updated);
  CHECK(w.matrices <= 1e-12);
  CHECK(w.random <= 1e-12);
  CHECK(w.unconstrained <= 1e-9);
  CHECK(w.constrained <= 1e-9);
  CHECK(w.plan <= 1e-9);
  CHECK(w.free <= 1e-12);
  CHECK(w.updated <= 1e-12);
  return fhgpc_test::finish("test_crosscheck_gpc");
}
