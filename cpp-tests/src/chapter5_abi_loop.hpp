// The chapter 5 closed loop through the C ABI only: the library's adaptive
// controller drives the C++ plants of chapter5_plants.hpp and is measured
// against the known-model ORACLE of chapter5_oracle.hpp. Asserted per scenario:
//   - every step returns a status that carries a valid output, and u never
//     leaves [u_min, u_max] (diagnostics u equals the returned u);
//   - |dv| of the virtual control action (diagnostics v, and diagnostics dv)
//     stays within dv_max + 1e-12 every sample;
//   - iae_late <= ratio_target x the ORACLE's.
// The controller is told only what chapter5.toml says it is told: the
// structure (n_sets, na, nb, nd), the limits, the tuning and the backlash
// width; every other setting is the library's default.
#pragma once
#include <cstdio>
#include <cstring>

#include "chapter5_config.hpp"
#include "chapter5_oracle.hpp"
#include "check.hpp"
#include "fhgpc.h"

namespace chapter5 {

// The library's controller as a closed-loop controller for chapter5::run.
class AbiController {
 public:
  AbiController(const Scenario &s, FhgpcController *c) : s_(s), c_(c) {}

  double control(std::size_t k, double r, double y) {
    double u = std::numeric_limits<double>::quiet_NaN();
    const FhgpcStatus st = fhgpc_controller_step(c_, r, y, &u);
    if (st >= 0 && st < 9) ++status_count[st];
    // Statuses that promise a valid, limit-respecting output.
    const bool carries_output = st == FHGPC_STATUS_OK || st == FHGPC_STATUS_NUMERICAL ||
                                st == FHGPC_STATUS_INFEASIBLE || st == FHGPC_STATUS_TIME_LIMIT;
    if (!carries_output) ++bad_status;
    if (!(std::isfinite(u) && u >= s_.u_min && u <= s_.u_max)) ++u_outside;

    FhgpcDiagnostics d;
    std::memset(&d, 0, sizeof d);
    d.struct_size = sizeof(FhgpcDiagnostics);
    if (fhgpc_controller_diagnostics(c_, &d) != FHGPC_STATUS_OK) ++bad_diagnostics;
    if (d.steps != k + 1) ++bad_steps;
    if (!(std::isfinite(d.v) && std::isfinite(d.dv))) ++non_finite_v;
    const double tol = s_.dv_max + 1e-12;
    max_abs_diag_dv = std::max(max_abs_diag_dv, std::fabs(d.dv));
    if (!(std::fabs(d.dv) <= tol)) ++dv_over;
    if (k > 0) {
      const double jump = std::fabs(d.v - v_);
      max_abs_v_jump = std::max(max_abs_v_jump, jump);
      if (!(jump <= tol)) ++dv_over;
    }
    if (d.u != u) ++u_mismatch;
    if (d.flags & FHGPC_FLAG_FALLBACK) ++fallbacks;
    mip_nodes_max = std::max(mip_nodes_max, d.mip_nodes);
    v_ = d.v;
    return std::isfinite(u) ? u : s_.u_min;  // a NaN is counted above; keep the plant sane
  }
  double virtual_v() const { return v_; }

  long status_count[9] = {};
  long bad_status = 0, u_outside = 0, bad_diagnostics = 0, bad_steps = 0, non_finite_v = 0;
  long dv_over = 0, u_mismatch = 0, fallbacks = 0;
  double max_abs_diag_dv = 0.0, max_abs_v_jump = 0.0;
  uint32_t mip_nodes_max = 0;

 private:
  const Scenario &s_;
  FhgpcController *c_;
  double v_ = 0.0;
};

// One scenario in closed loop through the C ABI, with the assertions above.
inline void closed_loop(const char *name, double ratio_target) {
  const Scenario s = scenario(name);

  FhgpcConfig cfg;
  CHECK(scenario_config(s, &cfg) == FHGPC_STATUS_OK);

  FhgpcController *ctrl = nullptr;
  const FhgpcStatus st = fhgpc_controller_new(&cfg, &ctrl);
  CHECK(st == FHGPC_STATUS_OK);
  if (st != FHGPC_STATUS_OK || ctrl == nullptr) {
    char msg[256];
    fhgpc_last_error_message(msg, sizeof msg);
    std::printf("%s: fhgpc_controller_new failed: %s (%s)\n", name, fhgpc_status_str(st), msg);
    return;
  }

  AbiController c(s, ctrl);
  const Metrics m = run(s, c, f(s.nonlinearity, s.u_init));

  Oracle oracle(s);
  const Metrics o = run(s, oracle, f(s.nonlinearity, s.u_init));

  const double ratio = m.iae_late / o.iae_late;
  std::printf("%-18s library iae %7.1f iae_late %6.1f | ORACLE iae %7.1f iae_late %6.1f | "
              "ratio %.3f (target <= %.2f)\n",
              name, m.iae, m.iae_late, o.iae, o.iae_late, ratio, ratio_target);
  std::printf("%-18s max|dv| diag %.6f, from v %.6f; u_violation %g; statuses ok %ld "
              "numerical %ld infeasible %ld time_limit %ld other %ld; fallbacks %ld; "
              "max mip nodes %u\n",
              name, c.max_abs_diag_dv, c.max_abs_v_jump, m.u_violation,
              c.status_count[FHGPC_STATUS_OK], c.status_count[FHGPC_STATUS_NUMERICAL],
              c.status_count[FHGPC_STATUS_INFEASIBLE], c.status_count[FHGPC_STATUS_TIME_LIMIT],
              c.bad_status, c.fallbacks, c.mip_nodes_max);

  double a[1] = {0}, b[2] = {0, 0}, d[6] = {0};
  if (fhgpc_controller_model(ctrl, a, 1, b, 2, d, 6) == FHGPC_STATUS_OK) {
    std::printf("%-18s model a %.4f (plant %.4f) b [%.4f %.4f] d:", name, a[0],
                s.pole_at(s.samples() - 1), b[0], b[1]);
    for (int j = 0; j < 6; ++j) {
      const double core = s.u_min + (s.u_max - s.u_min) * j / 5.0;
      std::printf(" %.3f/%.3f", d[j], f(s.nonlinearity_at(s.samples() - 1), core));
    }
    std::printf("  (identified/true at the cores)\n");
  } else {
    CHECK(!"fhgpc_controller_model failed");
  }

  CHECK(c.bad_status == 0);
  CHECK(c.u_outside == 0);
  CHECK(m.u_violation == 0.0);
  CHECK(c.bad_diagnostics == 0);
  CHECK(c.bad_steps == 0);
  CHECK(c.non_finite_v == 0);
  CHECK(c.dv_over == 0);
  CHECK(c.u_mismatch == 0);
  CHECK(std::isfinite(m.iae_late));
  CHECK(m.iae_late <= ratio_target * o.iae_late);
  fhgpc_controller_free(ctrl);
}

}  // namespace chapter5
