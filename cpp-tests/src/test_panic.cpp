// The panic boundary and handle poisoning, through the test-panic variant of
// libfhgpc (cargo feature `test-panic`, never shipped): that build exports
// fhgpc_test_panic_next_call, which makes the next library call on this
// thread panic inside its boundary. A panic must come out as
// FHGPC_STATUS_INTERNAL (never unwind into C++), a failed constructor must
// leave *out NULL, and a handle whose call panicked must refuse every later
// call with INTERNAL until it is freed, while other handles work on.
#include <cstring>
#include <string>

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

}  // namespace

int main() {
  value_functions_and_defaults();
  fuzzy();
  return finish("test_panic");
}
