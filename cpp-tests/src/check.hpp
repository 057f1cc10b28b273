// A minimal check harness: every failed CHECK prints its place and makes the
// program exit non-zero at the end, so one run reports every failure.
#pragma once
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace fhgpc_test {
inline int &failures() {
  static int n = 0;
  return n;
}
inline int finish(const char *name) {
  if (failures() == 0) {
    std::printf("%s: all checks passed\n", name);
    return EXIT_SUCCESS;
  }
  std::printf("%s: %d check(s) FAILED\n", name, failures());
  return EXIT_FAILURE;
}
}  // namespace fhgpc_test

#define CHECK(cond)                                                        \
  do {                                                                     \
    if (!(cond)) {                                                         \
      std::printf("%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      ++fhgpc_test::failures();                                            \
    }                                                                      \
  } while (0)

#define CHECK_NEAR(a, b, tol)                                                       \
  do {                                                                              \
    const double a_ = (a), b_ = (b);                                                \
    if (!(std::fabs(a_ - b_) <= (tol))) {                                           \
      std::printf("%s:%d: CHECK_NEAR failed: %s = %.17g, %s = %.17g (tol %g)\n",   \
                  __FILE__, __LINE__, #a, a_, #b, b_, (double)(tol));               \
      ++fhgpc_test::failures();                                                     \
    }                                                                               \
  } while (0)
