// Allocation failure does not abort the host: under an address-space limit
// (RLIMIT_AS) a workspace within the size caps that cannot be allocated
// (fhgpc_qp_new(10000, 10000): about 10 GB) fails with
// FHGPC_STATUS_OUT_OF_MEMORY and *out = NULL, and the library keeps working.
// Left out of the sanitizer build (ASan reserves terabytes of shadow memory
// and cannot run under RLIMIT_AS).
#include <sys/resource.h>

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
  return finish("test_alloc_failure");
}
