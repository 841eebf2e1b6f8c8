// Adaptive Gauss–Legendre quadrature for the smooth one-dimensional integrals of the cosmology
// module (age, growth factor, σ(R)). Private to src/cosmology.
#pragma once

#include <array>
#include <cmath>

namespace strata::cosmology::detail {

// The 10-point Gauss–Legendre rule on [−1, 1], nodes found by Newton's method on P_10.
struct GaussLegendre10 {
  static constexpr int n = 10;
  std::array<double, n> x{}, w{};
  GaussLegendre10() {
    const double pi = std::acos(-1.0);
    for (int i = 0; i < n; ++i) {
      double z = std::cos(pi * (i + 0.75) / (n + 0.5)), dp = 0;
      for (int iter = 0; iter < 100; ++iter) {
        double p0 = 1, p1 = z;  // P_0, P_1; recurrence up to P_n
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (z * p1 - p0) / (z * z - 1);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = z;
      w[i] = 2 / ((1 - z * z) * dp * dp);
    }
  }
  static const GaussLegendre10& get() {
    static const GaussLegendre10 rule;
    return rule;
  }
  template <class F>
  double operator()(const F& f, double a, double b) const {
    const double c = 0.5 * (a + b), h = 0.5 * (b - a);
    double s = 0;
    for (int i = 0; i < n; ++i) s += w[i] * f(c + h * x[i]);
    return h * s;
  }
};

template <class F>
double adaptive(const F& f, double a, double b, double whole, double abs_tol, int depth) {
  const auto& rule = GaussLegendre10::get();
  const double m = 0.5 * (a + b);
  const double left = rule(f, a, m), right = rule(f, m, b);
  const double halves = left + right;
  // Stop at the tolerance or at round-off (a tolerance halved below the rounding of the sum
  // could never be met).
  const double err = std::abs(halves - whole);
  if (err <= abs_tol || err <= 1e-15 * std::abs(halves) || depth >= 30) return halves;
  return adaptive(f, a, m, left, 0.5 * abs_tol, depth + 1) + adaptive(f, m, b, right, 0.5 * abs_tol, depth + 1);
}

// ∫_a^b f with relative accuracy rel_tol (of the whole integral), starting from `panels` equal
// panels; each panel is bisected until the 10-point rule on its halves agrees with the rule on
// the whole panel.
template <class F>
double integrate(const F& f, double a, double b, double rel_tol = 1e-13, int panels = 1) {
  if (a == b) return 0;
  const auto& rule = GaussLegendre10::get();
  const double h = (b - a) / panels;
  double estimate = 0;
  for (int p = 0; p < panels; ++p) estimate += std::abs(rule(f, a + p * h, a + (p + 1) * h));
  const double tol = rel_tol * estimate / panels + 1e-300;
  double sum = 0;
  for (int p = 0; p < panels; ++p) {
    const double lo = a + p * h, hi = p + 1 == panels ? b : a + (p + 1) * h;
    sum += adaptive(f, lo, hi, rule(f, lo, hi), tol, 0);
  }
  return sum;
}

}  // namespace strata::cosmology::detail
