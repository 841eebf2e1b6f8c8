// Adaptive Gauss–Legendre quadrature for the smooth one-dimensional integrals of the cosmology
// module (age, growth factor, σ(R)). Private to src/cosmology.
#pragma once

#include <cmath>

#include "strata/core/quadrature.hpp"

namespace strata::cosmology::detail {

// The 10-point Gauss–Legendre rule of the core, applied on [a, b].
struct GaussLegendre10 {
  GaussLegendre rule{10};
  static const GaussLegendre10& get() {
    static const GaussLegendre10 instance;
    return instance;
  }
  template <class F>
  double operator()(const F& f, double a, double b) const {
    const double c = 0.5 * (a + b), h = b - a;
    double s = 0;
    for (int i = 0; i < rule.size(); ++i) s += rule.weight(i) * f(c + h * rule.node(i));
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
