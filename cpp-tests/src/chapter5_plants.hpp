// The chapter 5 plants of the seed (scenarios/chapter5.toml), written again in
// C++ from the scenario text alone, so the harness does not share a line of
// code with the Rust simulator it checks against.
//
//   u_a(k) = actuator(u(k))                 saturation, optional rate limit, backlash
//   v(k)   = f(u_a(k))
//   x(k+1) = a x(k) + (1 - a) v(k - delay)   a = exp(-Ts / tau)
//   y(k)   = x(k) + noise(k)
//
// with x(0) = 0 and u(k) = u_init for k < 0. A controller sees y(k) and r(k)
// and returns u(k), held over [k, k+1).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace chapter5 {

enum class Nonlinearity { LogA, ExpB, SquareC, Cubic };

// The static nonlinearities of chapter 5; u is the actuator output.
inline double f(Nonlinearity n, double u) {
  switch (n) {
    case Nonlinearity::LogA: return std::log(30.0 * u + 1.0) / 3.43;
    case Nonlinearity::ExpB: return u * std::exp(0.9 * u);
    case Nonlinearity::SquareC: return u * u + 0.5 * u;
    case Nonlinearity::Cubic: return u * u * u + 0.5 * u;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// A parameter change of the `varying` scenario: from time `at` on, the plant
// runs with the given tau and/or nonlinearity.
struct Change {
  double at;
  double tau;                // NaN: unchanged
  bool changes_nonlinearity;
  Nonlinearity nonlinearity;
};

struct Pulse {
  double low = 0.1, high = 0.7, half_period = 600.0;
  // Starts at `low`; each level is held for `half_period` seconds.
  double at(double t) const {
    const auto half = static_cast<long long>(std::floor(t / half_period));
    return (half % 2 == 0) ? low : high;
  }
};

struct Scenario {
  std::string name;
  Nonlinearity nonlinearity;
  double tau;
  double duration;
  double sample_time = 1.0;
  unsigned delay = 10;
  double u_min = 0.0, u_max = 1.0, u_init = 0.0;
  double du_max = std::numeric_limits<double>::infinity();
  double backlash = 0.0;
  double noise_std = 0.0;
  std::uint64_t noise_seed = 0x5eed;
  unsigned n_sets = 6;
  double dv_max = 0.1;
  unsigned na = 1, nb = 2;
  double lambda;
  unsigned hc, hp;
  double xi;
  Pulse reference;
  std::vector<Change> changes;

  std::size_t samples() const {
    return static_cast<std::size_t>(std::llround(duration / sample_time));
  }
  // Plant parameters in force at sample k (time k * Ts): they govern v(k)
  // and the step x(k) -> x(k+1).
  double tau_at(std::size_t k) const {
    double t = tau;
    for (const Change &c : changes)
      if (k * sample_time >= c.at && !std::isnan(c.tau)) t = c.tau;
    return t;
  }
  double pole_at(std::size_t k) const { return std::exp(-sample_time / tau_at(k)); }
  Nonlinearity nonlinearity_at(std::size_t k) const {
    Nonlinearity n = nonlinearity;
    for (const Change &c : changes)
      if (k * sample_time >= c.at && c.changes_nonlinearity) n = c.nonlinearity;
    return n;
  }
};

// The scenarios of chapter5.toml, values copied from it.
inline Scenario scenario(const std::string &name) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Scenario s;
  s.name = name;
  if (name == "system_a" || name == "system_a_backlash") {
    s.nonlinearity = Nonlinearity::LogA;
    s.tau = 120.0;
    s.duration = 8000.0;
    s.lambda = 0.4, s.hc = 2, s.hp = 15, s.xi = 0.6;
    if (name == "system_a_backlash") s.backlash = 0.04;
  } else if (name == "system_b") {
    s.nonlinearity = Nonlinearity::ExpB;
    s.tau = 50.0;
    s.duration = 6000.0;
    s.lambda = 0.1, s.hc = 1, s.hp = 5, s.xi = 0.7;
  } else if (name == "system_c" || name == "system_c_noise") {
    s.nonlinearity = Nonlinearity::SquareC;
    s.tau = 60.0;
    s.duration = 6000.0;
    s.lambda = 0.1, s.hc = 1, s.hp = 2, s.xi = 0.7;
    if (name == "system_c_noise") s.noise_std = 0.005;
  } else if (name == "varying") {
    s.nonlinearity = Nonlinearity::ExpB;
    s.tau = 120.0;
    s.duration = 21000.0;
    s.lambda = 0.1, s.hc = 1, s.hp = 5, s.xi = 0.7;
    s.changes = {{5535.0, 60.0, false, Nonlinearity::ExpB},
                 {10640.0, 20.0, false, Nonlinearity::ExpB},
                 {16040.0, nan, true, Nonlinearity::Cubic}};
  } else {
    throw std::invalid_argument("unknown chapter 5 scenario: " + name);
  }
  return s;
}

// Saturation, then the optional rate limit, then backlash, then saturation
// again (the backlash model at the end of chapter5.toml):
//   u_a(k) = u(k) - w/2   if u(k) - w/2 > u_a(k-1)
//   u_a(k) = u(k) + w/2   if u(k) + w/2 < u_a(k-1)
//   u_a(k) = u_a(k-1)     otherwise,            u_a(-1) = u_init
class Actuator {
 public:
  Actuator(double u_min, double u_max, double du_max, double width, double u_init)
      : u_min_(u_min), u_max_(u_max), du_max_(du_max), w_(width), u_prev_(u_init),
        u_a_(u_init) {}
  double apply(double u) {
    double c = std::clamp(u, u_min_, u_max_);
    if (std::isfinite(du_max_)) c = std::clamp(c, u_prev_ - du_max_, u_prev_ + du_max_);
    u_prev_ = c;
    double out = u_a_;
    if (c - 0.5 * w_ > u_a_)
      out = c - 0.5 * w_;
    else if (c + 0.5 * w_ < u_a_)
      out = c + 0.5 * w_;
    u_a_ = std::clamp(out, u_min_, u_max_);
    return u_a_;
  }
  double output() const { return u_a_; }

 private:
  double u_min_, u_max_, du_max_, w_;
  double u_prev_, u_a_;
};

// Seeded Gaussian noise (splitmix64 + Box-Muller), so a run is reproducible
// on every standard library.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : state_(seed) {}
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = 0.0;
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double two_pi = 6.283185307179586;
    spare_ = r * std::sin(two_pi * u2);
    has_spare_ = true;
    return r * std::cos(two_pi * u2);
  }

 private:
  double uniform() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  std::uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

