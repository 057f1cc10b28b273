// The contract defects of issue 17 as an outside client sees them through
// include/fhgpc.h (docs/ABI.md; RELIABILITY.md, "Contract defects fixed"):
// a valid forgetting factor accepted, quality before value, per-call flags,
// finite diagnostics, unsigned constants, an older FhgpcTuning accepted, the
// state size known from the configuration.
#include <cmath>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

// Masking a uint32_t with a constant must not mix signedness (MISRA
// essential types, -Wsign-conversion).
static_assert(std::is_unsigned<decltype(FHGPC_FLAG_SATURATED)>::value, "flags are unsigned");
static_assert(std::is_unsigned<decltype(FHGPC_FLAG_BACKLASH_UNPLANNED)>::value, "flags are unsigned");
static_assert(std::is_unsigned<decltype(FHGPC_QUALITY_BAD)>::value, "qualities are unsigned");
static_assert(std::is_unsigned<decltype(FHGPC_MODE_TRACK)>::value, "modes are unsigned");
static_assert(std::is_unsigned<decltype(FHGPC_FALLBACK_MANUAL_AFTER)>::value, "unsigned");
static_assert(std::is_unsigned<decltype(FHGPC_ABI_VERSION)>::value, "unsigned");

namespace {

FhgpcController *running_controller(Plant &plant, int n) {
  const FhgpcConfig cfg = small_config();
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  double u = 0;
  for (int k = 0; k < n; ++k) {
    CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
    plant.step(u);
  }
  return c;
}

void forgetting_one_is_valid() {
  FhgpcConfig cfg = small_config();
  cfg.forgetting = 1.0;
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK && c != nullptr);
  fhgpc_controller_free(c);
  CHECK(fhgpc_controller_new_ex(&cfg, nullptr, &c) == FHGPC_STATUS_OK && c != nullptr);
  fhgpc_controller_free(c);
}

