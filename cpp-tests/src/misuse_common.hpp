// Helpers shared by the contract tests: byte-level snapshots (to prove that
// "nothing was written"), the special floating-point values, a small valid
// configuration and QP, and the sweeps that feed every special value through
// every per-sample function (run under floating-point traps by test_fenv and
// under a heap-call count by test_no_alloc).
#pragma once
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "check.hpp"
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

// Whether x is a number within the accepted ±1e12 (NaN excluded by its bits
// before any comparison, so this is safe under traps too).
inline bool admissible(double x) { return !is_nan_bits(x) && x >= -1e12 && x <= 1e12; }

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

// min (x0-1)^2 + (x1-2.5)^2  s.t.  x0 + x1 <= 1, x >= 0: x = (0, 1).
struct SmallQp {
  double h[4] = {2, 0, 0, 2};
  double f[2] = {-2, -5};
  double a[2] = {1, 1};
  double b[1] = {1};
  double lb[2] = {0, 0};
  double ub[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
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

// One step_ex call's input and output, defaults first (the contract's
// struct_size protocol), as every closed-loop test builds them.
inline FhgpcStepInput step_input(double r, double y, uint32_t quality, uint32_t mode,
                                 double u_applied) {
  FhgpcStepInput in;
  in.struct_size = sizeof in;
  fhgpc_step_input_default(&in);
  in.setpoint = r;
  in.y = y;
  in.y_quality = quality;
  in.mode = mode;
  in.u_applied = u_applied;
  return in;
}

inline FhgpcStepOutput step_ex(FhgpcController *c, const FhgpcStepInput &in,
                               FhgpcStatus *status) {
  FhgpcStepOutput out;
  out.struct_size = sizeof out;
  fhgpc_step_output_default(&out);
  *status = fhgpc_controller_step_ex(c, &in, &out);
  return out;
}

// Every per-sample fuzzy call with every special value; allocates nothing
// itself (specials from the caller).
inline void fuzzy_special_sweep(FhgpcFuzzy *f, const std::vector<double> &specials) {
  const double d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  double x, mu[5], short_buf[2];
  for (double u : specials) {
    const FhgpcStatus expect = is_nan_bits(u) ? FHGPC_STATUS_INVALID_INPUT : FHGPC_STATUS_OK;
    CHECK(fhgpc_fuzzy_eval(f, u, &x) == expect);
    CHECK(fhgpc_fuzzy_slope(f, u, &x) == expect);
    CHECK(fhgpc_fuzzy_memberships(f, u, mu, 5) == expect);
    CHECK(fhgpc_fuzzy_memberships(f, u, short_buf, 2) ==
          (is_nan_bits(u) ? FHGPC_STATUS_INVALID_INPUT : FHGPC_STATUS_BUFFER_TOO_SMALL));
    const double d2[5] = {0.0, 0.1, u, 0.6, 1.0};
    CHECK(fhgpc_fuzzy_set_consequents(f, d2, 5) ==
          (admissible(u) ? FHGPC_STATUS_OK : FHGPC_STATUS_INVALID_INPUT));
  }
  CHECK(fhgpc_fuzzy_set_consequents(f, d, 4) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(fhgpc_fuzzy_set_consequents(f, d, 5) == FHGPC_STATUS_OK);
  CHECK(fhgpc_fuzzy_eval(nullptr, 0.5, &x) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_fuzzy_eval(f, 0.5, nullptr) == FHGPC_STATUS_NULL_POINTER);
  size_t sets;
  CHECK(fhgpc_fuzzy_n_sets(f, &sets) == FHGPC_STATUS_OK);
  CHECK(fhgpc_fuzzy_consequents(f, mu, 5) == FHGPC_STATUS_OK);
  CHECK(fhgpc_fuzzy_consequents(f, short_buf, 2) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  char msg[64];
  (void)fhgpc_last_error_message(msg, sizeof msg);
}

// Solves SmallQp as a QP and an MIQP once with every special value in every
// array slot (each call is either rejected at the boundary or solved);
// allocates nothing itself.
inline void qp_special_sweep(FhgpcQp *q, FhgpcMiqp *mi, const std::vector<double> &specials) {
  for (double v : specials) {
    for (int slot = 0; slot < 7; ++slot) {
      SmallQp e;
      double inc[2] = {1, 0};
      double *where[] = {&e.h[0], &e.f[1], &e.a[0], &e.b[0], &e.lb[1], &e.ub[0], &inc[0]};
      *where[slot] = v;
      const FhgpcQpProblem p = e.view();
      double x[2], y[5];
      uint32_t count;
      (void)fhgpc_qp_solve(q, &p, x, 2, &count);
      (void)fhgpc_qp_multipliers(q, y, 5);
      (void)fhgpc_qp_certificate(q, y, 5);
      const size_t bin[1] = {1};
      (void)fhgpc_miqp_solve(mi, &p, bin, 1, inc, x, 2, &count);
    }
  }
}

// A Hammerstein test plant matching small_config's structure:
// y(k) = 0.8 y(k-1) + 0.2 g(u(k-2)), g(u) = u (0.5 + u) / 1.5 on [0, 1].
struct Plant {
  double y = 0.0;
  double u1 = 0.0, u2 = 0.0;  // u(k-1), u(k-2)
  static double g(double u) { return u * (0.5 + u) / 1.5; }
  // Applies u(k) and returns y(k+1).
  double step(double u) {
    y = 0.8 * y + 0.2 * g(u2);
    u2 = u1;
    u1 = u;
    return y;
  }
};

// A set point schedule that excites the loop: steps between 0.2 and 0.6.
inline double setpoint_at(int k) { return (k / 40) % 2 == 0 ? 0.2 : 0.6; }

// Every per-sample controller call with every special value, in every mode
// and quality (unknown ones included) and with a wrong struct size, between
// stretches of the closed loop on `plant` from sample `k`, and a manual
// period back to AUTO; allocates nothing itself. A measurement or set point
// that is a number within ±1e12 is accepted, any other value rejected.
inline void controller_special_sweep(FhgpcController *c, Plant &plant, int &k,
                                     const std::vector<double> &specials) {
  double u = 0;
  for (int j = 0; j < 40; ++j, ++k) {
    CHECK(fhgpc_controller_step(c, setpoint_at(k), plant.y, &u) == FHGPC_STATUS_OK);
    plant.step(u);
  }
  const uint32_t modes[] = {FHGPC_MODE_AUTO, FHGPC_MODE_MANUAL, FHGPC_MODE_TRACK, 7u};
  const uint32_t qualities[] = {FHGPC_QUALITY_GOOD, FHGPC_QUALITY_UNCERTAIN, FHGPC_QUALITY_BAD, 9u};
  for (double v : specials) {
    const FhgpcStatus expect = admissible(v) ? FHGPC_STATUS_OK : FHGPC_STATUS_INVALID_INPUT;
    CHECK(fhgpc_controller_step(c, setpoint_at(k), v, &u) == expect);
    CHECK(fhgpc_controller_step(c, v, plant.y, &u) == expect);
    (void)fhgpc_controller_set_applied_input(c, v);
    for (uint32_t mode : modes) {
      for (uint32_t q : qualities) {
        FhgpcStepInput in;
        in.struct_size = sizeof in;
        (void)fhgpc_step_input_default(&in);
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
        out.struct_size = 3;
        CHECK(fhgpc_controller_step_ex(c, &in, &out) == FHGPC_STATUS_INVALID_INPUT);
      }
    }
    FhgpcDiagnostics d;
    d.struct_size = sizeof d;
    CHECK(fhgpc_controller_diagnostics(c, &d) == FHGPC_STATUS_OK);
    d.struct_size = 1;
    CHECK(fhgpc_controller_diagnostics(c, &d) == FHGPC_STATUS_INVALID_INPUT);
    double a[8], b[8], dd[64];
    CHECK(fhgpc_controller_model(c, a, 8, b, 8, dd, 64) == FHGPC_STATUS_OK);
    CHECK(fhgpc_controller_model(c, a, 0, b, 8, dd, 64) == FHGPC_STATUS_BUFFER_TOO_SMALL);
  }
  // Back to AUTO and the loop, through a manual period.
  for (int j = 0; j < 20; ++j, ++k) {
    FhgpcStepInput in;
    in.struct_size = sizeof in;
    (void)fhgpc_step_input_default(&in);
    in.mode = j < 10 ? FHGPC_MODE_MANUAL : FHGPC_MODE_AUTO;
    in.u_applied = j < 10 ? 0.7 : qnan();
    in.setpoint = setpoint_at(k);
    in.y = plant.y;
    FhgpcStepOutput out;
    out.struct_size = sizeof out;
    (void)fhgpc_controller_step_ex(c, &in, &out);
    plant.step(out.u);
  }
  CHECK(fhgpc_controller_step(nullptr, 0.5, 0.5, &u) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_controller_step(c, 0.5, 0.5, nullptr) == FHGPC_STATUS_NULL_POINTER);
  char msg[128];
  (void)fhgpc_last_error_message(msg, sizeof msg);
}

// The controller's diagnostics of its last sample.
inline FhgpcDiagnostics diagnostics_of(const FhgpcController *c) {
  FhgpcDiagnostics d;
  d.struct_size = sizeof d;
  CHECK(fhgpc_controller_diagnostics(c, &d) == FHGPC_STATUS_OK);
  return d;
}

// The model of a controller (a[na], b[nb], d[n_sets]) as one vector.
inline std::vector<double> model_of(const FhgpcController *c, const FhgpcConfig &cfg) {
  std::vector<double> m(cfg.na + cfg.nb + cfg.n_sets);
  fhgpc_controller_model(c, m.data(), cfg.na, m.data() + cfg.na, cfg.nb,
                         m.data() + cfg.na + cfg.nb, cfg.n_sets);
  return m;
}

// Every per-sample GPC call with every special value in every argument
// slot; allocates nothing itself (specials from the caller). The handle has
// na = 1, nb = 2, nd = 1 (dv_p: 2 values, y_p: 2 values).
inline void gpc_special_sweep(FhgpcGpc *g, const std::vector<double> &specials) {
  for (double v : specials) {
    for (int slot = 0; slot < 6; ++slot) {
      double dv[2] = {0.01, 0.0}, y[2] = {0.3, 0.29}, w[1] = {0.5}, v_prev = 0.2;
      double a[1] = {0.8}, b[2] = {0.15, 0.05};
      double *where[] = {&dv[0], &y[1], &w[0], &v_prev, &a[0], &b[1]};
      *where[slot] = v;
      double out = 0, plan[4], f[16];
      (void)fhgpc_gpc_move(g, dv, 2, y, 2, v_prev, w, 1, &out);
      (void)fhgpc_gpc_unconstrained_move(g, dv, 2, y, 2, w, 1, &out);
      (void)fhgpc_gpc_plan(g, plan, 4);
      (void)fhgpc_gpc_free_response(g, f, 16);
      if (slot >= 4) (void)fhgpc_gpc_set_model(g, a, 1, b, 2);
    }
    FhgpcGpcLimits l;
    l.struct_size = sizeof l;
    (void)fhgpc_gpc_limits_default(&l);
    l.v_min = -0.5;
    l.v_max = 1.0;
    l.dv_max = 0.1;
    l.y_max = 0.45;
    double *lw[] = {&l.v_min, &l.v_max, &l.dv_max, &l.y_min, &l.y_max};
    for (double *p : lw) {
      FhgpcGpcLimits m = l;
      *(&m.v_min + (p - &l.v_min)) = v;
      (void)fhgpc_gpc_set_limits(g, &m);
      double dv[2] = {0.01, 0.0}, y[2] = {0.3, 0.29}, w[1] = {0.5}, out;
      (void)fhgpc_gpc_move(g, dv, 2, y, 2, 0.2, w, 1, &out);
    }
    (void)fhgpc_gpc_set_limits(g, &l);
  }
}

// Every per-sample identifier and inverse call with every special value in
// every argument slot; allocates nothing itself.
inline void identifier_special_sweep(FhgpcIdentifier *id, const std::vector<double> &specials) {
  for (double v : specials) {
    double y = 0, a[1], b[1], d[5], theta[6];
    (void)fhgpc_identifier_update(id, v, 0.3);
    (void)fhgpc_identifier_update(id, 0.4, v);
    (void)fhgpc_identifier_update(id, 0.4, 0.3);
    (void)fhgpc_identifier_predict(id, v, &y);
    (void)fhgpc_identifier_model(id, a, 1, b, 1, d, 5);
    (void)fhgpc_identifier_theta(id, theta, 6);
    (void)fhgpc_identifier_theta(id, theta, 2);
  }
}

inline void inverse_special_sweep(FhgpcInverse *inv, const std::vector<double> &specials) {
  for (double v : specials) {
    double u = 0, theta[5], z;
    uint32_t clipped;
    (void)fhgpc_inverse_invert(inv, v, &u, &clipped);
    (void)fhgpc_inverse_invert_exact(inv, v, &u, &clipped);
    (void)fhgpc_inverse_adapt(inv, v, 0.5, 0.4);
    (void)fhgpc_inverse_adapt(inv, 0.4, v, 0.4);
    (void)fhgpc_inverse_adapt(inv, 0.4, 0.5, v);
    double d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
    d[2] = v;
    (void)fhgpc_inverse_set_forward(inv, d, 5);
    (void)fhgpc_inverse_state(inv, theta, 5, &z);
  }
  const double d0[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  (void)fhgpc_inverse_set_forward(inv, d0, 5);
}

// The configurations the sweeps run the controller in: plain, with backlash
// compensation (MIQP), and with output, move and rate limits, dead-time
// estimation, a reference filter and the inverse's feedback correction.
inline std::vector<std::pair<const char *, FhgpcConfig>> sweep_configs() {
  FhgpcConfig backlash = small_config();
  backlash.backlash = 0.05;
  FhgpcConfig limited = small_config();
  limited.y_min = 0.0;
  limited.y_max = 0.5;
  limited.dv_max = 0.05;
  limited.nd_max = 3;
  limited.ref_filter_pole = 0.7;
  limited.xi = 0.7;
  return {{"plain", small_config()}, {"backlash", backlash}, {"limits+dead-time estimation", limited}};
}

// Builds one handle of each kind (and a controller per sweep_configs()),
// calls measure(name, body) with body the handle's special-value sweep, and
// frees it. Everything body touches is allocated before, so body itself
// allocates nothing: test_fenv runs it under floating-point traps,
// test_no_alloc counts the heap calls it makes.
template <class Measure>
void sweep_every_handle(Measure measure) {
  const std::vector<double> specials = special_values();
  const double cores[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};

  FhgpcFuzzy *f = nullptr;
  CHECK(fhgpc_fuzzy_new(cores, d, 5, &f) == FHGPC_STATUS_OK);
  auto fuzzy = [&] { fuzzy_special_sweep(f, specials); };
  measure("fuzzy", fuzzy);
  fhgpc_fuzzy_free(f);

  FhgpcQp *q = nullptr;
  FhgpcMiqp *mi = nullptr;
  CHECK(fhgpc_qp_new(2, 1, 0, &q) == FHGPC_STATUS_OK);
  CHECK(fhgpc_miqp_new(2, 1, 0, 0, &mi) == FHGPC_STATUS_OK);
  auto qp = [&] { qp_special_sweep(q, mi, specials); };
  measure("QP/MIQP", qp);
  fhgpc_qp_free(q);
  fhgpc_miqp_free(mi);

  const double a[1] = {0.8}, b[2] = {0.15, 0.05};
  FhgpcGpc *g = nullptr;
  CHECK(fhgpc_gpc_new(a, 1, b, 2, 1, 10, 2, 0.1, &g) == FHGPC_STATUS_OK);
  auto gpc = [&] { gpc_special_sweep(g, specials); };
  measure("GPC", gpc);
  fhgpc_gpc_free(g);

  FhgpcIdentifier *id = nullptr;
  FhgpcInverse *inv = nullptr;
  CHECK(fhgpc_identifier_new(1, 1, 1, cores, 5, 0.99, 100, &id) == FHGPC_STATUS_OK);
  CHECK(fhgpc_inverse_new(cores, d, 5, 0.7, &inv) == FHGPC_STATUS_OK);
  auto blocks = [&] {
    identifier_special_sweep(id, specials);
    inverse_special_sweep(inv, specials);
  };
  measure("identifier/inverse", blocks);
  fhgpc_identifier_free(id);
  fhgpc_inverse_free(inv);

  for (const auto &named : sweep_configs()) {
    FhgpcController *c = nullptr;
    CHECK(fhgpc_controller_new(&named.second, &c) == FHGPC_STATUS_OK);
    Plant plant;
    int k = 0;
    auto controller = [&] { controller_special_sweep(c, plant, k, specials); };
    measure(named.first, controller);
    fhgpc_controller_free(c);
  }
}

}  // namespace fhgpc_test
