// The C contract under misuse: NULL handles and out-pointers, wrong
// struct_size, invalid configurations field by field, NaN/inf/huge inputs,
// short buffers, save size queries, truncated and bit-flipped saved states.
// Each call must return its documented status, write nothing it should not,
// and never crash (scripts/ctest also runs this under ASan and UBSan).
#include <cmath>
#include <cstring>
#include <algorithm>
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
    if (admissible(bad)) continue;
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
    if (admissible(bad)) continue;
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
      const bool number = admissible(bad);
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
  SmallQp e;
  e.f[0] = -1.2;
  e.f[1] = -0.8;
  FhgpcQpProblem p = e.view();
  p.lb = nullptr;
  p.ub = nullptr;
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
    if (admissible(bad)) continue;
    const double inc[2] = {bad, 0.0};
    CHECK(fhgpc_miqp_solve(s, &p, bin, 2, inc, x, 2, &nodes) == FHGPC_STATUS_INVALID_INPUT);
  }
  CHECK(x[0] == 7 && x[1] == 7 && nodes == 0);
  CHECK(fhgpc_miqp_solve(s, &p, bin, 2, nullptr, x, 2, &nodes) == FHGPC_STATUS_OK);
  CHECK(x[0] == 1.0 && x[1] == 0.0 && nodes >= 1);
  // Infeasible: x0 + x1 <= -0.5 over binaries.
  e.b[0] = -0.5;
  x[0] = x[1] = 7;
  CHECK(fhgpc_miqp_solve(s, &p, bin, 2, nullptr, x, 2, &nodes) == FHGPC_STATUS_INFEASIBLE);
  CHECK(x[0] == 7 && x[1] == 7);
  fhgpc_miqp_free(s);
  fhgpc_miqp_free(nullptr);
}


FhgpcController *const kSentinelCtrl = reinterpret_cast<FhgpcController *>(uintptr_t(0x10));

// One invalid field: the constructor fails with INVALID_CONFIG, leaves *out
// NULL and names the field in the message.
struct BadField {
  const char *field;  // the field the message must name
  std::function<void(FhgpcConfig &)> set;
};

