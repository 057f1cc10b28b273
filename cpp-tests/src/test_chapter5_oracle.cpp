// The C++ chapter 5 plants and the known-model reference controller (ORACLE)
// the closed-loop tests measure the library against. The plants are checked
// against closed forms and hand-worked actuator sequences, the ORACLE's QP
// against a brute-force grid, and the ORACLE's iae_late against the figures an
// independent implementation gives (within 1%).
#include <Eigen/Dense>
#include <cstdio>
#include <random>

#include "chapter5_oracle.hpp"
#include "check.hpp"

using namespace chapter5;

static void nonlinearities_and_inverse() {
  CHECK_NEAR(f(Nonlinearity::LogA, 1.0), std::log(31.0) / 3.43, 1e-15);
  CHECK_NEAR(f(Nonlinearity::ExpB, 1.0), std::exp(0.9), 1e-15);
  CHECK_NEAR(f(Nonlinearity::SquareC, 0.5), 0.5, 1e-15);
  CHECK_NEAR(f(Nonlinearity::Cubic, 0.5), 0.375, 1e-15);
  for (Nonlinearity n : {Nonlinearity::LogA, Nonlinearity::ExpB, Nonlinearity::SquareC,
                         Nonlinearity::Cubic}) {
    CHECK(f(n, 0.0) == 0.0);
    for (int i = 0; i <= 100; ++i) {
      const double u = i / 100.0;
      CHECK_NEAR(f_inverse(n, f(n, u), 0.0, 1.0), u, 1e-12);
    }
    // Outside the range the inverse saturates.
    CHECK(f_inverse(n, -1.0, 0.0, 1.0) == 0.0);
    CHECK(f_inverse(n, 10.0, 0.0, 1.0) == 1.0);
  }
}

static void reference_pulse() {
  const Pulse p;
  CHECK(p.at(0.0) == 0.1);
  CHECK(p.at(599.0) == 0.1);
  CHECK(p.at(600.0) == 0.7);
  CHECK(p.at(1199.0) == 0.7);
  CHECK(p.at(1200.0) == 0.1);
  CHECK(p.at(7800.0) == 0.7);
}

// Constant input from k = 0: y(k) = f(u) (1 - a^(k - delay)) for k >= delay,
// zero before (the input reaches x(delay + 1) first).
static void open_loop_step() {
  const Scenario s = scenario("system_a");
  Plant p(s);
  const double a = std::exp(-1.0 / 120.0);
  const double v = f(Nonlinearity::LogA, 0.5);
  for (std::size_t k = 0; k < 400; ++k) {
    const double expect = k <= s.delay ? 0.0 : v * (1.0 - std::pow(a, double(k - s.delay)));
    CHECK_NEAR(p.y(), expect, 1e-12);
    p.step(0.5);
  }
  // Saturation: a command above u_max acts as u_max.
  Plant q(s);
  for (int k = 0; k < 11; ++k) q.step(7.0);
  CHECK_NEAR(q.state(), (1.0 - a) * f(Nonlinearity::LogA, 1.0), 1e-15);
  CHECK(q.actuator_output() == 1.0);
}

static void backlash_by_hand() {
  Actuator act(0.0, 1.0, std::numeric_limits<double>::infinity(), 0.04, 0.0);
  CHECK_NEAR(act.apply(0.01), 0.0, 0.0);    // inside the dead band
  CHECK_NEAR(act.apply(0.5), 0.48, 1e-15);  // moving up: u - w/2
  CHECK_NEAR(act.apply(0.47), 0.48, 1e-15); // reversal inside the band: held
  CHECK_NEAR(act.apply(0.3), 0.32, 1e-15);  // moving down: u + w/2
  CHECK_NEAR(act.apply(0.0), 0.02, 1e-15);  // the lowest reachable going down
  CHECK_NEAR(act.apply(1.0), 0.98, 1e-15);
  CHECK_NEAR(act.apply(2.0), 0.98, 1e-15);  // saturation comes first
  Actuator rate(0.0, 1.0, 0.1, 0.0, 0.0);
  CHECK_NEAR(rate.apply(1.0), 0.1, 1e-15);
  CHECK_NEAR(rate.apply(1.0), 0.2, 1e-15);
}

