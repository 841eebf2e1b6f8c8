#include "strata/cosmology/friedmann.hpp"

#include <cmath>
#include <string>

#include "cosmology/quadrature.hpp"
#include "strata/core/error.hpp"

namespace strata::cosmology {

namespace {
constexpr double kRelTol = 1e-14;
}

Cosmology::Cosmology(double omega_m, double omega_lambda, double omega_b, double h)
    : omega_m_(omega_m),
      omega_lambda_(omega_lambda),
      omega_b_(omega_b),
      omega_k_(1.0 - omega_m - omega_lambda),
      h_(h),
      d_early_today_(1.0) {
  if (!(omega_m > 0)) throw InputError("cosmology: omega_m must be > 0 (got " + std::to_string(omega_m) + ")");
  if (!(omega_b >= 0 && omega_b <= omega_m))
    throw InputError("cosmology: omega_b must be in [0, omega_m] (got " + std::to_string(omega_b) + ")");
  if (!(h > 0)) throw InputError("cosmology: h must be > 0 (got " + std::to_string(h) + ")");
  // E²(a) a³ = Ω_m + Ω_k a + Ω_Λ a³ is a cubic; sample it on (0, 1] for a sign change.
  for (int i = 1; i <= 1000; ++i)
    if (!(e2(i / 1000.0) > 0))
      throw InputError("cosmology: H(a)^2 <= 0 before a = 1 (no big bang / recollapsed universe)");
  d_early_today_ = growth_factor_early(1.0);
}

double Cosmology::e2(double a) const { return omega_m_ / (a * a * a) + omega_k_ / (a * a) + omega_lambda_; }

double Cosmology::E(double a) const { return std::sqrt(e2(a)); }

double Cosmology::adot(double a) const { return a * E(a); }

double Cosmology::omega_m_at(double a) const { return omega_m_ / (a * a * a * e2(a)); }

double Cosmology::omega_lambda_at(double a) const { return omega_lambda_ / e2(a); }

double Cosmology::age(double a) const {
  if (!(a > 0)) return 0;
  const double om = omega_m_, ok = omega_k_, ol = omega_lambda_;
  const auto f = [om, ok, ol](double u) {
    const double u2 = u * u;
    return u2 / std::sqrt(om + ok * u2 + ol * u2 * u2 * u2);
  };
  return 2.0 * detail::integrate(f, 0.0, std::sqrt(a), kRelTol, 4);
}

double Cosmology::scale_factor(double h0_t) const {
  if (!(h0_t > 0)) return 0;
  double lo = 0, hi = 1;
  while (age(hi) < h0_t) {
    lo = hi;
    hi *= 2;
    if (hi > 1e12 || !(e2(hi) > 0))
      throw RuntimeFailure("cosmology: no scale factor reaches H0 t = " + std::to_string(h0_t));
  }
  // Early-time (matter-dominated) guess a = (3 sqrt(Ω_m) H0 t / 2)^(2/3), kept inside the bracket.
  double a = std::pow(1.5 * std::sqrt(omega_m_) * h0_t, 2.0 / 3.0);
  if (!(a > lo && a < hi)) a = 0.5 * (lo + hi);
  for (int iter = 0; iter < 200; ++iter) {
    const double g = age(a) - h0_t;
    if (g == 0) return a;
    if (g < 0)
      lo = a;
    else
      hi = a;
    double next = a - g * adot(a);  // Newton: dt/da = 1/(a E)
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - a) <= 1e-15 * a) return next;
    a = next;
  }
  return a;
}

double Cosmology::growth_integral(double a) const {
  if (!(a > 0)) return 0;
  const double om = omega_m_, ok = omega_k_, ol = omega_lambda_;
  const auto f = [om, ok, ol](double u) {
    const double u2 = u * u;
    const double s = om + ok * u2 + ol * u2 * u2 * u2;
    return u2 * u2 / (s * std::sqrt(s));
  };
  return 2.0 * detail::integrate(f, 0.0, std::sqrt(a), kRelTol, 4);
}

double Cosmology::growth_factor_early(double a) const {
  if (!(a > 0)) return 0;
  return 2.5 * omega_m_ * E(a) * growth_integral(a);
}

double Cosmology::growth_factor(double a) const { return growth_factor_early(a) / d_early_today_; }

double Cosmology::growth_rate(double a) const {
  const double ee = e2(a);
  const double dlnE = -(3.0 * omega_m_ / (a * a * a) + 2.0 * omega_k_ / (a * a)) / (2.0 * ee);
  return dlnE + 2.5 * omega_m_ / (a * a * ee * growth_factor_early(a));
}

}  // namespace strata::cosmology
