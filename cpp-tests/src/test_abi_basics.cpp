// Version, status strings and the last-error channel: the entry points every
// integrator calls first. Mirrors capi/src/status.rs's unit tests.
#include <Eigen/Dense>
#include <cstring>
#include <string>

#include "check.hpp"
#include "fhgpc.h"

int main() {
  CHECK(fhgpc_abi_version() == FHGPC_ABI_VERSION);
  const char *v = fhgpc_version();
  CHECK(v != nullptr && std::strlen(v) > 0);

  // Every status, and values no status has, map to a static non-NULL string
  // that names the status.
  const char *names[] = {"FHGPC_STATUS_OK",           "FHGPC_STATUS_NULL_POINTER",
                         "FHGPC_STATUS_INVALID_CONFIG", "FHGPC_STATUS_INVALID_INPUT",
                         "FHGPC_STATUS_NUMERICAL",    "FHGPC_STATUS_INFEASIBLE",
                         "FHGPC_STATUS_BUFFER_TOO_SMALL", "FHGPC_STATUS_TIME_LIMIT",
                         "FHGPC_STATUS_INTERNAL", "FHGPC_STATUS_OUT_OF_MEMORY",
                         "FHGPC_STATUS_BUSY"};
  const FhgpcStatus codes[] = {FHGPC_STATUS_OK,           FHGPC_STATUS_NULL_POINTER,
                               FHGPC_STATUS_INVALID_CONFIG, FHGPC_STATUS_INVALID_INPUT,
                               FHGPC_STATUS_NUMERICAL,    FHGPC_STATUS_INFEASIBLE,
                               FHGPC_STATUS_BUFFER_TOO_SMALL, FHGPC_STATUS_TIME_LIMIT,
                               FHGPC_STATUS_INTERNAL, FHGPC_STATUS_OUT_OF_MEMORY,
                               FHGPC_STATUS_BUSY};
  for (int i = 0; i < 11; ++i) {
    CHECK(codes[i] == i);
    const char *s = fhgpc_status_str(codes[i]);
    CHECK(s != nullptr && std::strncmp(s, names[i], std::strlen(names[i])) == 0);
  }
  const FhgpcStatus unknown[] = {-1, 11, 100, INT32_MIN, INT32_MAX};
  for (FhgpcStatus s : unknown) {
    const char *t = fhgpc_status_str(s);
    CHECK(t != nullptr && std::strstr(t, "UNKNOWN") != nullptr);
  }

  // No error recorded yet on this thread: empty message, NUL written.
  CHECK(fhgpc_last_error_message(nullptr, 0) == 0);
  char buf[8];
  std::memset(buf, 'x', sizeof buf);
  CHECK(fhgpc_last_error_message(buf, sizeof buf) == 0);
  CHECK(buf[0] == '\0');

  // Eigen is linked and usable beside the library (the other programs lean on it).
  Eigen::Matrix2d m;
  m << 2, 1, 1, 3;
  CHECK_NEAR(m.determinant(), 5.0, 1e-12);
  return fhgpc_test::finish("test_abi_basics");
}
