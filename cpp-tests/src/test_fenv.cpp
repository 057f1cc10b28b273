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
#include <vector>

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

void gpc() {
  const double a[1] = {0.8}, b[2] = {0.15, 0.05};
  FhgpcGpc *g = nullptr;
  CHECK(fhgpc_gpc_new(a, 1, b, 2, 1, 10, 2, 0.1, &g) == FHGPC_STATUS_OK);
  gpc_special_sweep(g, special_values());
  fhgpc_gpc_free(g);
}

void blocks() {
  const double cores[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  FhgpcIdentifier *id = nullptr;
  FhgpcInverse *inv = nullptr;
  CHECK(fhgpc_identifier_new(1, 1, 1, cores, 5, 0.99, 100, &id) == FHGPC_STATUS_OK);
  CHECK(fhgpc_inverse_new(cores, d, 5, 0.7, &inv) == FHGPC_STATUS_OK);
  identifier_special_sweep(id, special_values());
  inverse_special_sweep(inv, special_values());
  fhgpc_identifier_free(id);
  fhgpc_inverse_free(inv);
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

// Every per-sample controller call with every special value, in every mode
// and quality, plus construction and loading with special values.
void controller(const FhgpcConfig &cfg) {
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  Plant plant;
  double u = 0;
  int k = 0;
  const uint32_t modes[] = {FHGPC_MODE_AUTO, FHGPC_MODE_MANUAL, FHGPC_MODE_TRACK, 7u};
  const uint32_t qualities[] = {FHGPC_QUALITY_GOOD, FHGPC_QUALITY_UNCERTAIN, FHGPC_QUALITY_BAD, 9u};
  for (int round = 0; round < 3; ++round) {
    for (; k < 40 * (round + 1); ++k) {
      CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
      plant.step(u);
    }
    for (double v : special_values()) {
      const bool ok_value = !is_nan_bits(v) && v >= -1e12 && v <= 1e12;
      FhgpcStatus s = fhgpc_controller_step(c, setpoint_at(k), v, &u);
      CHECK(s == (ok_value ? FHGPC_STATUS_OK : FHGPC_STATUS_INVALID_INPUT));
      s = fhgpc_controller_step(c, v, plant.y, &u);
      CHECK(s == (ok_value ? FHGPC_STATUS_OK : FHGPC_STATUS_INVALID_INPUT));
      (void)fhgpc_controller_set_applied_input(c, v);
      for (uint32_t mode : modes) {
        for (uint32_t q : qualities) {
          FhgpcStepInput in;
          in.struct_size = sizeof in;
          fhgpc_step_input_default(&in);
          in.mode = mode;
          in.y_quality = q;
          FhgpcStepOutput out;
          out.struct_size = sizeof out;
          in.setpoint = setpoint_at(k);
          in.y = v;
          (void)fhgpc_controller_step_ex(c, &in, &out);
          in.y = plant.y;
          in.setpoint = v;
          (void)fhgpc_controller_step_ex(c, &in, &out);
          in.setpoint = setpoint_at(k);
          in.u_applied = v;
          (void)fhgpc_controller_step_ex(c, &in, &out);
        }
      }
      FhgpcDiagnostics d;
      d.struct_size = sizeof d;
      CHECK(fhgpc_controller_diagnostics(c, &d) == FHGPC_STATUS_OK);
      (void)model_of(c, cfg);
    }
  }
  // Save and load, with every truncation and single-bit flip, under traps.
  size_t need = 0;
  CHECK(fhgpc_controller_save(c, nullptr, 0, &need) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  std::vector<uint8_t> buf(need);
  CHECK(fhgpc_controller_save(c, buf.data(), need, &need) == FHGPC_STATUS_OK);
  for (size_t i = 0; i < need; ++i) {
    FhgpcController *b = nullptr;
    (void)fhgpc_controller_load(buf.data(), i, &b);
    fhgpc_controller_free(b);
    std::vector<uint8_t> f = buf;
    f[i] ^= uint8_t(1u << (i % 8));
    (void)fhgpc_controller_load(f.data(), f.size(), &b);
    fhgpc_controller_free(b);
  }
  fhgpc_controller_free(c);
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
  gpc();
  blocks();
  controller(small_config());
  FhgpcConfig backlash = small_config();
  backlash.backlash = 0.05;
  controller(backlash);
  FhgpcConfig limited = small_config();
  limited.y_min = 0.0;
  limited.y_max = 0.5;
  limited.dv_max = 0.05;
  limited.nd_max = 3;  // dead-time estimation
  limited.ref_filter_pole = 0.7;
  limited.xi = 0.7;
  controller(limited);
  fedisableexcept(kTraps);
  return finish("test_fenv");
}