class Plant {
 public:
  explicit Plant(const Scenario &s)
      : s_(s), actuator_(s.u_min, s.u_max, s.du_max, s.backlash, s.u_init),
        line_(s.delay, f(s.nonlinearity_at(0), s.u_init)), noise_(s.noise_seed) {
    draw_noise();
  }
  std::size_t k() const { return k_; }
  // y(k) as measured.
  double y() const { return x_ + noise_k_; }
  double state() const { return x_; }
  // Applies u(k) over one sample: k -> k+1. Returns v(k).
  double step(double u) {
    const double u_a = actuator_.apply(u);
    const double v = f(s_.nonlinearity_at(k_), u_a);
    double delayed = v;
    if (!line_.empty()) {
      const std::size_t slot = k_ % line_.size();
      delayed = line_[slot];  // v(k - delay)
      line_[slot] = v;
    }
    const double a = s_.pole_at(k_);
    x_ = a * x_ + (1.0 - a) * delayed;
    ++k_;
    draw_noise();
    return v;
  }
  double actuator_output() const { return actuator_.output(); }

 private:
  void draw_noise() { noise_k_ = s_.noise_std > 0.0 ? s_.noise_std * noise_.normal() : 0.0; }
  Scenario s_;
  Actuator actuator_;
  std::vector<double> line_;
  Noise noise_;
  std::size_t k_ = 0;
  double x_ = 0.0;
  double noise_k_ = 0.0;
};

// The metrics of chapter5.toml over k = 0 .. N-1, e = r - y.
struct Metrics {
  double iae = 0.0;
  double iae_late = 0.0;    // second half of the run
  double max_abs_dv = 0.0;  // max |v(k) - v(k-1)| of the virtual control action
  double u_violation = 0.0; // max amount by which u left [u_min, u_max]
};

class MetricsRecorder {
 public:
  MetricsRecorder(const Scenario &s, double v_initial)
      : ts_(s.sample_time), late_from_(s.samples() / 2), u_min_(s.u_min), u_max_(s.u_max),
        v_prev_(v_initial) {}
  void record(std::size_t k, double r, double y, double u, double v) {
    const double e = std::fabs(r - y) * ts_;
    m_.iae += e;
    if (k >= late_from_) m_.iae_late += e;
    m_.max_abs_dv = std::max(m_.max_abs_dv, std::fabs(v - v_prev_));
    v_prev_ = v;
    m_.u_violation = std::max({m_.u_violation, u_min_ - u, u - u_max_});
  }
  const Metrics &metrics() const { return m_; }

 private:
  double ts_;
  std::size_t late_from_;
  double u_min_, u_max_;
  double v_prev_;
  Metrics m_;
};

// Runs a controller in closed loop over the whole scenario. `control(k, r, y)`
// returns u(k); `virtual_v()` the controller's v(k) after that call. NaN or a
// thrown exception from the controller ends the run.
template <class Controller>
Metrics run(const Scenario &s, Controller &c, double v_initial) {
  Plant plant(s);
  MetricsRecorder rec(s, v_initial);
  const std::size_t n = s.samples();
  for (std::size_t k = 0; k < n; ++k) {
    const double r = s.reference.at(k * s.sample_time);
    const double y = plant.y();
    const double u = c.control(k, r, y);
    rec.record(k, r, y, u, c.virtual_v());
    plant.step(u);
  }
  return rec.metrics();
}

}  // namespace chapter5
