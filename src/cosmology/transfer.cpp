#include "strata/cosmology/transfer.hpp"

#include <cmath>
#include <string>

#include "cosmology/quadrature.hpp"
#include "strata/core/error.hpp"

namespace strata::cosmology {

namespace {
const double kE = std::exp(1.0);
const double kPi = std::acos(-1.0);
}  // namespace

EisensteinHu::EisensteinHu(const Cosmology& c, double t_cmb) : h_(c.h()) {
  if (!(t_cmb > 0)) throw InputError("cosmology: T_cmb must be > 0 (got " + std::to_string(t_cmb) + ")");
  theta_ = t_cmb / 2.7;
  const double t2 = theta_ * theta_, t4 = t2 * t2;
  omega_m_ = c.omega_m() * h_ * h_;  // ω_m = Ω_m h²
  omega_b_ = c.omega_b() * h_ * h_;  // ω_b = Ω_b h²
  f_b_ = c.omega_b() / c.omega_m();
  f_c_ = 1.0 - f_b_;
  const double wm = omega_m_, wb = omega_b_;

  // eqs. (2)–(4): matter–radiation equality and the drag epoch.
  z_eq_ = 2.50e4 * wm / t4;
  k_eq_ = 7.46e-2 * wm / t2;
  const double b1 = 0.313 * std::pow(wm, -0.419) * (1.0 + 0.607 * std::pow(wm, 0.674));
  const double b2 = 0.238 * std::pow(wm, 0.223);
  z_d_ = 1291.0 * std::pow(wm, 0.251) / (1.0 + 0.659 * std::pow(wm, 0.828)) * (1.0 + b1 * std::pow(wb, b2));

  // eqs. (26), (31): the no-wiggle form's sound horizon and baryon suppression.
  s_fit_ = 44.5 * std::log(9.83 / wm) / std::sqrt(1.0 + 10.0 * std::pow(wb, 0.75));
  alpha_gamma_ = 1.0 - 0.328 * std::log(431.0 * wm) * f_b_ + 0.38 * std::log(22.3 * wm) * f_b_ * f_b_;

  // With no baryons the full form is the CDM form T̃0(k, 1, 1) and the rest is not needed.
  s_ = s_fit_;
  r_d_ = r_eq_ = k_silk_ = alpha_b_ = 0;
  beta_b_ = beta_node_ = 1;
  alpha_c_ = beta_c_ = 1;
  if (wb <= 0) return;

  // eq. (5)–(7): baryon-to-photon momentum ratio, sound horizon, Silk scale.
  r_d_ = 31.5 * wb / t4 * (1000.0 / z_d_);
  r_eq_ = 31.5 * wb / t4 * (1000.0 / z_eq_);
  s_ = 2.0 / (3.0 * k_eq_) * std::sqrt(6.0 / r_eq_) *
       std::log((std::sqrt(1.0 + r_d_) + std::sqrt(r_d_ + r_eq_)) / (1.0 + std::sqrt(r_eq_)));
  k_silk_ = 1.6 * std::pow(wb, 0.52) * std::pow(wm, 0.73) * (1.0 + std::pow(10.4 * wm, -0.95));

  // eqs. (11)–(12): CDM suppression and shift.
  const double a1 = std::pow(46.9 * wm, 0.670) * (1.0 + std::pow(32.1 * wm, -0.532));
  const double a2 = std::pow(12.0 * wm, 0.424) * (1.0 + std::pow(45.0 * wm, -0.582));
  alpha_c_ = std::pow(a1, -f_b_) * std::pow(a2, -f_b_ * f_b_ * f_b_);
  const double bb1 = 0.944 / (1.0 + std::pow(458.0 * wm, -0.708));
  const double bb2 = std::pow(0.395 * wm, -0.0266);
  beta_c_ = 1.0 / (1.0 + bb1 * (std::pow(f_c_, bb2) - 1.0));

  // eqs. (14)–(15), (23)–(24): baryon amplitude, shift and node shift.
  const double y = (1.0 + z_eq_) / (1.0 + z_d_);
  const double sy = std::sqrt(1.0 + y);
  const double G = y * (-6.0 * sy + (2.0 + 3.0 * y) * std::log((sy + 1.0) / (sy - 1.0)));
  alpha_b_ = 2.07 * k_eq_ * s_ * std::pow(1.0 + r_d_, -0.75) * G;
  beta_b_ = 0.5 + f_b_ + (3.0 - 2.0 * f_b_) * std::sqrt(17.2 * wm * 17.2 * wm + 1.0);
  beta_node_ = 8.41 * std::pow(wm, 0.435);
}

double EisensteinHu::t0_tilde(double k, double alpha_c, double beta_c) const {
  const double q = k / (13.41 * k_eq_);                                        // eq. (10)
  const double C = 14.2 / alpha_c + 386.0 / (1.0 + 69.9 * std::pow(q, 1.08));  // eq. (20)
  const double L = std::log(kE + 1.8 * beta_c * q);
  return L / (L + C * q * q);  // eq. (19)
}

double EisensteinHu::full(double k_h_mpc) const {
  if (!(k_h_mpc > 0)) return 1;
  const double k = k_h_mpc * h_;  // Mpc⁻¹
  if (omega_b_ <= 0) return t0_tilde(k, 1.0, 1.0);
  const double ks = k * s_;
  // eqs. (17)–(18): CDM part.
  const double ks54 = ks / 5.4;
  const double f = 1.0 / (1.0 + ks54 * ks54 * ks54 * ks54);
  const double tc = f * t0_tilde(k, 1.0, beta_c_) + (1.0 - f) * t0_tilde(k, alpha_c_, beta_c_);
  // eqs. (21)–(22): baryon part.
  const double bn = beta_node_ / ks;
  const double s_tilde = s_ / std::cbrt(1.0 + bn * bn * bn);
  const double x = k * s_tilde;
  const double j0 = x < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x;
  const double ks52 = ks / 5.2;
  const double bb = beta_b_ / ks;
  const double tb = (t0_tilde(k, 1.0, 1.0) / (1.0 + ks52 * ks52) +
                     alpha_b_ / (1.0 + bb * bb * bb) * std::exp(-std::pow(k / k_silk_, 1.4))) *
                    j0;
  return f_b_ * tb + f_c_ * tc;  // eq. (16)
}

double EisensteinHu::no_wiggle(double k_h_mpc) const {
  if (!(k_h_mpc > 0)) return 1;
  const double k = k_h_mpc * h_;  // Mpc⁻¹
  const double x = 0.43 * k * s_fit_;
  const double x2 = x * x;
  const double gamma_eff = omega_m_ / h_ * (alpha_gamma_ + (1.0 - alpha_gamma_) / (1.0 + x2 * x2));  // eq. (30), Ω_m h
  const double q = k_h_mpc * theta_ * theta_ / gamma_eff;                                            // eq. (28)
  const double L0 = std::log(2.0 * kE + 1.8 * q);
  const double C0 = 14.2 + 731.0 / (1.0 + 62.5 * q);
  return L0 / (L0 + C0 * q * q);  // eq. (29)
}

double top_hat_window(double x) {
  if (std::abs(x) < 1e-2) {
    const double x2 = x * x;
    return 1.0 - x2 / 10.0 + x2 * x2 / 280.0;
  }
  return 3.0 * (std::sin(x) - x * std::cos(x)) / (x * x * x);
}

LinearPower::LinearPower(const Cosmology& cosmology, double n_s, double sigma8, TransferModel model, double t_cmb)
    : cosmology_(cosmology), eh_(cosmology, t_cmb), model_(model), n_s_(n_s), amplitude_(1.0) {
  if (!(sigma8 > 0)) throw InputError("cosmology: sigma8 must be > 0 (got " + std::to_string(sigma8) + ")");
  amplitude_ = sigma8 * sigma8 / sigma2_unnormalised(8.0);
}

double LinearPower::transfer(double k) const { return model_ == TransferModel::full ? eh_.full(k) : eh_.no_wiggle(k); }

double LinearPower::operator()(double k) const {
  if (!(k > 0)) return 0;
  const double t = transfer(k);
  return amplitude_ * std::pow(k, n_s_) * t * t;
}

double LinearPower::at(double k, double a) const {
  const double d = cosmology_.growth_factor(a);
  return (*this)(k)*d * d;
}

// σ²(R)/A = (1/2π²) ∫ k³ k^n T² W(kR)² dln k. In x = kR: ln x over [1e-6, 10] (smooth), then
// x over [10, 4000] in panels of width ~π (the oscillating tail, W² ~ 9 cos²x / x⁴).
double LinearPower::sigma2_unnormalised(double r) const {
  const auto integrand_ln = [this, r](double lnx) {
    const double x = std::exp(lnx), k = x / r, w = top_hat_window(x), t = transfer(k);
    return k * k * k * std::pow(k, n_s_) * t * t * w * w;
  };
  const auto integrand_x = [&integrand_ln](double x) { return integrand_ln(std::log(x)) / x; };
  const double low = detail::integrate(integrand_ln, std::log(1e-6), std::log(10.0), 1e-12, 64);
  const double high = detail::integrate(integrand_x, 10.0, 4000.0, 1e-12, 1270);
  return (low + high) / (2.0 * kPi * kPi);
}

double LinearPower::sigma(double r) const { return std::sqrt(amplitude_ * sigma2_unnormalised(r)); }

}  // namespace strata::cosmology
