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


// min (x0-1)^2 + (x1-2.5)^2  s.t.  x0 + x1 <= 1, x >= 0: x = (0, 1).
struct SmallQp {
  double h[4] = {2, 0, 0, 2};
  double f[2] = {-2, -5};
  double a[2] = {1, 1};
  double b[1] = {1};
  double lb[2] = {0, 0};
  double ub[2] = {inf(), inf()};
  FhgpcQpProblem view() {
    FhgpcQpProblem p;
    std::memset(&p, 0, sizeof p);
    p.struct_size = sizeof p;
    p.n = 2;
    p.m = 1;
    p.m_eq = 0;
    p.h = h;
    p.f = f;
    p.a = a;
    p.b = b;
    p.lb = lb;
    p.ub = ub;
    return p;
  }
};

void qp() {
  FhgpcQp *q = reinterpret_cast<FhgpcQp *>(uintptr_t(0x10));
  CHECK(fhgpc_qp_new(2, 1, 0, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_qp_new(0, 1, 0, &q) == FHGPC_STATUS_INVALID_CONFIG && q == nullptr);
  q = reinterpret_cast<FhgpcQp *>(uintptr_t(0x10));
  CHECK(fhgpc_qp_new(FHGPC_QP_MAX_DIM + 1, 1, 0, &q) == FHGPC_STATUS_INVALID_CONFIG && q == nullptr);
  CHECK(fhgpc_qp_new(2, 1, 0, &q) == FHGPC_STATUS_OK && q != nullptr);

  SmallQp d;
  FhgpcQpProblem p = d.view();
  double x[2] = {7, 7};
  uint32_t it = 99;
  CHECK(fhgpc_qp_solve(nullptr, &p, x, 2, &it) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_qp_solve(q, nullptr, x, 2, &it) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_qp_solve(q, &p, nullptr, 2, &it) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_qp_solve(q, &p, x, 1, &it) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  for (uint32_t size : wrong_sizes<FhgpcQpProblem>()) {
    FhgpcQpProblem w = p;
    w.struct_size = size;
    CHECK(fhgpc_qp_solve(q, &w, x, 2, &it) == FHGPC_STATUS_INVALID_INPUT);
  }
  auto expect = [&](FhgpcQpProblem w, FhgpcStatus st) {
    CHECK(fhgpc_qp_solve(q, &w, x, 2, &it) == st);
  };
  FhgpcQpProblem w = p;
  w.n = 0;
  expect(w, FHGPC_STATUS_INVALID_INPUT);
  w = p;
  w.n = 3;  // above n_max
  expect(w, FHGPC_STATUS_INVALID_INPUT);
  w = p;
  w.m_eq = 1;  // m + m_eq above m_max
  expect(w, FHGPC_STATUS_INVALID_INPUT);
  w = p;
  w.h = nullptr;
  expect(w, FHGPC_STATUS_NULL_POINTER);
  w = p;
  w.a = nullptr;
  expect(w, FHGPC_STATUS_NULL_POINTER);
  CHECK(x[0] == 7 && x[1] == 7 && it == 99);
  // Every array with every non-admissible value.
  for (int k = 0; k < 6; ++k) {
    for (double bad : special_values()) {
      const bool number = !is_nan_bits(bad) && std::fabs(bad) <= 1e12;
      const bool allowed_inf = (bad == inf() && (k == 3 || k == 5)) || (bad == -inf() && k == 4);
      if (number || allowed_inf) continue;
      SmallQp e;
      double *arr[] = {e.h, e.f, e.a, e.b, e.lb, e.ub};
      arr[k][0] = bad;
      FhgpcQpProblem v = e.view();
      CHECK(fhgpc_qp_solve(q, &v, x, 2, &it) == FHGPC_STATUS_INVALID_INPUT);
    }
  }
  CHECK(x[0] == 7 && x[1] == 7 && it == 99);
  double y[5];
  CHECK(fhgpc_qp_multipliers(q, y, 5) == FHGPC_STATUS_INVALID_INPUT);  // no solve yet
  {  // asymmetric and indefinite H
    SmallQp e;
    e.h[1] = 1.0;
    FhgpcQpProblem v = e.view();
    CHECK(fhgpc_qp_solve(q, &v, x, 2, &it) == FHGPC_STATUS_INVALID_INPUT);
    e.h[1] = 0.0;
    e.h[3] = -1.0;
    v = e.view();
    CHECK(fhgpc_qp_solve(q, &v, x, 2, &it) == FHGPC_STATUS_INVALID_INPUT);
  }
  CHECK(fhgpc_qp_solve(q, &p, x, 2, &it) == FHGPC_STATUS_OK);
  CHECK(std::fabs(x[0]) < 1e-12 && std::fabs(x[1] - 1.0) < 1e-12);
  CHECK(fhgpc_qp_multipliers(q, y, 4) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(fhgpc_qp_multipliers(q, nullptr, 5) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_qp_multipliers(q, y, 5) == FHGPC_STATUS_OK);
  CHECK(fhgpc_qp_certificate(q, y, 5) == FHGPC_STATUS_INVALID_INPUT);
  // Stationarity H x + f + A' y_A - y_lb + y_ub = 0.
  CHECK(std::fabs(2 * x[0] - 2 + y[0] - y[1] + y[3]) < 1e-9);
  CHECK(std::fabs(2 * x[1] - 5 + y[0] - y[2] + y[4]) < 1e-9);

  // Without bounds (NULL lb, ub) the row alone binds: x = (-0.25, 1.25).
  w = p;
  w.lb = nullptr;
  w.ub = nullptr;
  CHECK(fhgpc_qp_solve(q, &w, x, 2, &it) == FHGPC_STATUS_OK);
  CHECK(std::fabs(x[0] + 0.25) < 1e-12 && std::fabs(x[1] - 1.25) < 1e-12);

  // Infeasible: x0 + x1 <= -1 with x >= 0; the certificate proves it.
  SmallQp e;
  e.b[0] = -1;
  FhgpcQpProblem v = e.view();
  x[0] = x[1] = 7;
  CHECK(fhgpc_qp_solve(q, &v, x, 2, &it) == FHGPC_STATUS_INFEASIBLE);
  CHECK(x[0] == 7 && x[1] == 7);
  CHECK(fhgpc_qp_certificate(q, y, 5) == FHGPC_STATUS_OK);
  CHECK(y[0] >= 0 && y[1] >= 0 && y[2] >= 0 && y[3] >= 0 && y[4] >= 0);
  CHECK(std::fabs(y[0] - y[1] + y[3]) < 1e-9 && std::fabs(y[0] - y[2] + y[4]) < 1e-9);
  // b'y_A - lb'y_lb = -1 (lb = 0; the infinite upper bounds carry y_ub = 0).
  CHECK(std::fabs(-y[0] + 1.0) < 1e-9 && y[3] == 0 && y[4] == 0);
  CHECK(fhgpc_qp_multipliers(q, y, 5) == FHGPC_STATUS_INVALID_INPUT);

  fhgpc_qp_free(q);
  fhgpc_qp_free(nullptr);
}

void miqp() {
  FhgpcMiqp *s = reinterpret_cast<FhgpcMiqp *>(uintptr_t(0x10));
  CHECK(fhgpc_miqp_new(0, 1, 0, 0, &s) == FHGPC_STATUS_INVALID_CONFIG && s == nullptr);
  CHECK(fhgpc_miqp_new(2, 1, 0, 0, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_miqp_new(2, 1, 0, 0, &s) == FHGPC_STATUS_OK && s != nullptr);
  // min (x0-0.6)^2 + (x1-0.4)^2, x binary, x0 + x1 <= 1: x = (1, 0).
  double h[4] = {2, 0, 0, 2}, f[2] = {-1.2, -0.8}, a[2] = {1, 1}, b[1] = {1};
  FhgpcQpProblem p;
  std::memset(&p, 0, sizeof p);
  p.struct_size = sizeof p;
  p.n = 2;
  p.m = 1;
  p.h = h;
  p.f = f;
  p.a = a;
  p.b = b;
  const size_t bin[2] = {0, 1};
  double x[2] = {7, 7};
  uint32_t nodes = 0;
  CHECK(fhgpc_miqp_solve(nullptr, &p, bin, 2, nullptr, x, 2, &nodes) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_miqp_solve(s, &p, nullptr, 2, nullptr, x, 2, &nodes) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_miqp_solve(s, &p, bin, 2, nullptr, nullptr, 2, &nodes) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_miqp_solve(s, &p, bin, 2, nullptr, x, 1, &nodes) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  const size_t out_of_range[1] = {2}, repeated[2] = {1, 1};
  CHECK(fhgpc_miqp_solve(s, &p, out_of_range, 1, nullptr, x, 2, &nodes) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_miqp_solve(s, &p, repeated, 2, nullptr, x, 2, &nodes) == FHGPC_STATUS_INVALID_INPUT);
  std::vector<size_t> many(65, 0);
  CHECK(fhgpc_miqp_solve(s, &p, many.data(), 65, nullptr, x, 2, &nodes) == FHGPC_STATUS_INVALID_INPUT);
  for (double bad : special_values()) {
    if (!is_nan_bits(bad) && std::fabs(bad) <= 1e12) continue;
    const double inc[2] = {bad, 0.0};
    CHECK(fhgpc_miqp_solve(s, &p, bin, 2, inc, x, 2, &nodes) == FHGPC_STATUS_INVALID_INPUT);
  }
  CHECK(x[0] == 7 && x[1] == 7 && nodes == 0);
  CHECK(fhgpc_miqp_solve(s, &p, bin, 2, nullptr, x, 2, &nodes) == FHGPC_STATUS_OK);
  CHECK(x[0] == 1.0 && x[1] == 0.0 && nodes >= 1);
  // Infeasible: x0 + x1 <= -0.5 over binaries.
  b[0] = -0.5;
  x[0] = x[1] = 7;
  CHECK(fhgpc_miqp_solve(s, &p, bin, 2, nullptr, x, 2, &nodes) == FHGPC_STATUS_INFEASIBLE);
  CHECK(x[0] == 7 && x[1] == 7);
  fhgpc_miqp_free(s);
  fhgpc_miqp_free(nullptr);
}

}  // namespace

int main() {
  defaults();
  fuzzy();
  qp();
  miqp();
  return finish("test_misuse");
}