// The varying scenario: tau and f switch at the given times.
static void varying_changes() {
  const Scenario s = scenario("varying");
  CHECK_NEAR(s.tau_at(5534), 120.0, 0.0);
  CHECK_NEAR(s.tau_at(5535), 60.0, 0.0);
  CHECK_NEAR(s.tau_at(10640), 20.0, 0.0);
  CHECK_NEAR(s.tau_at(20999), 20.0, 0.0);
  CHECK(s.nonlinearity_at(16039) == Nonlinearity::ExpB);
  CHECK(s.nonlinearity_at(16040) == Nonlinearity::Cubic);
  // One plant step at the change: x(k+1) = a_new x(k) + (1 - a_new) v(k - delay).
  Plant p(s);
  for (std::size_t k = 0; k < 5535; ++k) p.step(0.4);
  const double x = p.state();
  p.step(0.4);
  const double a_new = std::exp(-1.0 / 60.0);
  CHECK_NEAR(p.state(), a_new * x + (1.0 - a_new) * f(Nonlinearity::ExpB, 0.4), 1e-14);
}

// The enumeration QP against a fine grid on random 2-D problems with box and
// cumulative constraints like the ORACLE's.
static void qp_against_grid() {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    Eigen::Matrix2d L;
    L << 1.0 + std::fabs(U(gen)), 0.0, U(gen), 0.5 + std::fabs(U(gen));
    const Eigen::MatrixXd H = L * L.transpose();
    const Eigen::VectorXd g = Eigen::Vector2d(U(gen), U(gen)) * 2.0;
    Eigen::Matrix<double, 6, 2> C;
    C << 1, 0, -1, 0, 0, 1, 0, -1, 1, 1, -1, -1;
    Eigen::Matrix<double, 6, 1> d;
    d << 0.3, 0.3, 0.3, 0.3, 0.4 + 0.2 * U(gen), 0.4 + 0.2 * U(gen);
    const Eigen::VectorXd x = qp_by_enumeration(H, g, C, d);
    CHECK(((C * x - d).array() <= 1e-10).all());
    const double cost = 0.5 * x.dot(H * x) + g.dot(x);
    double grid_best = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 300; ++i)
      for (int j = 0; j <= 300; ++j) {
        const Eigen::Vector2d z(-0.3 + 0.002 * i, -0.3 + 0.002 * j);
        if (((C * z - d).array() > 0.0).any()) continue;
        grid_best = std::min(grid_best, 0.5 * z.dot(H * z) + g.dot(z));
      }
    CHECK(cost <= grid_best + 1e-12);
    // Every feasible point has a feasible grid point within 0.004 of it, so the
    // grid's best exceeds the optimum by at most that times the local slope.
    const double slack = 0.004 * (H * x + g).norm() + 0.5 * 0.004 * 0.004 * H.norm();
    CHECK(cost >= grid_best - slack);
  }
}

// The ORACLE's iae_late against an independent implementation's.
static void oracle_figures() {
  struct Target {
    const char *name;
    double iae_late;
  };
  const Target targets[] = {{"system_a", 335.0},
                            {"system_b", 115.2},
                            {"system_c", 142.8},
                            {"varying", 251.3},
                            {"system_a_backlash", 449.1}};
  for (const Target &t : targets) {
    const Scenario s = scenario(t.name);
    Oracle oracle(s);
    const Metrics m = run(s, oracle, f(s.nonlinearity, s.u_init));
    std::printf("ORACLE %-18s iae %7.1f  iae_late %6.1f (independent %6.1f)  max|dv| %.4f  "
                "u_violation %g\n",
                t.name, m.iae, m.iae_late, t.iae_late, m.max_abs_dv, m.u_violation);
    CHECK(std::fabs(m.iae_late - t.iae_late) <= 0.01 * t.iae_late);
    CHECK(m.max_abs_dv <= s.dv_max + 1e-12);
    CHECK(m.u_violation == 0.0);
  }
}

int main() {
  nonlinearities_and_inverse();
  reference_pulse();
  open_loop_step();
  backlash_by_hand();
  varying_changes();
  qp_against_grid();
  oracle_figures();
  return fhgpc_test::finish("test_chapter5_oracle");
}