void controller_construction() {
  FhgpcConfig cfg = small_config();
  FhgpcController *c = kSentinelCtrl;
  CHECK(fhgpc_controller_new(&cfg, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_new(nullptr, &c) == FHGPC_STATUS_NULL_POINTER && c == nullptr);
  for (uint32_t size : wrong_sizes<FhgpcConfig>()) {
    FhgpcConfig w = cfg;
    w.struct_size = size;
    c = kSentinelCtrl;
    CHECK(fhgpc_controller_new(&w, &c) == FHGPC_STATUS_INVALID_CONFIG && c == nullptr);
    c = kSentinelCtrl;
    CHECK(fhgpc_controller_new_ex(&w, nullptr, &c) == FHGPC_STATUS_INVALID_CONFIG && c == nullptr);
  }

  const double nan = qnan(), sn = snan(), big = 2e12;
  std::vector<BadField> bad = {
      {"sample_time", [](FhgpcConfig &x) { x.sample_time = 0; }},
      {"sample_time", [](FhgpcConfig &x) { x.sample_time = -1; }},
      {"sample_time", [=](FhgpcConfig &x) { x.sample_time = sn; }},
      {"sample_time", [=](FhgpcConfig &x) { x.sample_time = big; }},
      {"sample_time", [](FhgpcConfig &x) { x.sample_time = inf(); }},
      {"n_sets", [](FhgpcConfig &x) { x.n_sets = 0; }},
      {"n_sets", [](FhgpcConfig &x) { x.n_sets = 1; }},
      {"n_sets", [](FhgpcConfig &x) { x.n_sets = 65; }},
      {"n_sets", [](FhgpcConfig &x) { x.n_sets = 0xFFFFFFFFu; }},
      {"u_min", [=](FhgpcConfig &x) { x.u_min = nan; }},
      {"u_min", [](FhgpcConfig &x) { x.u_min = -inf(); }},
      {"u_min", [=](FhgpcConfig &x) { x.u_min = -big; }},
      {"u_max", [](FhgpcConfig &x) { x.u_max = x.u_min; }},
      {"u_max", [=](FhgpcConfig &x) { x.u_max = sn; }},
      {"u_max", [](FhgpcConfig &x) { x.u_max = inf(); }},
      {"du_max", [](FhgpcConfig &x) { x.du_max = 0; }},
      {"du_max", [](FhgpcConfig &x) { x.du_max = -0.1; }},
      {"du_max", [](FhgpcConfig &x) { x.du_max = -inf(); }},
      {"du_max", [=](FhgpcConfig &x) { x.du_max = nan; }},
      {"na", [](FhgpcConfig &x) { x.na = 0; }},
      {"na", [](FhgpcConfig &x) { x.na = 9; }},
      {"nb", [](FhgpcConfig &x) { x.nb = 0; }},
      {"nb", [](FhgpcConfig &x) { x.nb = 9; }},
      {"nd", [](FhgpcConfig &x) { x.nd = 256; }},
      {"nd_max", [](FhgpcConfig &x) { x.nd_max = 256; }},
      {"forgetting", [](FhgpcConfig &x) { x.forgetting = 0.89; }},
      {"forgetting", [](FhgpcConfig &x) { x.forgetting = 1.01; }},
      {"forgetting", [=](FhgpcConfig &x) { x.forgetting = nan; }},
      {"p0", [](FhgpcConfig &x) { x.p0 = 0; }},
      {"p0", [](FhgpcConfig &x) { x.p0 = -1; }},
      {"p0", [](FhgpcConfig &x) { x.p0 = inf(); }},
      {"p0", [=](FhgpcConfig &x) { x.p0 = big; }},
      {"hp", [](FhgpcConfig &x) { x.hp = 0; }},
      {"hp", [](FhgpcConfig &x) { x.hp = 1001; }},
      {"hc", [](FhgpcConfig &x) { x.hc = 0; }},
      {"hc", [](FhgpcConfig &x) { x.hc = x.hp + 1; }},
      {"hc", [](FhgpcConfig &x) { x.hp = 1000; x.hc = 101; }},
      {"lambda", [](FhgpcConfig &x) { x.lambda = -0.1; }},
      {"lambda", [=](FhgpcConfig &x) { x.lambda = sn; }},
      {"lambda", [](FhgpcConfig &x) { x.lambda = inf(); }},
      {"dv_max", [](FhgpcConfig &x) { x.dv_max = 0; }},
      {"dv_max", [](FhgpcConfig &x) { x.dv_max = -inf(); }},
      {"dv_max", [=](FhgpcConfig &x) { x.dv_max = nan; }},
      {"y_min", [=](FhgpcConfig &x) { x.y_min = nan; }},
      {"y_min", [](FhgpcConfig &x) { x.y_min = inf(); }},
      {"y_max", [](FhgpcConfig &x) { x.y_min = 1; x.y_max = 0; }},
      {"y_max", [=](FhgpcConfig &x) { x.y_max = sn; }},
      {"y_max", [](FhgpcConfig &x) { x.y_max = -inf(); }},
      {"xi", [](FhgpcConfig &x) { x.xi = -0.1; }},
      {"xi", [](FhgpcConfig &x) { x.xi = 2.0; }},
      {"xi", [=](FhgpcConfig &x) { x.xi = nan; }},
      {"ref_filter_pole", [](FhgpcConfig &x) { x.ref_filter_pole = -0.1; }},
      {"ref_filter_pole", [](FhgpcConfig &x) { x.ref_filter_pole = 1.0; }},
      {"ref_filter_pole", [=](FhgpcConfig &x) { x.ref_filter_pole = nan; }},
      {"backlash", [](FhgpcConfig &x) { x.backlash = -0.1; }},
      {"backlash", [](FhgpcConfig &x) { x.backlash = x.u_max - x.u_min; }},
      {"backlash", [=](FhgpcConfig &x) { x.backlash = sn; }},
      {"u_init", [](FhgpcConfig &x) { x.u_init = x.u_min - 0.1; }},
      {"u_init", [](FhgpcConfig &x) { x.u_init = x.u_max + 0.1; }},
      {"u_init", [=](FhgpcConfig &x) { x.u_init = nan; }},
  };
  for (const BadField &b : bad) {
    FhgpcConfig w = small_config();
    b.set(w);
    c = kSentinelCtrl;
    const FhgpcStatus st = fhgpc_controller_new(&w, &c);
    CHECK(st == FHGPC_STATUS_INVALID_CONFIG && c == nullptr);
    const std::string msg = last_error();
    if (msg.find(b.field) == std::string::npos) {
      std::printf("config field %s: message '%s' does not name it\n", b.field, msg.c_str());
      CHECK(false);
    }
  }

  // Tuning: unknown size, each field out of range.
  FhgpcTuning t;
  t.struct_size = sizeof t;
  fhgpc_tuning_default(&t);
  for (uint32_t size : wrong_sizes<FhgpcTuning>()) {
    FhgpcTuning w = t;
    w.struct_size = size;
    c = kSentinelCtrl;
    CHECK(fhgpc_controller_new_ex(&cfg, &w, &c) == FHGPC_STATUS_INVALID_INPUT && c == nullptr);
  }
  std::vector<std::pair<const char *, std::function<void(FhgpcTuning &)>>> bad_t = {
      {"output_penalty", [](FhgpcTuning &x) { x.output_penalty = 0; }},
      {"output_penalty", [=](FhgpcTuning &x) { x.output_penalty = sn; }},
      {"qp_max_iter", [](FhgpcTuning &x) { x.qp_max_iter = 0; }},
      {"qp_max_iter", [](FhgpcTuning &x) { x.qp_max_iter = 10001; }},
      {"mip_max_nodes", [](FhgpcTuning &x) { x.mip_max_nodes = 0; }},
      {"mip_max_nodes", [](FhgpcTuning &x) { x.mip_max_nodes = 4097; }},
      {"prior_time_constant", [](FhgpcTuning &x) { x.prior_time_constant = 0; }},
      {"covariance_max", [](FhgpcTuning &x) { x.covariance_max = -1; }},
      {"forgetting_max", [](FhgpcTuning &x) { x.forgetting_max = 0.5; }},
      {"forgetting_max", [](FhgpcTuning &x) { x.forgetting_max = 1.5; }},
      {"noise_std", [](FhgpcTuning &x) { x.noise_std = 0; }},
      {"excitation_threshold", [](FhgpcTuning &x) { x.excitation_threshold = -1; }},
      {"accept_window", [](FhgpcTuning &x) { x.accept_window = 0; }},
      {"dither_amplitude", [=](FhgpcTuning &x) { x.dither_amplitude = nan; }},
      {"probe_amplitude", [=](FhgpcTuning &x) { x.probe_amplitude = nan; }},
      {"probe_amplitude", [](FhgpcTuning &x) { x.probe_amplitude = 1.5; }},
      {"oscillation_monitor", [](FhgpcTuning &x) { x.oscillation_monitor = 2; }},
      {"actuator_move_penalty", [](FhgpcTuning &x) { x.actuator_move_penalty = 2; }},
      {"backlash_compensation", [](FhgpcTuning &x) { x.backlash_compensation = 3; }},
  };
  for (auto &b : bad_t) {
    FhgpcTuning w = t;
    b.second(w);
    c = kSentinelCtrl;
    CHECK(fhgpc_controller_new_ex(&cfg, &w, &c) == FHGPC_STATUS_INVALID_CONFIG && c == nullptr);
    CHECK(last_error().find(b.first) != std::string::npos);
  }
  CHECK(fhgpc_controller_new_ex(&cfg, &t, &c) == FHGPC_STATUS_OK && c != nullptr);
  fhgpc_controller_free(c);
  CHECK(fhgpc_controller_new_ex(&cfg, nullptr, &c) == FHGPC_STATUS_OK && c != nullptr);
  fhgpc_controller_free(c);
  fhgpc_controller_free(nullptr);
}

// Runs `n` good closed-loop samples on c and plant from sample k0.
double run_loop(FhgpcController *c, Plant &plant, int k0, int n) {
  double u = 0.0;
  for (int k = k0; k < k0 + n; ++k) {
    CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
    plant.step(u);
  }
  return u;
}

// Runs `n` samples of twin loops from sample k0, a on pa and b on pb: every
// sample OK and the two inputs bit-identical.
void run_twins(FhgpcController *a, Plant &pa, FhgpcController *b, Plant &pb, int k0, int n) {
  for (int k = k0; k < k0 + n; ++k) {
    double ua = 0, ub = 0;
    CHECK(fhgpc_controller_step(a, setpoint_at(k), pa.y, &ua) == FHGPC_STATUS_OK);
    CHECK(fhgpc_controller_step(b, setpoint_at(k), pb.y, &ub) == FHGPC_STATUS_OK);
    CHECK(ua == ub);
    pa.step(ua);
    pb.step(ub);
  }
}

void controller_per_sample() {
  const FhgpcConfig cfg = small_config();
  FhgpcController *a = nullptr, *b = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &a) == FHGPC_STATUS_OK);
  CHECK(fhgpc_controller_new(&cfg, &b) == FHGPC_STATUS_OK);
  Plant pa, pb;
  run_loop(a, pa, 0, 60);
  run_loop(b, pb, 0, 60);

  // NULL handle and out-pointer: nothing changes, nothing counts.
  double u = 42.0;
  const uint64_t steps = diagnostics_of(a).steps;
  CHECK(steps == 60);
  CHECK(fhgpc_controller_step(nullptr, 0.5, 0.1, &u) == FHGPC_STATUS_NULL_POINTER && u == 42.0);
  CHECK(fhgpc_controller_step(a, 0.5, 0.1, nullptr) == FHGPC_STATUS_NULL_POINTER);

  // Every non-admissible measurement and set point on a: INVALID_INPUT, the
  // last output held, not counted, the rejection flagged. b never sees them.
  FhgpcDiagnostics before = diagnostics_of(a);
  const std::vector<double> model_before = model_of(a, cfg);
  for (double bad : special_values()) {
    if (admissible(bad)) continue;
    u = 42.0;
    CHECK(fhgpc_controller_step(a, setpoint_at(60), bad, &u) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(u == before.u);
    CHECK((diagnostics_of(a).flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0);
    u = 42.0;
    CHECK(fhgpc_controller_step(a, bad, pa.y, &u) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(u == before.u);
  }
  CHECK(diagnostics_of(a).steps == steps);
  CHECK(model_of(a, cfg) == model_before);
  // Kept its state: from here a and b run bit-identical loops.
  run_twins(a, pa, b, pb, 60, 60);
  CHECK(model_of(a, cfg) == model_of(b, cfg));

  // step_ex: NULL pointers, unknown struct sizes (nothing written), unknown
  // quality and mode (held output written), bad u_applied.
  FhgpcStepInput in;
  in.struct_size = sizeof in;
  fhgpc_step_input_default(&in);
  in.setpoint = 0.5;
  in.y = pa.y;
  FhgpcStepOutput out = poisoned_struct<FhgpcStepOutput>(sizeof(FhgpcStepOutput));
  const FhgpcStepOutput out_before = out;
  CHECK(fhgpc_controller_step_ex(nullptr, &in, &out) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_step_ex(a, nullptr, &out) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_step_ex(a, &in, nullptr) == FHGPC_STATUS_NULL_POINTER);
  for (uint32_t size : wrong_sizes<FhgpcStepInput>()) {
    FhgpcStepInput w = in;
    w.struct_size = size;
    CHECK(fhgpc_controller_step_ex(a, &w, &out) == FHGPC_STATUS_INVALID_INPUT);
  }
  for (uint32_t size : wrong_sizes<FhgpcStepOutput>()) {
    FhgpcStepOutput w = poisoned_struct<FhgpcStepOutput>(size);
    const FhgpcStepOutput w0 = w;
    CHECK(fhgpc_controller_step_ex(a, &in, &w) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(same_bytes(w, w0));
  }
  CHECK(same_bytes(out, out_before));
  const double held = diagnostics_of(a).u;
  for (uint32_t q : {3u, 100u, 0xFFFFFFFFu}) {
    FhgpcStepInput w = in;
    w.y_quality = q;
    out = poisoned_struct<FhgpcStepOutput>(sizeof(FhgpcStepOutput));
    CHECK(fhgpc_controller_step_ex(a, &w, &out) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(out.u == held && out.struct_size == sizeof out);
    w = in;
    w.mode = q;
    CHECK(fhgpc_controller_step_ex(a, &w, &out) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(out.u == held);
  }
  for (double bad : {inf(), -inf(), cfg.u_max + 0.1, cfg.u_min - 0.1, 1e300}) {
    FhgpcStepInput w = in;
    w.u_applied = bad;
    CHECK(fhgpc_controller_step_ex(a, &w, &out) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(out.u == held);
  }
  CHECK(diagnostics_of(a).steps == 120);

  // set_applied_input.
  CHECK(fhgpc_controller_set_applied_input(nullptr, 0.5) == FHGPC_STATUS_NULL_POINTER);
  for (double bad : {inf(), -inf(), cfg.u_max + 0.1, cfg.u_min - 0.1, 1e300, -1e300})
    CHECK(fhgpc_controller_set_applied_input(a, bad) == FHGPC_STATUS_INVALID_INPUT);
  for (double fine : {qnan(), snan(), cfg.u_min, cfg.u_max, 0.5})
    CHECK(fhgpc_controller_set_applied_input(a, fine) == FHGPC_STATUS_OK);

  // model: NULL pointers and short buffers write nothing; unity gain.
  double ma[8], mb[8], md[64];
  for (double &x : ma) x = 99;
  CHECK(fhgpc_controller_model(nullptr, ma, 8, mb, 8, md, 64) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_model(a, nullptr, 8, mb, 8, md, 64) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_model(a, ma, 8, nullptr, 8, md, 64) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_model(a, ma, 8, mb, 8, nullptr, 64) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_model(a, ma, cfg.na - 1, mb, 8, md, 64) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(fhgpc_controller_model(a, ma, 8, mb, cfg.nb - 1, md, 64) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(fhgpc_controller_model(a, ma, 8, mb, 8, md, cfg.n_sets - 1) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(ma[0] == 99);
  CHECK(fhgpc_controller_model(a, ma, 8, mb, 8, md, 64) == FHGPC_STATUS_OK);
  CHECK(ma[cfg.na] == 99);  // only na values written
  double sa = 0, sb = 0;
  for (uint32_t i = 0; i < cfg.na; ++i) sa += ma[i];
  for (uint32_t j = 0; j < cfg.nb; ++j) sb += mb[j];
  CHECK_NEAR(sb, 1.0 - sa, 1e-12);

  // diagnostics: NULL, unknown sizes (nothing written).
  FhgpcDiagnostics d = poisoned_struct<FhgpcDiagnostics>(sizeof(FhgpcDiagnostics));
  CHECK(fhgpc_controller_diagnostics(nullptr, &d) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_diagnostics(a, nullptr) == FHGPC_STATUS_NULL_POINTER);
  for (uint32_t size : wrong_sizes<FhgpcDiagnostics>()) {
    FhgpcDiagnostics w = poisoned_struct<FhgpcDiagnostics>(size);
    const FhgpcDiagnostics w0 = w;
    CHECK(fhgpc_controller_diagnostics(a, &w) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(same_bytes(w, w0));
  }
  fhgpc_controller_free(a);
  fhgpc_controller_free(b);
}

// Every status other than OK records its own message and OK leaves the
// last one alone (ABI.md: a failed call sets the thread's message; after a
// TIME_LIMIT, NUMERICAL or INFEASIBLE sample the host must not read a stale
// one). A backlash loop whose plan goes to the branch-and-bound (a command
// rate of a tenth of the dead band: 12 moves; plans of up to 8 moves are
// solved by the exact mode search, which has no node limit) with a node
// limit of 2 returns TIME_LIMIT on most samples.
void controller_statuses_have_messages() {
  FhgpcConfig cfg = small_config();
  cfg.backlash = 0.05;
  cfg.du_max = 0.005;
  FhgpcTuning t;
  t.struct_size = sizeof t;
  CHECK(fhgpc_tuning_default(&t) == FHGPC_STATUS_OK);
  t.mip_max_nodes = 2;
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new_ex(&cfg, &t, &c) == FHGPC_STATUS_OK);
  Plant plant;
  int time_limit = 0, stale = 0, overwritten = 0;
  for (int k = 0; k < 200; ++k) {
    double x = 0, u = 0;
    CHECK(fhgpc_fuzzy_eval(nullptr, 0.0, &x) == FHGPC_STATUS_NULL_POINTER);
    const std::string before = last_error();
    const FhgpcStatus s = fhgpc_controller_step(c, setpoint_at(k), plant.y, &u);
    plant.step(u);
    if (s == FHGPC_STATUS_TIME_LIMIT) ++time_limit;
    if (s != FHGPC_STATUS_OK && last_error() == before) ++stale;
    if (s == FHGPC_STATUS_OK && last_error() != before) ++overwritten;
  }
  std::printf("backlash loop, 2 nodes: %d of 200 samples TIME_LIMIT\n", time_limit);
  CHECK(time_limit > 0);
  CHECK(stale == 0);
  CHECK(overwritten == 0);
  fhgpc_controller_free(c);
}

void controller_save_load() {
  const FhgpcConfig cfg = small_config();
  FhgpcController *a = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &a) == FHGPC_STATUS_OK);
  Plant pa;
  run_loop(a, pa, 0, 80);

  size_t need = 0;
  CHECK(fhgpc_controller_save(nullptr, nullptr, 0, &need) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_save(a, nullptr, 0, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_save(a, nullptr, 16, &need) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_save(a, nullptr, 0, &need) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(need > 0);
  std::vector<uint8_t> buf(need + 16, 0xA5);
  size_t written = 0;
  CHECK(fhgpc_controller_save(a, buf.data(), need - 1, &written) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(written == need);
  bool untouched = true;
  for (uint8_t x : buf) untouched &= x == 0xA5;
  CHECK(untouched);
  CHECK(fhgpc_controller_save(a, buf.data(), buf.size(), &written) == FHGPC_STATUS_OK);
  CHECK(written == need && buf[need] == 0xA5);
  buf.resize(need);

  FhgpcController *b = kSentinelCtrl;
  CHECK(fhgpc_controller_load(buf.data(), buf.size(), nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_load(nullptr, 10, &b) == FHGPC_STATUS_NULL_POINTER && b == nullptr);
  b = kSentinelCtrl;
  CHECK(fhgpc_controller_load(nullptr, 0, &b) == FHGPC_STATUS_INVALID_INPUT && b == nullptr);
  // Every truncation.
  int bad_truncations = 0;
  for (size_t len = 0; len < need; ++len) {
    b = kSentinelCtrl;
    if (fhgpc_controller_load(buf.data(), len, &b) != FHGPC_STATUS_INVALID_INPUT || b != nullptr)
      ++bad_truncations;
  }
  CHECK(bad_truncations == 0);
  // One flipped bit in every byte (the bit position cycles).
  int bad_flips = 0;
  for (size_t i = 0; i < need; ++i) {
    std::vector<uint8_t> f = buf;
    f[i] ^= uint8_t(1u << (i % 8));
    b = kSentinelCtrl;
    if (fhgpc_controller_load(f.data(), f.size(), &b) != FHGPC_STATUS_INVALID_INPUT || b != nullptr) {
      ++bad_flips;
      fhgpc_controller_free(b == kSentinelCtrl ? nullptr : b);
    }
  }
  CHECK(bad_flips == 0);
  if (bad_flips) std::printf("%d of %zu bit flips were accepted\n", bad_flips, need);
  // Trailing garbage is not a state either.
  std::vector<uint8_t> longer = buf;
  longer.push_back(0);
  b = kSentinelCtrl;
  CHECK(fhgpc_controller_load(longer.data(), longer.size(), &b) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(b == nullptr);

  // The intact state continues exactly where a stopped.
  CHECK(fhgpc_controller_load(buf.data(), buf.size(), &b) == FHGPC_STATUS_OK && b != nullptr);
  CHECK(diagnostics_of(b).steps == 80);
  Plant pb = pa;
  run_twins(a, pa, b, pb, 80, 80);
  fhgpc_controller_free(a);
  fhgpc_controller_free(b);
}

void gpc() {
  const double a[1] = {0.8}, b[2] = {0.15, 0.05};
  FhgpcGpc *g = reinterpret_cast<FhgpcGpc *>(uintptr_t(0x10));
  CHECK(fhgpc_gpc_new(a, 1, b, 2, 1, 10, 2, 0.1, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_gpc_new(nullptr, 1, b, 2, 1, 10, 2, 0.1, &g) == FHGPC_STATUS_NULL_POINTER && !g);
  struct Bad {
    size_t na, nb;
    uint32_t nd, hp, hc;
    double lambda;
  };
  const Bad bad[] = {{1, 0, 1, 10, 2, 0.1},   {9, 2, 1, 10, 2, 0.1},  {1, 9, 1, 10, 2, 0.1},
                     {1, 2, 256, 10, 2, 0.1}, {1, 2, 1, 0, 1, 0.1},   {1, 2, 1, 1001, 2, 0.1},
                     {1, 2, 1, 10, 0, 0.1},   {1, 2, 1, 10, 11, 0.1}, {1, 2, 1, 500, 101, 0.1},
                     {1, 2, 1, 10, 2, -1.0},  {1, 2, 1, 10, 2, qnan()}, {1, 2, 1, 10, 2, inf()}};
  double big_a[9] = {0}, big_b[9] = {1};
  for (const Bad &x : bad) {
    g = reinterpret_cast<FhgpcGpc *>(uintptr_t(0x10));
    CHECK(fhgpc_gpc_new(big_a, x.na, big_b, x.nb, x.nd, x.hp, x.hc, x.lambda, &g) ==
          FHGPC_STATUS_INVALID_CONFIG);
    CHECK(g == nullptr);
  }
  const double explosive[1] = {1.5};  // 1.5^300 ~ 1e52 over nd + hp
  CHECK(fhgpc_gpc_new(explosive, 1, b, 2, 1, 300, 2, 0.1, &g) == FHGPC_STATUS_INVALID_CONFIG);
  CHECK(last_error().find("1e50") != std::string::npos);
  CHECK(fhgpc_gpc_new(a, 1, b, 2, 1, 10, 2, 0.1, &g) == FHGPC_STATUS_OK && g);

  size_t hp = 0, hc = 0, ndv = 0, ny = 0;
  CHECK(fhgpc_gpc_sizes(nullptr, &hp, &hc, &ndv, &ny) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_gpc_sizes(g, &hp, &hc, &ndv, &ny) == FHGPC_STATUS_OK);
  CHECK(hp == 10 && hc == 2 && ndv == 2 && ny == 2);
  CHECK(fhgpc_gpc_sizes(g, nullptr, nullptr, nullptr, nullptr) == FHGPC_STATUS_OK);
  std::vector<double> H(20, 9), P(20, 9), Q(20, 9);
  CHECK(fhgpc_gpc_matrices(g, H.data(), 19, P.data(), 20, Q.data(), 20) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(fhgpc_gpc_matrices(g, H.data(), 20, nullptr, 20, Q.data(), 20) == FHGPC_STATUS_NULL_POINTER);
  CHECK(H[0] == 9 && P[0] == 9);
  CHECK(fhgpc_gpc_matrices(g, H.data(), 20, P.data(), 20, Q.data(), 20) == FHGPC_STATUS_OK);
  // H is lower triangular Toeplitz in the step response: H(0,1) = 0 and
  // H(0,0) = g(1) = b1 (the first effective step-response sample after nd).
  CHECK_NEAR(H[0], 0.15, 1e-15);
  CHECK(H[10] == 0.0);

  const double dv[2] = {0.0, 0.0}, y[2] = {0.0, 0.0}, w[1] = {1.0};
  double out = 7;
  CHECK(fhgpc_gpc_move(nullptr, dv, 2, y, 2, 0.0, w, 1, &out) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, w, 1, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_gpc_move(g, nullptr, 2, y, 2, 0.0, w, 1, &out) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_gpc_move(g, dv, 1, y, 2, 0.0, w, 1, &out) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 3, 0.0, w, 1, &out) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, w, 2, &out) == FHGPC_STATUS_INVALID_INPUT);
  for (double bad_v : {qnan(), snan(), inf(), 2e12}) {
    CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, bad_v, w, 1, &out) == FHGPC_STATUS_INVALID_INPUT);
    const double wb[1] = {bad_v};
    CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, wb, 1, &out) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(fhgpc_gpc_unconstrained_move(g, dv, 2, y, 2, wb, 1, &out) == FHGPC_STATUS_INVALID_INPUT);
  }
  CHECK(out == 7);
  // Without limits the constrained move is the unconstrained one.
  double free_move = 0;
  CHECK(fhgpc_gpc_unconstrained_move(g, dv, 2, y, 2, w, 1, &free_move) == FHGPC_STATUS_OK);
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, w, 1, &out) == FHGPC_STATUS_OK);
  CHECK_NEAR(out, free_move, 1e-9);
  CHECK(free_move > 0);
  // A profile of hp values equal to the constant gives the same move.
  std::vector<double> profile(10, 1.0);
  double out2 = 0;
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, profile.data(), 10, &out2) == FHGPC_STATUS_OK);
  CHECK_NEAR(out2, out, 1e-12);

  // Limits: validation, a binding rate limit, conflicting hard limits.
  FhgpcGpcLimits l = poisoned_struct<FhgpcGpcLimits>(3);
  const FhgpcGpcLimits l0 = l;
  CHECK(fhgpc_gpc_limits_default(&l) == FHGPC_STATUS_INVALID_INPUT && same_bytes(l, l0));
  CHECK(fhgpc_gpc_limits_default(nullptr) == FHGPC_STATUS_NULL_POINTER);
  l.struct_size = sizeof l;
  CHECK(fhgpc_gpc_limits_default(&l) == FHGPC_STATUS_OK);
  CHECK(fhgpc_gpc_set_limits(g, nullptr) == FHGPC_STATUS_NULL_POINTER);
  FhgpcGpcLimits m = l;
  m.struct_size = 7;
  CHECK(fhgpc_gpc_set_limits(g, &m) == FHGPC_STATUS_INVALID_INPUT);
  const std::vector<std::function<void(FhgpcGpcLimits &)>> bad_limits = {
      [](FhgpcGpcLimits &x) { x.v_min = qnan(); },  [](FhgpcGpcLimits &x) { x.v_min = inf(); },
      [](FhgpcGpcLimits &x) { x.v_max = -inf(); },  [](FhgpcGpcLimits &x) { x.dv_max = 0; },
      [](FhgpcGpcLimits &x) { x.dv_max = -inf(); }, [](FhgpcGpcLimits &x) { x.y_min = 1; x.y_max = 0; },
      [](FhgpcGpcLimits &x) { x.v_min = 1; x.v_max = 0; }, [](FhgpcGpcLimits &x) { x.y_max = 2e12; },
      [](FhgpcGpcLimits &x) { x.y_max = snan(); }};
  for (auto &set : bad_limits) {
    m = l;
    set(m);
    CHECK(fhgpc_gpc_set_limits(g, &m) == FHGPC_STATUS_INVALID_INPUT);
  }
  m = l;
  m.dv_max = 0.25 * free_move;
  CHECK(fhgpc_gpc_set_limits(g, &m) == FHGPC_STATUS_OK);
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, w, 1, &out) == FHGPC_STATUS_OK);
  CHECK_NEAR(out, 0.25 * free_move, 1e-9);
  double plan[2] = {9, 9};
  CHECK(fhgpc_gpc_plan(g, plan, 1) == FHGPC_STATUS_BUFFER_TOO_SMALL && plan[0] == 9);
  CHECK(fhgpc_gpc_plan(g, plan, 2) == FHGPC_STATUS_OK && plan[0] == out);
  double fr[10];
  CHECK(fhgpc_gpc_free_response(g, fr, 9) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(fhgpc_gpc_free_response(g, fr, 10) == FHGPC_STATUS_OK && fr[0] == 0.0);
  m.v_min = 0.5;  // v_prev = 0 is farther than dv_max below v_min: infeasible
  m.v_max = 1.0;
  CHECK(fhgpc_gpc_set_limits(g, &m) == FHGPC_STATUS_OK);
  CHECK(fhgpc_gpc_move(g, dv, 2, y, 2, 0.0, w, 1, &out) == FHGPC_STATUS_INFEASIBLE);

  // set_model / set_lambda.
  CHECK(fhgpc_gpc_set_model(g, a, 1, b, 1) == FHGPC_STATUS_INVALID_INPUT);
  const double a_explosive[1] = {1e4};  // 1e4^15 over nd + hp + nb + na + 1 samples
  CHECK(fhgpc_gpc_set_model(g, a_explosive, 1, b, 2) == FHGPC_STATUS_INVALID_INPUT);
  const double b_nan[2] = {qnan(), 0.0};
  CHECK(fhgpc_gpc_set_model(g, a, 1, b_nan, 2) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_gpc_matrices(g, H.data(), 20, P.data(), 20, Q.data(), 20) == FHGPC_STATUS_OK);
  CHECK_NEAR(H[0], 0.15, 1e-15);  // unchanged
  const double b_zero[2] = {0.0, 0.0};
  CHECK(fhgpc_gpc_set_lambda(g, 0.0) == FHGPC_STATUS_OK);
  CHECK(fhgpc_gpc_set_model(g, a, 1, b_zero, 2) == FHGPC_STATUS_NUMERICAL);
  CHECK(fhgpc_gpc_set_lambda(g, -1.0) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_gpc_set_lambda(g, qnan()) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_gpc_set_model(g, a, 1, b, 2) == FHGPC_STATUS_OK);
  fhgpc_gpc_free(g);
  fhgpc_gpc_free(nullptr);
}

// The piecewise-linear map through (c_s, d_s): the forward model the
// identifier and the inverse are tested on, so that both can be exact.
double pwl(double u) {
  const double c[5] = {0.0, 0.25, 0.5, 0.75, 1.0}, d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  if (u <= 0) return 0;
  if (u >= 1) return 1;
  int i = std::min(3, int(u / 0.25));
  return d[i] + (d[i + 1] - d[i]) * (u - c[i]) / 0.25;
}

void identifier() {
  const double cores[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
  FhgpcIdentifier *id = reinterpret_cast<FhgpcIdentifier *>(uintptr_t(0x10));
  CHECK(fhgpc_identifier_new(1, 1, 1, cores, 5, 1.0, 1e6, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_identifier_new(1, 1, 1, nullptr, 5, 1.0, 1e6, &id) == FHGPC_STATUS_NULL_POINTER && !id);
  struct Bad {
    uint32_t na, nb, nd;
    size_t n;
    double forgetting, p0;
  };
  const Bad bad[] = {{0, 1, 1, 5, 1.0, 1e6},  {9, 1, 1, 5, 1.0, 1e6},    {1, 0, 1, 5, 1.0, 1e6},
                     {1, 1, 256, 5, 1.0, 1e6}, {1, 1, 1, 1, 1.0, 1e6},    {1, 1, 1, 65, 1.0, 1e6},
                     {1, 1, 1, 5, 0.89, 1e6},  {1, 1, 1, 5, qnan(), 1e6}, {1, 1, 1, 5, 1.0, 0.0},
                     {1, 1, 1, 5, 1.0, subnormal()}, {1, 1, 1, 5, 1.0, inf()}};
  std::vector<double> many_cores(65);
  for (size_t i = 0; i < many_cores.size(); ++i) many_cores[i] = double(i);
  for (const Bad &x : bad) {
    id = reinterpret_cast<FhgpcIdentifier *>(uintptr_t(0x10));
    const double *c = x.n > 5 ? many_cores.data() : cores;
    CHECK(fhgpc_identifier_new(x.na, x.nb, x.nd, c, x.n, x.forgetting, x.p0, &id) ==
          FHGPC_STATUS_INVALID_CONFIG);
    CHECK(id == nullptr);
  }
  const double bad_cores[5] = {0.0, 0.25, 0.25, 0.75, 1.0};
  CHECK(fhgpc_identifier_new(1, 1, 1, bad_cores, 5, 1.0, 1e6, &id) == FHGPC_STATUS_INVALID_CONFIG);
  CHECK(fhgpc_identifier_new(1, 1, 1, cores, 5, 1.0, 1e6, &id) == FHGPC_STATUS_OK && id);

  // Identify y(k) = 0.8 y(k-1) + 0.2 f(u(k-2)) with f the map through
  // (c_s, d_s), noise-free, from a pseudo-random input: exact recovery.
  double y = 0, u1 = 0;
  uint32_t seed = 12345;
  for (int k = 0; k < 400; ++k) {
    // u1 = u(k-1): the input applied during the last sample.
    CHECK(fhgpc_identifier_update(id, u1, y) == FHGPC_STATUS_OK);
    seed = seed * 1103515245u + 12345u;
    const double u = double((seed >> 8) & 0xFFFF) / 65535.0;
    y = 0.8 * y + 0.2 * pwl(u1);  // y(k+1), from u(k-1): nd = 1
    u1 = u;
  }
  double a[1], b[1], d[5];
  CHECK(fhgpc_identifier_model(id, a, 1, b, 1, d, 5) == FHGPC_STATUS_OK);
  CHECK_NEAR(a[0], 0.8, 1e-6);
  CHECK_NEAR(b[0], 0.2, 1e-6);
  const double d_true[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  for (int s = 0; s < 5; ++s) CHECK_NEAR(d[s], d_true[s], 1e-5);
  double y_next = 0;
  // y_hat(k+1) after the last update is the plant's y(k+1), already in y.
  CHECK(fhgpc_identifier_predict(id, u1, &y_next) == FHGPC_STATUS_OK);
  CHECK_NEAR(y_next, y, 1e-6);

  // Misuse: nothing changes.
  CHECK(fhgpc_identifier_update(nullptr, 0.5, 0.5) == FHGPC_STATUS_NULL_POINTER);
  for (double v : special_values()) {
    if (admissible(v)) continue;
    CHECK(fhgpc_identifier_update(id, v, 0.5) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(fhgpc_identifier_update(id, 0.5, v) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(fhgpc_identifier_predict(id, v, &y_next) == FHGPC_STATUS_INVALID_INPUT);
  }
  double a2[1], b2[1], d2[5];
  CHECK(fhgpc_identifier_model(id, a2, 1, b2, 1, d2, 5) == FHGPC_STATUS_OK);
  CHECK(a2[0] == a[0] && b2[0] == b[0] && std::memcmp(d, d2, sizeof d) == 0);
  CHECK(fhgpc_identifier_model(id, a2, 0, b2, 1, d2, 5) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(fhgpc_identifier_model(id, a2, 1, b2, 1, d2, 4) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  CHECK(fhgpc_identifier_model(id, nullptr, 1, b2, 1, d2, 5) == FHGPC_STATUS_NULL_POINTER);
  double theta[6] = {0};
  CHECK(fhgpc_identifier_theta(id, theta, 5) == FHGPC_STATUS_BUFFER_TOO_SMALL && theta[0] == 0);
  CHECK(fhgpc_identifier_theta(id, theta, 6) == FHGPC_STATUS_OK);
  CHECK_NEAR(theta[0], 0.8, 1e-6);  // theta = (a, b d_1 .. b d_5)
  for (int s = 0; s < 5; ++s) CHECK_NEAR(theta[1 + s], 0.2 * d_true[s], 1e-6);
  CHECK(fhgpc_identifier_predict(id, 0.5, nullptr) == FHGPC_STATUS_NULL_POINTER);
  fhgpc_identifier_free(id);
  fhgpc_identifier_free(nullptr);
}

void inverse() {
  const double cores[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  FhgpcInverse *inv = reinterpret_cast<FhgpcInverse *>(uintptr_t(0x10));
  CHECK(fhgpc_inverse_new(cores, d, 5, 0.7, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_inverse_new(cores, nullptr, 5, 0.7, &inv) == FHGPC_STATUS_NULL_POINTER && !inv);
  for (double xi : {-0.1, 2.0, qnan(), inf()}) {
    inv = reinterpret_cast<FhgpcInverse *>(uintptr_t(0x10));
    CHECK(fhgpc_inverse_new(cores, d, 5, xi, &inv) == FHGPC_STATUS_INVALID_CONFIG && !inv);
  }
  for (size_t n : {size_t(0), size_t(1), size_t(65)}) {
    inv = reinterpret_cast<FhgpcInverse *>(uintptr_t(0x10));
    CHECK(fhgpc_inverse_new(cores, d, n, 0.7, &inv) == FHGPC_STATUS_INVALID_CONFIG && !inv);
  }
  const double d_bad[5] = {0.0, 0.1, snan(), 0.6, 1.0};
  CHECK(fhgpc_inverse_new(cores, d_bad, 5, 0.7, &inv) == FHGPC_STATUS_INVALID_CONFIG);
  CHECK(last_error().find("consequents[2]") != std::string::npos);
  CHECK(fhgpc_inverse_new(cores, d, 5, 0.7, &inv) == FHGPC_STATUS_OK && inv);

  // Starts at the exact inverse: f(u(v)) = v on the reachable range.
  for (int i = 0; i <= 20; ++i) {
    const double v = i / 20.0;
    double u = -1, ue = -1;
    uint32_t clipped = 9;
    CHECK(fhgpc_inverse_invert(inv, v, &u, &clipped) == FHGPC_STATUS_OK && clipped == 0);
    CHECK(fhgpc_inverse_invert_exact(inv, v, &ue, nullptr) == FHGPC_STATUS_OK);
    CHECK_NEAR(pwl(u), v, 1e-12);
    CHECK_NEAR(u, ue, 1e-12);
  }
  double u = -1;
  uint32_t clipped = 0;
  CHECK(fhgpc_inverse_invert(inv, 2.0, &u, &clipped) == FHGPC_STATUS_OK && u == 1.0 && clipped == 1);

  // Misuse.
  u = -1;
  CHECK(fhgpc_inverse_invert(nullptr, 0.5, &u, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_inverse_invert(inv, 0.5, nullptr, nullptr) == FHGPC_STATUS_NULL_POINTER);
  for (double v : special_values()) {
    if (admissible(v)) continue;
    CHECK(fhgpc_inverse_invert(inv, v, &u, nullptr) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(fhgpc_inverse_invert_exact(inv, v, &u, nullptr) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(fhgpc_inverse_adapt(inv, v, 0.5, 0.3) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(fhgpc_inverse_adapt(inv, 0.3, v, 0.3) == FHGPC_STATUS_INVALID_INPUT);
    CHECK(fhgpc_inverse_adapt(inv, 0.3, 0.5, v) == FHGPC_STATUS_INVALID_INPUT);
  }
  CHECK(u == -1);
  CHECK(fhgpc_inverse_adapt(inv, 0.3, 1.5, 0.3) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_inverse_adapt(inv, 0.3, -0.1, 0.3) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_inverse_set_forward(inv, d, 4) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_inverse_set_forward(inv, d_bad, 5) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_inverse_set_forward(inv, nullptr, 5) == FHGPC_STATUS_NULL_POINTER);
  double theta[5], z = 9;
  CHECK(fhgpc_inverse_state(inv, theta, 4, &z) == FHGPC_STATUS_BUFFER_TOO_SMALL && z == 9);
  CHECK(fhgpc_inverse_state(inv, theta, 5, &z) == FHGPC_STATUS_OK);
  for (int s = 0; s < 5; ++s) CHECK(theta[s] == cores[s]);  // exact start, untouched
  CHECK(z == 0.0);

  // The feedback correction: a plant whose real map is 0.8 f(u) leaves an
  // error the correction integrates; with xi = 0.7 it removes it at a fixed
  // demand.
  const double v = 0.4;
  for (int k = 0; k < 200; ++k) {
    double uk = 0;
    CHECK(fhgpc_inverse_invert(inv, v, &uk, nullptr) == FHGPC_STATUS_OK);
    CHECK(fhgpc_inverse_adapt(inv, v, uk, 0.8 * pwl(uk)) == FHGPC_STATUS_OK);
    u = uk;
  }
  CHECK_NEAR(0.8 * pwl(u), v, 1e-6);
  fhgpc_inverse_free(inv);
  fhgpc_inverse_free(nullptr);
}

}  // namespace

int main() {
  defaults();
  fuzzy();
  qp();
  miqp();
  gpc();
  identifier();
  inverse();
  controller_construction();
  controller_per_sample();
  controller_statuses_have_messages();
  controller_save_load();
  return finish("test_misuse");
}