// BAD quality with a NaN value (a failed transmitter): OK, time advances,
// the output held. MANUAL with a NaN y: INVALID_INPUT, u_applied returned.
void quality_before_value() {
  Plant plant;
  FhgpcController *c = running_controller(plant, 120);
  const FhgpcDiagnostics before = diagnostics_of(c);
  FhgpcStatus st;
  for (int j = 0; j < 20; ++j) {
    FhgpcStepOutput o = step_ex(c, step_input(0.4, qnan(), FHGPC_QUALITY_BAD, FHGPC_MODE_AUTO, qnan()), &st);
    CHECK(st == FHGPC_STATUS_OK && o.u == before.u);
    CHECK((o.flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0);
    plant.step(o.u);
  }
  CHECK(diagnostics_of(c).steps == before.steps + 20);
  for (uint32_t mode : {FHGPC_MODE_MANUAL, FHGPC_MODE_TRACK}) {
    FhgpcStepOutput o = step_ex(c, step_input(0.4, qnan(), FHGPC_QUALITY_GOOD, mode, 0.35), &st);
    CHECK(st == FHGPC_STATUS_INVALID_INPUT && o.u == 0.35);
    CHECK(diagnostics_of(c).u == 0.35);
    o = step_ex(c, step_input(qnan(), plant.y, FHGPC_QUALITY_GOOD, mode, 0.45), &st);
    CHECK(st == FHGPC_STATUS_INVALID_INPUT && o.u == 0.45);
    plant.step(o.u);
  }
  fhgpc_controller_free(c);
}

// out.flags and the diagnostics agree on every call, rejections included;
// an unknown mode has its own flag, not MEASUREMENT_REJECT.
void flags_per_call() {
  Plant plant;
  FhgpcController *c = running_controller(plant, 60);
  FhgpcStatus st;
  int disagreements = 0, stale = 0;
  for (int k = 60; k < 400; ++k) {
    FhgpcStepInput in = step_input(setpoint_at(k), plant.y, FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, qnan());
    if (k % 5 == 1) in.y = qnan();
    if (k % 5 == 3) in.u_applied = 2.0;
    FhgpcStepOutput o = step_ex(c, in, &st);
    const FhgpcDiagnostics d = diagnostics_of(c);
    if (d.flags != o.flags || d.u != o.u) ++disagreements;
    if (k % 5 == 1)
      CHECK(st == FHGPC_STATUS_INVALID_INPUT && (o.flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0);
    if (k % 5 == 3)
      CHECK(st == FHGPC_STATUS_INVALID_INPUT && (o.flags & FHGPC_FLAG_INPUT_REJECT) != 0);
    if (k % 5 == 2 || k % 5 == 4)
      if ((d.flags & (FHGPC_FLAG_MEASUREMENT_REJECT | FHGPC_FLAG_INPUT_REJECT)) != 0) ++stale;
    plant.step(o.u);
  }
  CHECK(disagreements == 0);
  CHECK(stale == 0);
  FhgpcStepOutput o = step_ex(c, step_input(0.4, plant.y, FHGPC_QUALITY_GOOD, 7u, qnan()), &st);
  CHECK(st == FHGPC_STATUS_INVALID_INPUT);
  CHECK((o.flags & FHGPC_FLAG_MEASUREMENT_REJECT) == 0 && (o.flags & FHGPC_FLAG_INPUT_REJECT) != 0);
  CHECK(diagnostics_of(c).flags == o.flags);
  fhgpc_controller_free(c);
}

void diagnostics_are_finite_at_the_first_sample() {
  const FhgpcConfig cfg = small_config();
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  for (int k = 0; k < 3; ++k) {
    const FhgpcDiagnostics d = diagnostics_of(c);
    for (double x : {d.w, d.v, d.dv, d.u, d.y_pred, d.prediction_error}) CHECK(std::isfinite(x));
    if (k == 1) CHECK(d.prediction_error == 0.0);
    double u;
    CHECK(fhgpc_controller_step(c, 0.5, 0.1, &u) == FHGPC_STATUS_OK);
  }
  fhgpc_controller_free(c);
}

// A caller built against an older, shorter FhgpcTuning (simulated: the
// first four fields) stays accepted; the fields it lacks take defaults.
struct OlderTuning {
  uint32_t struct_size;
  double output_penalty;
  uint32_t qp_max_iter;
  uint32_t mip_max_nodes;
  double prior_time_constant;
};
static_assert(offsetof(OlderTuning, prior_time_constant) == offsetof(FhgpcTuning, prior_time_constant),
              "a prefix of FhgpcTuning");

void older_tuning_is_accepted() {
  const FhgpcConfig cfg = small_config();
  OlderTuning old;
  old.struct_size = sizeof old;
  old.qp_max_iter = 12345;
  FhgpcTuning *as_tuning = reinterpret_cast<FhgpcTuning *>(&old);
  CHECK(fhgpc_tuning_default(as_tuning) == FHGPC_STATUS_OK);
  CHECK(old.struct_size == sizeof old && old.qp_max_iter == 100 && old.prior_time_constant == 30.0);
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new_ex(&cfg, as_tuning, &c) == FHGPC_STATUS_OK && c != nullptr);
  fhgpc_controller_free(c);
  old.qp_max_iter = 0;  // read: out of range
  CHECK(fhgpc_controller_new_ex(&cfg, as_tuning, &c) == FHGPC_STATUS_INVALID_CONFIG && c == nullptr);
  // A size that ends inside a field is no layout.
  old.qp_max_iter = 100;
  old.struct_size = static_cast<uint32_t>(offsetof(OlderTuning, qp_max_iter) + 2);
  CHECK(fhgpc_controller_new_ex(&cfg, as_tuning, &c) == FHGPC_STATUS_INVALID_INPUT && c == nullptr);
}

void state_size_before_the_first_sample() {
  FhgpcConfig cfg = small_config();
  cfg.backlash = 0.05;
  size_t size = 0;
  CHECK(fhgpc_controller_state_size(&cfg, nullptr, &size) == FHGPC_STATUS_OK && size > 0);
  CHECK(fhgpc_controller_state_size(&cfg, nullptr, nullptr) == FHGPC_STATUS_NULL_POINTER);
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  Plant plant;
  double u = 0;
  for (int k = 0; k < 300; ++k) {
    (void)fhgpc_controller_step(c, setpoint_at(k), plant.y, &u);
    plant.step(u);
  }
  std::vector<uint8_t> retain(size);
  size_t written = 0;
  CHECK(fhgpc_controller_save(c, retain.data(), retain.size(), &written) == FHGPC_STATUS_OK);
  CHECK(written == size);
  fhgpc_controller_free(c);
  cfg.hc = 0;
  CHECK(fhgpc_controller_state_size(&cfg, nullptr, &size) == FHGPC_STATUS_INVALID_CONFIG);
}

// FHGPC_ND_UNKNOWN resolves at construction to nd_max = max(nd, hp): the
// same state size as the number, a larger one than the told dead time's,
// and INVALID_CONFIG where the resolved bank is past nd_max <= 255.
void unknown_dead_time_is_the_bank_over_the_horizon() {
  FhgpcConfig cfg = small_config();
  size_t told = 0, unknown = 0, resolved = 0;
  CHECK(fhgpc_controller_state_size(&cfg, nullptr, &told) == FHGPC_STATUS_OK);
  cfg.nd_max = FHGPC_ND_UNKNOWN;
  CHECK(fhgpc_controller_state_size(&cfg, nullptr, &unknown) == FHGPC_STATUS_OK);
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK && c != nullptr);
  fhgpc_controller_free(c);
  cfg.nd_max = cfg.hp;
  CHECK(fhgpc_controller_state_size(&cfg, nullptr, &resolved) == FHGPC_STATUS_OK);
  CHECK(unknown == resolved && unknown > told);
  cfg.nd_max = FHGPC_ND_UNKNOWN;
  cfg.hp = 300;
  c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_INVALID_CONFIG && c == nullptr);
}

}  // namespace

int main() {
  forgetting_one_is_valid();
  quality_before_value();
  flags_per_call();
  diagnostics_are_finite_at_the_first_sample();
  older_tuning_is_accepted();
  state_size_before_the_first_sample();
  unknown_dead_time_is_the_bank_over_the_horizon();
  return finish("test_contract_defects");
}
