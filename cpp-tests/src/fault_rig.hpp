// The closed loop of the fault scenarios (test_faults, test_faults_quality):
// a controller learned and settled on the Plant of misuse_common.hpp, one
// sample at a time through fhgpc_controller_step_ex, with the contract of
// every output checked (a number within [u_min, u_max], within du_max of the
// last one in AUTO, finite diagnostics).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

namespace fhgpc_test {

struct Rig {
  FhgpcConfig cfg = small_config();
  FhgpcController *c = nullptr;
  Plant plant;
  double u = 0.0;
  // The actuator's output when stuck (NaN: it follows u).
  double stuck = qnan();

  Rig() {
    CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
    u = cfg.u_init;
    for (int k = 0; k < 600; ++k) auto_step(setpoint_at(k));
    const double e = run(0.4, 300);
    std::printf("  settled before the fault: error %.5f\n", e);
    CHECK(e < 0.01);
  }
  Rig(const Rig &) = delete;
  Rig &operator=(const Rig &) = delete;
  ~Rig() { fhgpc_controller_free(c); }

  // One call; the plant gets the returned (or held) u, or the stuck value.
  FhgpcStatus sample(double r, double y, uint32_t quality, uint32_t mode, double u_applied,
                     FhgpcStepOutput *out_copy = nullptr) {
    FhgpcStatus st;
    const FhgpcStepOutput out = step_ex(c, step_input(r, y, quality, mode, u_applied), &st);
    CHECK(out.u >= cfg.u_min && out.u <= cfg.u_max);
    if (mode == FHGPC_MODE_AUTO) CHECK(std::fabs(out.u - u) <= cfg.du_max + 1e-12);
    const FhgpcDiagnostics d = diagnostics_of(c);
    CHECK(std::isfinite(d.w) && std::isfinite(d.v) && std::isfinite(d.dv) && std::isfinite(d.u));
    u = out.u;
    plant.step(is_nan_bits(stuck) ? u : stuck);
    if (out_copy) *out_copy = out;
    return st;
  }

  void auto_step(double r) {
    CHECK(sample(r, plant.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan()) == FHGPC_STATUS_OK);
  }

  // n normal samples at r; the largest |y − r| over the last 50.
  double run(double r, int n) {
    double worst = 0.0;
    for (int k = 0; k < n; ++k) {
      auto_step(r);
      if (k + 50 >= n) worst = std::max(worst, std::fabs(plant.y - r));
    }
    return worst;
  }

  uint64_t steps() const { return diagnostics_of(c).steps; }

  // The loop settles within n samples to 0.01 of r.
  void settles(double r, int n, const char *what) {
    const double e = run(r, n);
    std::printf("  %s: error over the last 50 of %d samples after: %.5f\n", what, n, e);
    CHECK(e < 0.01);
  }
};

}  // namespace fhgpc_test
