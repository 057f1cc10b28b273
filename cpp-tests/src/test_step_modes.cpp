// fhgpc_controller_step_ex with every signal quality and operating mode:
// unknown values are rejected; BAD and UNCERTAIN hold the output, flag the
// rejection and learn nothing; MANUAL and TRACK return the applied input; the
// return to AUTO is bumpless (first automatic u within du_max of the last
// applied input); fhgpc_controller_step is step_ex with GOOD, AUTO and
// u_applied = NaN, bit for bit.
#include <cmath>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

namespace {

// step == step_ex(GOOD, AUTO, NaN), on twin controllers in twin loops.
void step_is_step_ex() {
  const FhgpcConfig cfg = small_config();
  FhgpcController *a = nullptr, *b = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &a) == FHGPC_STATUS_OK);
  CHECK(fhgpc_controller_new(&cfg, &b) == FHGPC_STATUS_OK);
  Plant pa, pb;
  int mismatches = 0;
  for (int k = 0; k < 200; ++k) {
    double ua = 0;
    FhgpcStatus sa = fhgpc_controller_step(a, setpoint_at(k), pa.y, &ua);
    FhgpcStatus sb;
    FhgpcStepOutput ob =
        step_ex(b, step_input(setpoint_at(k), pb.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan()), &sb);
    if (sa != sb || ua != ob.u) ++mismatches;
    pa.step(ua);
    pb.step(ob.u);
  }
  CHECK(mismatches == 0);
  CHECK(model_of(a, cfg) == model_of(b, cfg));
  fhgpc_controller_free(a);
  fhgpc_controller_free(b);
}

void qualities_and_modes() {
  const FhgpcConfig cfg = small_config();
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  Plant plant;
  double u = 0;
  for (int k = 0; k < 120; ++k) {
    CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
    plant.step(u);
  }
  FhgpcStatus st;

  // Unknown quality or mode values: rejected, output held, nothing counted.
  const uint64_t steps = diagnostics_of(c).steps;
  for (uint32_t bad : {3u, 4u, 255u, 0x80000000u, 0xFFFFFFFFu}) {
    FhgpcStepOutput o = step_ex(c, step_input(0.4, plant.y, bad, FHGPC_MODE_AUTO, qnan()), &st);
    CHECK(st == FHGPC_STATUS_INVALID_INPUT && o.u == u);
    o = step_ex(c, step_input(0.4, plant.y, FHGPC_QUALITY_GOOD, bad, qnan()), &st);
    CHECK(st == FHGPC_STATUS_INVALID_INPUT && o.u == u);
  }
  CHECK(diagnostics_of(c).steps == steps);

  // BAD and UNCERTAIN: OK, the last output held, the rejection flagged,
  // nothing learned (the model does not move), the sample counted.
  for (uint32_t q : {FHGPC_QUALITY_BAD, FHGPC_QUALITY_UNCERTAIN}) {
    const std::vector<double> model = model_of(c, cfg);
    for (int j = 0; j < 5; ++j) {
      // A wildly wrong measurement: it must not be learned from.
      FhgpcStepOutput o = step_ex(c, step_input(0.6, 5.0, q, FHGPC_MODE_AUTO, qnan()), &st);
      CHECK(st == FHGPC_STATUS_OK);
      CHECK(o.u == u);
      CHECK((o.flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0);
      CHECK((diagnostics_of(c).flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0);
    }
    CHECK(model_of(c, cfg) == model);
  }
  CHECK(diagnostics_of(c).steps == steps + 10);

  // MANUAL and TRACK: the output is the applied input.
  for (uint32_t mode : {FHGPC_MODE_MANUAL, FHGPC_MODE_TRACK}) {
    for (double ua : {0.1, 0.35, 0.9}) {
      FhgpcStepOutput o = step_ex(c, step_input(0.6, plant.y, FHGPC_QUALITY_GOOD, mode, ua), &st);
      CHECK(st == FHGPC_STATUS_OK && o.u == ua);
      plant.step(o.u);
    }
    // Unknown applied input outside AUTO: the last output is kept.
    FhgpcStepOutput o = step_ex(c, step_input(0.6, plant.y, FHGPC_QUALITY_GOOD, mode, qnan()), &st);
    CHECK(st == FHGPC_STATUS_OK && o.u == 0.9);
    plant.step(o.u);
    // BAD quality in MANUAL still tracks.
    o = step_ex(c, step_input(0.6, plant.y, FHGPC_QUALITY_BAD, mode, 0.8), &st);
    CHECK(st == FHGPC_STATUS_OK && o.u == 0.8);
    plant.step(o.u);
  }
  fhgpc_controller_free(c);
}

// A manual period that moves the input far from where AUTO left it, then
// AUTO again: the first automatic u is within du_max of the last applied
// input, and the loop settles on the set point afterwards.
void bumpless_return() {
  const FhgpcConfig cfg = small_config();  // du_max = 0.2
  for (double manual_u : {0.0, 0.15, 0.85, 1.0}) {
    FhgpcController *c = nullptr;
    CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
    Plant plant;
    double u = 0;
    FhgpcStatus st;
    for (int k = 0; k < 200; ++k) {
      CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
      plant.step(u);
    }
    for (int k = 0; k < 30; ++k) {
      FhgpcStepOutput o =
          step_ex(c, step_input(0.4, plant.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_MANUAL, manual_u), &st);
      CHECK(st == FHGPC_STATUS_OK && o.u == manual_u);
      plant.step(o.u);
    }
    double last = manual_u, worst_jump = 0;
    for (int k = 0; k < 150; ++k) {
      FhgpcStepOutput o =
          step_ex(c, step_input(0.4, plant.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan()), &st);
      CHECK(st == FHGPC_STATUS_OK);
      CHECK(o.u >= cfg.u_min && o.u <= cfg.u_max);
      worst_jump = std::fmax(worst_jump, std::fabs(o.u - last));
      if (k == 0) CHECK(std::fabs(o.u - manual_u) <= cfg.du_max + 1e-12);
      last = o.u;
      plant.step(o.u);
    }
    CHECK(worst_jump <= cfg.du_max + 1e-12);
    CHECK_NEAR(plant.y, 0.4, 0.02);
    fhgpc_controller_free(c);
  }
}

}  // namespace

int main() {
  step_is_step_ex();
  qualities_and_modes();
  bumpless_return();
  return finish("test_step_modes");
}
