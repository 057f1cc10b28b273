// Forward simulation of the CARIMA model in the project's convention
// (ABI.md, "Ranges and semantics"), the reference the GPC prediction matrices
// are checked against:
//
//   A(q⁻¹) Δy(k) = B(q⁻¹) Δv(k − nd),  A = 1 − Σ aᵢ q⁻ⁱ,  B = Σ bⱼ q⁻ʲ, i.e.
//   Δy(t) = Σ_{i=1..na} aᵢ Δy(t−i) + Σ_{j=1..nb} bⱼ Δv(t−nd−j),  y(t) = y(t−1) + Δy(t),
//
// with the future moves Δv(k) … Δv(k+hc−1) (zero after) and the past vectors
// newest first: Δv_p = (Δv(k−1), Δv(k−2), …), y_p = (y(k), y(k−1), …, y(k−na)).
#pragma once
#include <Eigen/Dense>
#include <stdexcept>

namespace eigen_carima {

// y(k+1) … y(k+n2).
inline Eigen::VectorXd forecast(const Eigen::VectorXd &a, const Eigen::VectorXd &b, int nd,
                                const Eigen::VectorXd &dv_future, const Eigen::VectorXd &dv_past,
                                const Eigen::VectorXd &y_past, int n2) {
  const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
  if (y_past.size() < na + 1 || dv_past.size() < nd + nb - 1)
    throw std::invalid_argument("eigen_carima::forecast: past vectors too short");
  // Time t relative to k; y(t) for t <= 0 from y_p, Δv(t) for t < 0 from Δv_p.
  Eigen::VectorXd y(n2 + 1);  // y(k) … y(k+n2)
  y(0) = y_past(0);
  auto y_at = [&](int t) { return t <= 0 ? y_past(-t) : y(t); };
  auto dy_at = [&](int t) { return y_at(t) - y_at(t - 1); };
  auto dv_at = [&](int t) {
    if (t < 0) return dv_past(-t - 1);
    return t < dv_future.size() ? dv_future(t) : 0.0;
  };
  for (int t = 1; t <= n2; ++t) {
    double dy = 0.0;
    for (int i = 1; i <= na; ++i) dy += a(i - 1) * dy_at(t - i);
    for (int j = 1; j <= nb; ++j) dy += b(j - 1) * dv_at(t - nd - j);
    y(t) = y(t - 1) + dy;
  }
  return y.tail(n2);
}

}  // namespace eigen_carima
