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

// Solves a small QP and MIQP once with every special value in every array
// slot (each call is either rejected at the boundary or solved); used by the
// floating-point-trap and no-allocation tests. `specials` is allocated by the
// caller, so this allocates nothing itself.
inline void qp_special_sweep(FhgpcQp *q, FhgpcMiqp *mi, const std::vector<double> &specials) {
  for (double v : specials) {
    for (int slot = 0; slot < 7; ++slot) {
      double h[4] = {2, 0, 0, 2}, f[2] = {-2, -5}, a[2] = {1, 1}, b[1] = {1};
      double lb[2] = {0, 0}, ub[2] = {1e3, 1e3}, inc[2] = {1, 0};
      double *where[] = {&h[0], &f[1], &a[0], &b[0], &lb[1], &ub[0], &inc[0]};
      *where[slot] = v;
      FhgpcQpProblem p;
      std::memset(&p, 0, sizeof p);
      p.struct_size = sizeof p;
      p.n = 2;
      p.m = 1;
      p.h = h;
      p.f = f;
      p.a = a;
      p.b = b;
      p.lb = lb;
      p.ub = ub;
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

}  // namespace fhgpc_test
