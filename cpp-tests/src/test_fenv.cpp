// "No floating-point operation in the library raises FE_DIVBYZERO,
// FE_INVALID or FE_OVERFLOW, whatever the input, signalling NaNs included."
// This program turns those exceptions into SIGFPE traps (feenableexcept, as
// some PLC runtimes do) and feeds quiet and signalling NaNs, infinities,
// huge and subnormal values through every per-sample function; a raised
// exception kills it. A forked self-check first proves the traps are live.
#include <fenv.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstring>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

namespace {

constexpr int kTraps = FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW;

// In a child process, with the traps on, 0/0 must die of SIGFPE.
bool traps_are_live() {
  pid_t pid = fork();
  if (pid == 0) {
    feenableexcept(kTraps);
    volatile double zero = 0.0;
    volatile double r = zero / zero;
    (void)r;
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGFPE;
}

void fuzzy() {
  const double cores[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[] = {0.0, 0.1, 0.3, 0.6, 1.0};
  FhgpcFuzzy *f = nullptr;
  CHECK(fhgpc_fuzzy_new(cores, d, 5, &f) == FHGPC_STATUS_OK);
  for (double u : special_values()) {
    double x, mu[5];
    FhgpcStatus s = fhgpc_fuzzy_eval(f, u, &x);
    CHECK(s == (is_nan_bits(u) ? FHGPC_STATUS_INVALID_INPUT : FHGPC_STATUS_OK));
    s = fhgpc_fuzzy_slope(f, u, &x);
    CHECK(s == (is_nan_bits(u) ? FHGPC_STATUS_INVALID_INPUT : FHGPC_STATUS_OK));
    s = fhgpc_fuzzy_memberships(f, u, mu, 5);
    CHECK(s == (is_nan_bits(u) ? FHGPC_STATUS_INVALID_INPUT : FHGPC_STATUS_OK));
    double d2[5] = {0.0, 0.1, u, 0.6, 1.0};
    s = fhgpc_fuzzy_set_consequents(f, d2, 5);
    CHECK(s == ((is_nan_bits(u) || !(u >= -1e12 && u <= 1e12)) ? FHGPC_STATUS_INVALID_INPUT
                                                                 : FHGPC_STATUS_OK));
  }
  fhgpc_fuzzy_free(f);
}

void qp() {
  FhgpcQp *q = nullptr;
  FhgpcMiqp *mi = nullptr;
  CHECK(fhgpc_qp_new(2, 1, 0, &q) == FHGPC_STATUS_OK);
  CHECK(fhgpc_miqp_new(2, 1, 0, 0, &mi) == FHGPC_STATUS_OK);
  qp_special_sweep(q, mi, special_values());
  fhgpc_qp_free(q);
  fhgpc_miqp_free(mi);
}

}  // namespace

int main() {
  CHECK(traps_are_live());
  // The signalling NaNs really are signalling (quiet bit clear).
  uint64_t b;
  const double s = snan();
  std::memcpy(&b, &s, sizeof b);
  CHECK(is_nan_bits(s) && (b & (1ULL << 51)) == 0);

  feenableexcept(kTraps);
  fuzzy();
  qp();
  fedisableexcept(kTraps);
  return finish("test_fenv");
}
