// The panic boundary and handle poisoning, through the test-panic variant of
// libfhgpc (cargo feature `test-panic`, never shipped): that build exports
// fhgpc_test_panic_next_call, which makes the next library call on this
// thread panic inside its boundary. A panic must come out as
// FHGPC_STATUS_INTERNAL (never unwind into C++), a failed constructor must
// leave *out NULL, and a handle whose call panicked must refuse every later
// call with INTERNAL until it is freed, while other handles work on.
#include <cstring>
#include <string>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

// Not in fhgpc.h: only the test-panic build has it.
extern "C" void fhgpc_test_panic_next_call(void);

using namespace fhgpc_test;

namespace {

void value_functions_and_defaults() {
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_abi_version() == 0);  // the documented fallback value of a panic
  CHECK(fhgpc_abi_version() == FHGPC_ABI_VERSION);
  CHECK(last_error().find("panic") != std::string::npos);

  FhgpcConfig c = poisoned_struct<FhgpcConfig>(sizeof(FhgpcConfig));
  const FhgpcConfig before = c;
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_config_default(&c) == FHGPC_STATUS_INTERNAL);
  CHECK(same_bytes(c, before));
  CHECK(fhgpc_config_default(&c) == FHGPC_STATUS_OK);
}

void fuzzy() {
  const double cores[] = {0.0, 0.5, 1.0};
  const double d[] = {0.0, 0.2, 1.0};
  FhgpcFuzzy *f = reinterpret_cast<FhgpcFuzzy *>(uintptr_t(0x10));
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_fuzzy_new(cores, d, 3, &f) == FHGPC_STATUS_INTERNAL);
  CHECK(f == nullptr);

  FhgpcFuzzy *g = nullptr;
  CHECK(fhgpc_fuzzy_new(cores, d, 3, &f) == FHGPC_STATUS_OK);
  CHECK(fhgpc_fuzzy_new(cores, d, 3, &g) == FHGPC_STATUS_OK);
  double x = -1.0;
  CHECK(fhgpc_fuzzy_eval(f, 0.75, &x) == FHGPC_STATUS_OK && x == 0.6);

  fhgpc_test_panic_next_call();
  x = -1.0;
  CHECK(fhgpc_fuzzy_eval(f, 0.75, &x) == FHGPC_STATUS_INTERNAL && x == -1.0);
  // Poisoned: every call on f, reading or writing, now fails.
  CHECK(fhgpc_fuzzy_eval(f, 0.75, &x) == FHGPC_STATUS_INTERNAL && x == -1.0);
  CHECK(fhgpc_fuzzy_slope(f, 0.75, &x) == FHGPC_STATUS_INTERNAL);
  double mu[3];
  CHECK(fhgpc_fuzzy_memberships(f, 0.75, mu, 3) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_fuzzy_set_consequents(f, d, 3) == FHGPC_STATUS_INTERNAL);
  size_t n = 0;
  CHECK(fhgpc_fuzzy_n_sets(f, &n) == FHGPC_STATUS_INTERNAL && n == 0);
  CHECK(last_error().find("poisoned") != std::string::npos);
  // The other handle is unaffected.
  CHECK(fhgpc_fuzzy_eval(g, 0.75, &x) == FHGPC_STATUS_OK && x == 0.6);
  fhgpc_fuzzy_free(f);  // a poisoned handle is still freed (LeakSanitizer checks)

  // A panic in the free itself leaks nothing and does not unwind.
  fhgpc_test_panic_next_call();
  fhgpc_fuzzy_free(g);
}

