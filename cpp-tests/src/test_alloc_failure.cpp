// Allocation failure does not abort the host: under an address-space limit
// (RLIMIT_AS) a workspace within the size caps that cannot be allocated
// (fhgpc_qp_new(10000, 10000): about 10 GB) fails with
// FHGPC_STATUS_OUT_OF_MEMORY and *out = NULL, and the library keeps working.
// So does a controller near its size caps (about 40 MB) with 8 MB of
// address space left.
// Left out of the sanitizer build (ASan reserves terabytes of shadow memory
// and cannot run under RLIMIT_AS).
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>

#include "check.hpp"
#include "fhgpc.h"

using namespace fhgpc_test;

int main() {
  struct rlimit limit;
  CHECK(getrlimit(RLIMIT_AS, &limit) == 0);
  limit.rlim_cur = rlim_t(1) << 31;  // 2 GiB
  CHECK(setrlimit(RLIMIT_AS, &limit) == 0);

  FhgpcQp *q = reinterpret_cast<FhgpcQp *>(&limit);
  CHECK(fhgpc_qp_new(FHGPC_QP_MAX_DIM, FHGPC_QP_MAX_DIM, 0, &q) == FHGPC_STATUS_OUT_OF_MEMORY);
  CHECK(q == nullptr);
  FhgpcMiqp *m = reinterpret_cast<FhgpcMiqp *>(&limit);
  CHECK(fhgpc_miqp_new(FHGPC_QP_MAX_DIM, FHGPC_QP_MAX_DIM, 0, 0, &m) == FHGPC_STATUS_OUT_OF_MEMORY);
  CHECK(m == nullptr);
  char msg[160];
  CHECK(fhgpc_last_error_message(msg, sizeof msg) > 0);

  // Still working: a small workspace is made and freed.
  CHECK(fhgpc_qp_new(4, 4, 0, &q) == FHGPC_STATUS_OK && q != nullptr);
  fhgpc_qp_free(q);

  // A controller near the caps (three identifiers of 520 parameters, hp
  // 1000, hc 100) with 8 MB of address space above what the process maps.
  FhgpcConfig cfg;
  cfg.struct_size = sizeof cfg;
  CHECK(fhgpc_config_default(&cfg) == FHGPC_STATUS_OK);
  cfg.n_sets = 64;
  cfg.na = 8;
  cfg.nb = 8;
  cfg.nd = 2;
  cfg.nd_max = 4;
  cfg.hp = 1000;
  cfg.hc = 100;
  unsigned long pages = 0;
  std::FILE *statm = std::fopen("/proc/self/statm", "r");
  CHECK(statm != nullptr && std::fscanf(statm, "%lu", &pages) == 1);
  std::fclose(statm);
  limit.rlim_cur = rlim_t(pages) * rlim_t(sysconf(_SC_PAGESIZE)) + (rlim_t(8) << 20);
  CHECK(setrlimit(RLIMIT_AS, &limit) == 0);
  FhgpcController *c = reinterpret_cast<FhgpcController *>(&limit);
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OUT_OF_MEMORY);
  CHECK(c == nullptr);
  CHECK(fhgpc_last_error_message(msg, sizeof msg) > 0);

  // Still working once the memory is back.
  limit.rlim_cur = rlim_t(1) << 31;
  CHECK(setrlimit(RLIMIT_AS, &limit) == 0);
  FhgpcConfig small;
  small.struct_size = sizeof small;
  CHECK(fhgpc_config_default(&small) == FHGPC_STATUS_OK);
  CHECK(fhgpc_controller_new(&small, &c) == FHGPC_STATUS_OK && c != nullptr);
  fhgpc_controller_free(c);
  return finish("test_alloc_failure");
}
