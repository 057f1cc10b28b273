// Fault scenarios through the C ABI, with "nothing lost" assertions (the
// Rust side is crates/fhgpc/tests/faults.rs): NaN bursts with GOOD quality
// (rejected, state untouched), BAD bursts of finite garbage (held, time
// advances), a frozen sensor, an actuator stuck with and without read-back,
// 500 samples in MANUAL then AUTO (bumpless), an output step, a one-sample
// spike (held as an outlier, not learned), a restart
// from saved state mid-run (the continued run equals the uninterrupted one
// to 1e-12), and 20 000 samples at a constant set point then a step (the
// model does not drift). A NaN y with BAD quality is test_faults_quality.
#include <cmath>
#include <cstdio>
#include <vector>

#include "check.hpp"
#include "fault_rig.hpp"

using namespace fhgpc_test;

namespace {

void nan_bursts_with_good_quality() {
  for (int len : {1, 20, 200}) {
    std::printf("NaN burst of %d, GOOD quality\n", len);
    Rig rig;
    const uint64_t steps = rig.steps();
    const double u0 = rig.u;
    // the state before, to compare the continuation with
    size_t n = 0;
    fhgpc_controller_save(rig.c, nullptr, 0, &n);
    std::vector<uint8_t> buf(n);
    CHECK(fhgpc_controller_save(rig.c, buf.data(), n, &n) == FHGPC_STATUS_OK);
    for (int k = 0; k < len; ++k) {
      FhgpcStepOutput out;
      CHECK(rig.sample(0.4, qnan(), FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan(), &out) ==
            FHGPC_STATUS_INVALID_INPUT);
      CHECK(out.u == u0);
    }
    CHECK(rig.steps() == steps);
    FhgpcController *twin = nullptr;
    CHECK(fhgpc_controller_load(buf.data(), n, &twin) == FHGPC_STATUS_OK);
    int differ = 0;
    for (int k = 0; k < 50; ++k) {
      double ua = 0, ub = 0;
      const double y = rig.plant.y;
      CHECK(fhgpc_controller_step(rig.c, 0.4, y, &ua) == FHGPC_STATUS_OK);
      CHECK(fhgpc_controller_step(twin, 0.4, y, &ub) == FHGPC_STATUS_OK);
      if (ua != ub) ++differ;
      rig.u = ua;
      rig.plant.step(ua);
    }
    CHECK(differ == 0);
    fhgpc_controller_free(twin);
    rig.settles(0.4, 300, "after the burst");
  }
}

void bad_bursts_of_garbage() {
  for (int len : {1, 20, 200}) {
    std::printf("BAD burst of %d (finite garbage y)\n", len);
    Rig rig;
    const uint64_t steps = rig.steps();
    const double u0 = rig.u;
    const std::vector<double> model = model_of(rig.c, rig.cfg);
    for (int k = 0; k < len; ++k) {
      FhgpcStepOutput out;
      CHECK(rig.sample(0.4, -7.0, FHGPC_QUALITY_BAD, FHGPC_MODE_AUTO, qnan(), &out) ==
            FHGPC_STATUS_OK);
      CHECK(out.u == u0);
      CHECK((out.flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0);
    }
    CHECK(rig.steps() == steps + static_cast<uint64_t>(len));
    CHECK(model_of(rig.c, rig.cfg) == model);
    rig.settles(0.4, 300, "after the burst");
  }
}

void frozen_sensor() {
  std::printf("frozen sensor, 300 samples, set point moved meanwhile\n");
  Rig rig;
  const uint64_t steps = rig.steps();
  const double frozen = rig.plant.y;
  for (int k = 0; k < 300; ++k)
    CHECK(rig.sample(k < 100 ? 0.4 : 0.5, frozen, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan()) ==
          FHGPC_STATUS_OK);
  CHECK(rig.steps() == steps + 300);
  rig.settles(0.5, 600, "after the sensor recovered");
}

void stuck_actuator() {
  for (bool reported : {true, false}) {
    std::printf("actuator stuck for 300 samples, position %s\n",
                reported ? "read back" : "not reported");
    Rig rig;
    rig.stuck = rig.u;
    const uint64_t steps = rig.steps();
    for (int k = 0; k < 300; ++k)
      CHECK(rig.sample(0.55, rig.plant.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO,
                       reported ? rig.stuck : qnan()) == FHGPC_STATUS_OK);
    CHECK(rig.steps() == steps + 300);
    rig.stuck = qnan();
    rig.settles(0.55, 600, "after the release");
  }
}

void manual_then_auto() {
  std::printf("500 samples in MANUAL, then AUTO\n");
  Rig rig;
  const uint64_t steps = rig.steps();
  const double manual = 0.3;
  for (int k = 0; k < 500; ++k) {
    FhgpcStepOutput out;
    CHECK(rig.sample(0.4, rig.plant.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_MANUAL, manual, &out) ==
          FHGPC_STATUS_OK);
    CHECK(out.u == manual);
  }
  CHECK(rig.steps() == steps + 500);
  rig.auto_step(0.4);
  std::printf("  first AUTO move %.5f (du_max %g)\n", std::fabs(rig.u - manual), rig.cfg.du_max);
  CHECK(std::fabs(rig.u - manual) <= rig.cfg.du_max + 1e-12);
  rig.settles(0.4, 400, "after MANUAL");
}

void output_step() {
  std::printf("output step of 0.1\n");
  Rig rig;
  // an additive disturbance on the measured output
  double worst = 0.0;
  for (int k = 0; k < 600; ++k) {
    CHECK(rig.sample(0.4, rig.plant.y + 0.1, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan()) ==
          FHGPC_STATUS_OK);
    if (k >= 550) worst = std::max(worst, std::fabs(rig.plant.y + 0.1 - 0.4));
  }
  std::printf("  error over the last 50 of 600 samples: %.5f\n", worst);
  CHECK(worst < 0.01);
}

// A measurement spike of +0.5 with GOOD quality is held by the outlier test
// (FHGPC_FLAG_OUTLIER on that sample only) and not learned: the static map
// at the cores stays where it was, and the loop stays settled.
void one_sample_spike() {
  std::printf("one-sample spike of +0.5\n");
  Rig rig;
  double a[8], b[8], d0[64], d1[64];
  CHECK(fhgpc_controller_model(rig.c, a, 8, b, 8, d0, 64) == FHGPC_STATUS_OK);
  FhgpcStepOutput out;
  CHECK(rig.sample(0.4, rig.plant.y + 0.5, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan(), &out) ==
        FHGPC_STATUS_OK);
  CHECK((out.flags & FHGPC_FLAG_OUTLIER) != 0u);
  for (int k = 0; k < 10; ++k) {
    CHECK(rig.sample(0.4, rig.plant.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan(), &out) ==
          FHGPC_STATUS_OK);
    CHECK((out.flags & FHGPC_FLAG_OUTLIER) == 0u);
  }
  CHECK(fhgpc_controller_model(rig.c, a, 8, b, 8, d1, 64) == FHGPC_STATUS_OK);
  double moved = 0.0;
  for (uint32_t s = 0; s < rig.cfg.n_sets; ++s) moved = std::max(moved, std::fabs(d1[s] - d0[s]));
  std::printf("  10 samples later the map at the cores moved by up to %.5f\n", moved);
  CHECK(moved < 0.01);
  rig.settles(0.4, 600, "after the spike");
}

void restart_from_saved_state() {
  std::printf("restart from saved state mid-run\n");
  Rig rig;
  size_t n = 0;
  CHECK(fhgpc_controller_save(rig.c, nullptr, 0, &n) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  std::vector<uint8_t> buf(n);
  CHECK(fhgpc_controller_save(rig.c, buf.data(), n, &n) == FHGPC_STATUS_OK);
  FhgpcController *restarted = nullptr;
  CHECK(fhgpc_controller_load(buf.data(), n, &restarted) == FHGPC_STATUS_OK);
  Plant twin = rig.plant;
  double worst = 0.0;
  for (int k = 0; k < 1500; ++k) {
    const double r = k < 500 ? 0.4 : 0.55;
    double ub = 0;
    CHECK(fhgpc_controller_step(restarted, r, twin.y, &ub) == FHGPC_STATUS_OK);
    rig.auto_step(r);
    twin.step(ub);
    worst = std::max(worst, std::fabs(rig.u - ub));
  }
  std::printf("  largest |u difference| over 1500 samples: %g\n", worst);
  CHECK(worst <= 1e-12);
  CHECK(diagnostics_of(rig.c).steps == diagnostics_of(restarted).steps);
  fhgpc_controller_free(restarted);
}

void long_constant_then_step() {
  std::printf("20 000 samples at a constant set point, then a step\n");
  Rig rig;
  const std::vector<double> m0 = model_of(rig.c, rig.cfg);
  const uint64_t steps = rig.steps();
  for (int k = 0; k < 20000; ++k) rig.auto_step(0.4);
  CHECK(rig.steps() == steps + 20000);
  const std::vector<double> m1 = model_of(rig.c, rig.cfg);
  double drift = 0.0;
  for (size_t i = 0; i < m0.size(); ++i) drift = std::max(drift, std::fabs(m1[i] - m0[i]));
  std::printf("  largest change of a model parameter: %.3g\n", drift);
  // a noise-free loop at rest carries no information: nothing may move
  CHECK(drift < 1e-3);
  rig.settles(0.55, 400, "after the step");
}

}  // namespace

int main() {
  nan_bursts_with_good_quality();
  bad_bursts_of_garbage();
  frozen_sensor();
  stuck_actuator();
  manual_then_auto();
  output_step();
  one_sample_spike();
  restart_from_saved_state();
  long_constant_then_step();
  return finish("test_faults");
}