void controller() {
  const FhgpcConfig cfg = small_config();
  FhgpcController *c = reinterpret_cast<FhgpcController *>(uintptr_t(0x10));
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_INTERNAL && c == nullptr);
  c = reinterpret_cast<FhgpcController *>(uintptr_t(0x10));
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_controller_new_ex(&cfg, nullptr, &c) == FHGPC_STATUS_INTERNAL && c == nullptr);

  FhgpcController *other = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  CHECK(fhgpc_controller_new(&cfg, &other) == FHGPC_STATUS_OK);
  Plant plant;
  double u = 0;
  for (int k = 0; k < 30; ++k) {
    CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
    plant.step(u);
  }
  size_t need = 0;
  CHECK(fhgpc_controller_save(c, nullptr, 0, &need) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  std::vector<uint8_t> buf(need);
  CHECK(fhgpc_controller_save(c, buf.data(), need, &need) == FHGPC_STATUS_OK);
  FhgpcController *loaded = reinterpret_cast<FhgpcController *>(uintptr_t(0x10));
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_controller_load(buf.data(), need, &loaded) == FHGPC_STATUS_INTERNAL && loaded == nullptr);

  // The panic inside a step poisons c.
  u = -7.0;
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_controller_step(c, 0.5, plant.y, &u) == FHGPC_STATUS_INTERNAL && u == -7.0);
  CHECK(fhgpc_controller_step(c, 0.5, plant.y, &u) == FHGPC_STATUS_INTERNAL && u == -7.0);
  FhgpcStepInput in;
  in.struct_size = sizeof in;
  fhgpc_step_input_default(&in);
  FhgpcStepOutput out;
  out.struct_size = sizeof out;
  CHECK(fhgpc_controller_step_ex(c, &in, &out) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_controller_set_applied_input(c, 0.5) == FHGPC_STATUS_INTERNAL);
  FhgpcDiagnostics d;
  d.struct_size = sizeof d;
  CHECK(fhgpc_controller_diagnostics(c, &d) == FHGPC_STATUS_INTERNAL);
  double a[8], b[8], m[64];
  CHECK(fhgpc_controller_model(c, a, 8, b, 8, m, 64) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_controller_save(c, buf.data(), need, &need) == FHGPC_STATUS_INTERNAL);
  // A panic in a reading call poisons as well.
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_controller_diagnostics(other, &d) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_controller_step(other, 0.5, 0.1, &u) == FHGPC_STATUS_INTERNAL);
  fhgpc_controller_free(c);
  fhgpc_controller_free(other);

  // A fresh handle, and one loaded from the saved state, work.
  CHECK(fhgpc_controller_load(buf.data(), need, &loaded) == FHGPC_STATUS_OK);
  CHECK(fhgpc_controller_step(loaded, 0.5, plant.y, &u) == FHGPC_STATUS_OK);
  fhgpc_controller_free(loaded);
}

// The building blocks share the boundary: a forced panic in a call poisons
// that handle for every later call.
void blocks() {
  const double cores[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  FhgpcIdentifier *id = nullptr;
  FhgpcInverse *inv = nullptr;
  FhgpcGpc *g = nullptr;
  FhgpcQp *q = nullptr;
  FhgpcMiqp *mi = nullptr;
  const double a[1] = {0.8}, b[2] = {0.15, 0.05};
  CHECK(fhgpc_identifier_new(1, 1, 1, cores, 5, 0.99, 100, &id) == FHGPC_STATUS_OK);
  CHECK(fhgpc_inverse_new(cores, d, 5, 0.7, &inv) == FHGPC_STATUS_OK);
  CHECK(fhgpc_gpc_new(a, 1, b, 2, 1, 10, 2, 0.1, &g) == FHGPC_STATUS_OK);
  CHECK(fhgpc_qp_new(2, 1, 0, &q) == FHGPC_STATUS_OK);
  CHECK(fhgpc_miqp_new(2, 1, 0, 0, &mi) == FHGPC_STATUS_OK);

  double x = 0, theta[6], xs[2];
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_identifier_update(id, 0.5, 0.5) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_identifier_predict(id, 0.5, &x) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_identifier_theta(id, theta, 6) == FHGPC_STATUS_INTERNAL);

  fhgpc_test_panic_next_call();
  CHECK(fhgpc_inverse_invert(inv, 0.5, &x, nullptr) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_inverse_adapt(inv, 0.5, 0.5, 0.5) == FHGPC_STATUS_INTERNAL);

  const double dv[2] = {0, 0}, y[2] = {0, 0}, w[1] = {1};
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, w, 1, &x) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_gpc_unconstrained_move(g, dv, 2, y, 2, w, 1, &x) == FHGPC_STATUS_INTERNAL);

  double h[4] = {2, 0, 0, 2}, f[2] = {-2, -5};
  FhgpcQpProblem p;
  std::memset(&p, 0, sizeof p);
  p.struct_size = sizeof p;
  p.n = 2;
  p.h = h;
  p.f = f;
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_qp_solve(q, &p, xs, 2, nullptr) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_qp_solve(q, &p, xs, 2, nullptr) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_miqp_solve(mi, &p, nullptr, 0, nullptr, xs, 2, nullptr) == FHGPC_STATUS_OK);
  fhgpc_test_panic_next_call();
  CHECK(fhgpc_miqp_solve(mi, &p, nullptr, 0, nullptr, xs, 2, nullptr) == FHGPC_STATUS_INTERNAL);
  CHECK(fhgpc_miqp_solve(mi, &p, nullptr, 0, nullptr, xs, 2, nullptr) == FHGPC_STATUS_INTERNAL);

  fhgpc_identifier_free(id);
  fhgpc_inverse_free(inv);
  fhgpc_gpc_free(g);
  fhgpc_qp_free(q);
  fhgpc_miqp_free(mi);
}

}  // namespace

int main() {
  value_functions_and_defaults();
  fuzzy();
  controller();
  blocks();
  return finish("test_panic");
}
