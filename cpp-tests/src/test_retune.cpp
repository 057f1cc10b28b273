// fhgpc_controller_retune on a learned controller: the new limits and tuning
// act from the next sample and the move is bumpless (within the new du_max);
// a change that needs a new model is INVALID_CONFIG naming the field and
// changes no saved byte; retuning to the running settings changes no saved
// byte either; NULL and foreign struct sizes are refused.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

namespace {

std::vector<uint8_t> saved(const FhgpcController *c) {
  size_t n = 0;
  fhgpc_controller_save(c, nullptr, 0, &n);
  std::vector<uint8_t> buf(n);
  size_t written = 0;
  CHECK(fhgpc_controller_save(c, buf.data(), buf.size(), &written) == FHGPC_STATUS_OK);
  CHECK(written == n);
  return buf;
}

FhgpcController *learned(const FhgpcConfig &cfg, Plant &plant, int &k) {
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  double u = 0;
  for (; k < 600; ++k) {
    CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
    plant.step(u);
  }
  return c;
}

}  // namespace

int main() {
  const FhgpcConfig cfg = small_config();
  Plant plant;
  int k = 0;
  FhgpcController *c = learned(cfg, plant, k);
  FhgpcController *twin = nullptr;
  {
    const std::vector<uint8_t> s = saved(c);
    CHECK(fhgpc_controller_load(s.data(), s.size(), &twin) == FHGPC_STATUS_OK);
  }
  Plant twin_plant = plant;

  // The running settings again (tuning NULL = kept): nothing changes.
  const std::vector<uint8_t> before = saved(c);
  CHECK(fhgpc_controller_retune(c, &cfg, nullptr) == FHGPC_STATUS_OK);
  CHECK(saved(c) == before);

  // Changes that need a new model: refused, naming the field, nothing changed.
  struct Case {
    const char *field;
    FhgpcConfig cfg;
  };
  std::vector<Case> cases;
  FhgpcConfig x = cfg;
  x.n_sets = cfg.n_sets + 1;
  cases.push_back({"n_sets", x});
  x = cfg;
  x.u_max = 2.0;
  cases.push_back({"u_max", x});
  x = cfg;
  x.nd = cfg.nd + 1;
  x.lambda = 2.0;  // an allowed change in the same call is not applied
  cases.push_back({"nd", x});
  x = cfg;
  x.sample_time = 0.5;
  cases.push_back({"sample_time", x});
  for (const Case &cs : cases) {
    CHECK(fhgpc_controller_retune(c, &cs.cfg, nullptr) == FHGPC_STATUS_INVALID_CONFIG);
    CHECK(last_error().find(cs.field) != std::string::npos);
    CHECK(saved(c) == before);
  }
  FhgpcTuning t;
  t.struct_size = sizeof t;
  fhgpc_tuning_default(&t);
  t.accept_window += 10;
  CHECK(fhgpc_controller_retune(c, &cfg, &t) == FHGPC_STATUS_INVALID_CONFIG);
  CHECK(last_error().find("accept_window") != std::string::npos);
  t.struct_size = 4;
  CHECK(fhgpc_controller_retune(c, &cfg, &t) == FHGPC_STATUS_INVALID_INPUT);
  FhgpcConfig wrong = cfg;
  wrong.struct_size = 8;
  CHECK(fhgpc_controller_retune(c, &wrong, nullptr) == FHGPC_STATUS_INVALID_CONFIG);
  CHECK(fhgpc_controller_retune(c, nullptr, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_retune(nullptr, &cfg, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(saved(c) == before);

  // A new tuning: slower moves, a longer horizon, an output limit.
  FhgpcConfig slow = cfg;
  slow.du_max = 0.02;
  slow.lambda = cfg.lambda * 5 + 0.5;
  slow.hp = cfg.hp + 5;
  slow.hc = 1;
  slow.y_max = 0.5;
  FhgpcDiagnostics d;
  d.struct_size = sizeof d;
  CHECK(fhgpc_controller_diagnostics(c, &d) == FHGPC_STATUS_OK);
  double u_last = d.u;
  CHECK(fhgpc_controller_retune(c, &slow, nullptr) == FHGPC_STATUS_OK);
  double iae_retuned = 0, iae_twin = 0, y_peak = 0;
  bool differs = false;
  for (int i = 0; i < 400; ++i, ++k) {
    double u = 0, u_twin = 0;
    CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
    CHECK(fhgpc_controller_step(twin, setpoint_at(k), twin_plant.y, &u_twin) ==
          FHGPC_STATUS_OK);
    CHECK(std::fabs(u - u_last) <= slow.du_max * (1 + 1e-12));
    differs |= u != u_twin;
    u_last = u;
    iae_retuned += std::fabs(setpoint_at(k) - plant.y);
    iae_twin += std::fabs(setpoint_at(k) - twin_plant.y);
    if (i > 100) y_peak = std::fmax(y_peak, plant.y);
    plant.step(u);
    twin_plant.step(u_twin);
  }
  std::printf("iae over 400 samples: retuned %.4f, not retuned %.4f; peak y %.4f\n",
              iae_retuned, iae_twin, y_peak);
  CHECK(differs);
  // The set point 0.6 is beyond y_max = 0.5: the soft limit holds it (with
  // the noise-free plant, to within the model's error).
  CHECK(y_peak < 0.52);
  fhgpc_controller_free(c);
  fhgpc_controller_free(twin);
  return finish("test_retune");
}
