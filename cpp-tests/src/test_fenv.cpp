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

// Saving and loading, with every truncation and single-bit flip of the
// state of a controller that went through the sweep.
void save_load(const FhgpcConfig &cfg, const std::vector<double> &specials) {
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  Plant plant;
  int k = 0;
  controller_special_sweep(c, plant, k, specials);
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
  sweep_every_handle([](const char *, auto &body) { body(); });
  for (const auto &named : sweep_configs()) save_load(named.second, special_values());
  fedisableexcept(kTraps);
  return finish("test_fenv");
}
