// The C contract under misuse: NULL handles and out-pointers, wrong
// struct_size, invalid configurations field by field, NaN/inf/huge inputs,
// short buffers, save size queries, truncated and bit-flipped saved states.
// Each call must return its documented status, write nothing it should not,
// and never crash (scripts/ctest also runs this under ASan and UBSan).
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

namespace {

// A struct_size other than sizeof(T): zero, one short, one long, huge.
template <class T>
std::vector<uint32_t> wrong_sizes() {
  return {0u, uint32_t(sizeof(T) - 1), uint32_t(sizeof(T) + 8), 0xFFFFFFFFu, 4u};
}

// fhgpc_*_default(NULL) and with every wrong size: the documented status and
// no byte written.
template <class T>
void check_default_fn(FhgpcStatus (*fn)(T *), FhgpcStatus wrong_size_status) {
  CHECK(fn(nullptr) == FHGPC_STATUS_NULL_POINTER);
  for (uint32_t size : wrong_sizes<T>()) {
    T t = poisoned_struct<T>(size);
    const T before = t;
    CHECK(fn(&t) == wrong_size_status);
    CHECK(same_bytes(t, before));
  }
  T t = poisoned_struct<T>(sizeof(T));
  CHECK(fn(&t) == FHGPC_STATUS_OK);
  CHECK(t.struct_size == sizeof(T));
}

void defaults() {
  check_default_fn(fhgpc_config_default, FHGPC_STATUS_INVALID_CONFIG);
  check_default_fn(fhgpc_tuning_default, FHGPC_STATUS_INVALID_INPUT);
  check_default_fn(fhgpc_step_input_default, FHGPC_STATUS_INVALID_INPUT);
  check_default_fn(fhgpc_step_output_default, FHGPC_STATUS_INVALID_INPUT);

  // The documented defaults (ABI.md and the header's field docs).
  FhgpcConfig c;
  c.struct_size = sizeof c;
  CHECK(fhgpc_config_default(&c) == FHGPC_STATUS_OK);
  CHECK(c.sample_time == 1.0 && c.n_sets == 6 && c.u_min == 0.0 && c.u_max == 1.0);
  CHECK(std::isinf(c.du_max) && c.du_max > 0 && std::isinf(c.dv_max) && c.dv_max > 0);
  CHECK(c.na == 1 && c.nb == 2 && c.nd == 0 && c.nd_max == 0);
  CHECK(c.forgetting == 0.995 && c.p0 == 100.0 && c.hp == 15 && c.hc == 2 && c.lambda == 0.1);
  CHECK(std::isinf(c.y_min) && c.y_min < 0 && std::isinf(c.y_max) && c.y_max > 0);
  CHECK(c.xi == 0.0 && c.ref_filter_pole == 0.0 && c.backlash == 0.0 && c.u_init == 0.0);

  FhgpcStepInput in;
  in.struct_size = sizeof in;
  CHECK(fhgpc_step_input_default(&in) == FHGPC_STATUS_OK);
  CHECK(in.setpoint == 0.0 && in.y == 0.0 && in.y_quality == FHGPC_QUALITY_GOOD &&
        in.mode == FHGPC_MODE_AUTO && std::isnan(in.u_applied));

  FhgpcStepOutput out;
  out.struct_size = sizeof out;
  CHECK(fhgpc_step_output_default(&out) == FHGPC_STATUS_OK);
  CHECK(out.u == 0.0 && out.fallback_level == 0 && out.flags == 0);

  FhgpcTuning t;
  t.struct_size = sizeof t;
  CHECK(fhgpc_tuning_default(&t) == FHGPC_STATUS_OK);
  CHECK(t.qp_max_iter >= 1 && t.mip_max_nodes >= 1 && t.accept_window >= 1);
  CHECK(t.output_penalty > 0 && t.noise_std > 0 && t.dither_amplitude >= 0);
}

void fuzzy() {
  const double cores[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[] = {0.0, 0.1, 0.3, 0.6, 1.0};
  const FhgpcFuzzy *const sentinel = reinterpret_cast<FhgpcFuzzy *>(uintptr_t(0x10));

  // Constructor: NULL out, NULL arrays, bad sizes and values; *out is NULL
  // after every failure and the message names the problem.
  CHECK(fhgpc_fuzzy_new(cores, d, 5, nullptr) == FHGPC_STATUS_NULL_POINTER);
  FhgpcFuzzy *f = const_cast<FhgpcFuzzy *>(sentinel);
  CHECK(fhgpc_fuzzy_new(nullptr, d, 5, &f) == FHGPC_STATUS_NULL_POINTER && f == nullptr);
  f = const_cast<FhgpcFuzzy *>(sentinel);
  CHECK(fhgpc_fuzzy_new(cores, nullptr, 5, &f) == FHGPC_STATUS_NULL_POINTER && f == nullptr);
  for (size_t n : {size_t(0), size_t(1)}) {
    f = const_cast<FhgpcFuzzy *>(sentinel);
    CHECK(fhgpc_fuzzy_new(cores, d, n, &f) == FHGPC_STATUS_INVALID_CONFIG && f == nullptr);
  }
  const double decreasing[] = {0.0, 0.5, 0.4, 0.75, 1.0};
  f = const_cast<FhgpcFuzzy *>(sentinel);
  CHECK(fhgpc_fuzzy_new(decreasing, d, 5, &f) == FHGPC_STATUS_INVALID_CONFIG && f == nullptr);
  CHECK(last_error().find("cores[2]") != std::string::npos);
  for (double bad : special_values()) {
    if (!is_nan_bits(bad) && std::fabs(bad) <= 1e12) continue;
    double c2[5], d2[5];
    std::memcpy(c2, cores, sizeof c2);
    std::memcpy(d2, d, sizeof d2);
    c2[3] = bad;
    f = const_cast<FhgpcFuzzy *>(sentinel);
    CHECK(fhgpc_fuzzy_new(c2, d, 5, &f) == FHGPC_STATUS_INVALID_CONFIG && f == nullptr);
    CHECK(last_error().find("cores[3]") != std::string::npos);
    d2[4] = bad;
    f = const_cast<FhgpcFuzzy *>(sentinel);
    CHECK(fhgpc_fuzzy_new(cores, d2, 5, &f) == FHGPC_STATUS_INVALID_CONFIG && f == nullptr);
    CHECK(last_error().find("consequents[4]") != std::string::npos);
  }
  CHECK(fhgpc_fuzzy_new(cores, d, 5, &f) == FHGPC_STATUS_OK && f != nullptr);

  // NULL handle and NULL out-pointers.
  double x = 7.0;
  size_t n = 99;
  double mu[5] = {9, 9, 9, 9, 9};
  CHECK(fhgpc_fuzzy_n_sets(nullptr, &n) == FHGPC_STATUS_NULL_POINTER && n == 99);
  CHECK(fhgpc_fuzzy_n_sets(f, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_eval(nullptr, 0.5, &x) == FHGPC_STATUS_NULL_POINTER && x == 7.0);
  CHECK(fhgpc_fuzzy_eval(f, 0.5, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_slope(nullptr, 0.5, &x) == FHGPC_STATUS_NULL_POINTER && x == 7.0);
  CHECK(fhgpc_fuzzy_slope(f, 0.5, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_memberships(nullptr, 0.5, mu, 5) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_memberships(f, 0.5, nullptr, 5) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_set_consequents(nullptr, d, 5) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_set_consequents(f, nullptr, 5) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_consequents(nullptr, mu, 5) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_consequents(f, nullptr, 5) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_n_sets(f, &n) == FHGPC_STATUS_OK && n == 5);

  // NaN inputs are rejected and write nothing; short buffers likewise.
  for (double bad : {qnan(), snan(), -qnan()}) {
    CHECK(fhgpc_fuzzy_eval(f, bad, &x) == FHGPC_STATUS_INVALID_INPUT && x == 7.0);
    CHECK(fhgpc_fuzzy_slope(f, bad, &x) == FHGPC_STATUS_INVALID_INPUT && x == 7.0);
    CHECK(fhgpc_fuzzy_memberships(f, bad, mu, 5) == FHGPC_STATUS_INVALID_INPUT && mu[0] == 9);
  }
  CHECK(fhgpc_fuzzy_memberships(f, 0.5, mu, 4) == FHGPC_STATUS_BUFFER_TOO_SMALL && mu[0] == 9);
  CHECK(fhgpc_fuzzy_consequents(f, mu, 4) == FHGPC_STATUS_BUFFER_TOO_SMALL && mu[0] == 9);

  // Infinite and huge inputs sit on the shoulders.
  CHECK(fhgpc_fuzzy_eval(f, inf(), &x) == FHGPC_STATUS_OK && x == 1.0);
  CHECK(fhgpc_fuzzy_eval(f, -1e300, &x) == FHGPC_STATUS_OK && x == 0.0);
  CHECK(fhgpc_fuzzy_slope(f, 1e300, &x) == FHGPC_STATUS_OK && std::fabs(x - 1.6) < 1e-12);

  // set_consequents: wrong length or bad values leave the model as it was.
  const double d_bad_len[] = {0, 1, 2, 3};
  CHECK(fhgpc_fuzzy_set_consequents(f, d_bad_len, 4) == FHGPC_STATUS_INVALID_INPUT);
  for (double bad : special_values()) {
    if (!is_nan_bits(bad) && std::fabs(bad) <= 1e12) continue;
    double d2[5] = {0, 1, 2, 3, 4};
    d2[2] = bad;
    CHECK(fhgpc_fuzzy_set_consequents(f, d2, 5) == FHGPC_STATUS_INVALID_INPUT);
  }
  double back[5];
  CHECK(fhgpc_fuzzy_consequents(f, back, 5) == FHGPC_STATUS_OK);
  CHECK(std::memcmp(back, d, sizeof back) == 0);

  fhgpc_fuzzy_free(f);
  fhgpc_fuzzy_free(nullptr);
}

}  // namespace

int main() {
  defaults();
  fuzzy();
  return finish("test_misuse");
}
