// Helpers shared by the contract tests: byte-level snapshots (to prove that
// "nothing was written"), the special floating-point values, and a small
// valid configuration.
#pragma once
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "fhgpc.h"

namespace fhgpc_test {

// A struct filled with a byte pattern, to detect any write into it.
template <class T>
T poisoned_struct(uint32_t struct_size) {
  T t;
  std::memset(static_cast<void *>(&t), 0xA5, sizeof t);
  t.struct_size = struct_size;
  return t;
}

template <class T>
bool same_bytes(const T &a, const T &b) {
  return std::memcmp(static_cast<const void *>(&a), static_cast<const void *>(&b), sizeof a) == 0;
}

// The thread's last error message.
inline std::string last_error() {
  size_t n = fhgpc_last_error_message(nullptr, 0);
  std::string s(n + 1, '\0');
  fhgpc_last_error_message(&s[0], s.size());
  s.resize(n);
  return s;
}

inline double snan() { return std::numeric_limits<double>::signaling_NaN(); }
inline double qnan() { return std::numeric_limits<double>::quiet_NaN(); }
inline double inf() { return std::numeric_limits<double>::infinity(); }
inline double subnormal() { return std::numeric_limits<double>::denorm_min(); }

// Every value a per-sample input is fed with: quiet and signalling NaNs of
// both signs, infinities, values beyond the accepted 1e12, the largest
// doubles, subnormals, zeros.
inline std::vector<double> special_values() {
  return {qnan(), -qnan(), snan(), -snan(), inf(), -inf(), 1e12 * 1.0000001, -2e12,
          1e300, -1e300, std::numeric_limits<double>::max(),
          std::numeric_limits<double>::lowest(), subnormal(), -subnormal(),
          std::numeric_limits<double>::min() / 4, 0.0, -0.0};
}

// Whether x is NaN, judged by its bits (no floating-point operation, so a
// signalling NaN raises nothing even with traps enabled).
inline bool is_nan_bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return (b & 0x7fffffffffffffffULL) > 0x7ff0000000000000ULL;
}

// A valid configuration of a small first-order loop.
inline FhgpcConfig small_config() {
  FhgpcConfig cfg;
  cfg.struct_size = sizeof cfg;
  fhgpc_config_default(&cfg);
  cfg.n_sets = 5;
  cfg.u_min = 0.0;
  cfg.u_max = 1.0;
  cfg.du_max = 0.2;
  cfg.na = 1;
  cfg.nb = 2;
  cfg.nd = 1;
  cfg.nd_max = 1;
  cfg.hp = 10;
  cfg.hc = 2;
  cfg.lambda = 0.1;
  cfg.u_init = 0.0;
  return cfg;
}

}  // namespace fhgpc_test
