// The homogeneous background of DESIGN.md §1: H(a)² = H0² (Ω_m a⁻³ + Ω_k a⁻² + Ω_Λ) with
// Ω_k = 1 − Ω_m − Ω_Λ (no radiation), a = 1 today. Times are in units of 1/H0 (the functions
// return H0·t), rates in units of H0; hubble0_cgs() converts.
//
// Age: t(a) = ∫0^a da'/(a'H). With u = sqrt(a') the integrand is analytic down to a' = 0:
//   H0 t(a) = 2 ∫0^sqrt(a) u² du / sqrt(Ω_m + Ω_k u² + Ω_Λ u⁶),
// integrated with adaptive Gauss–Legendre quadrature to ~1e-13 relative.
//
// Growth (Heath 1977, valid for matter + Λ + curvature): the growing mode of δ'' + 2Hδ' = 4πGρ̄δ is
//   D(a) ∝ E(a) ∫0^a da' / (a'E(a'))³,  E = H/H0,
// and with u = sqrt(a') the integral is 2 ∫0^sqrt(a) u⁴ du / (Ω_m + Ω_k u² + Ω_Λ u⁶)^(3/2).
// Two normalisations are offered: growth_factor_early(a) = (5Ω_m/2) E(a) ∫ ..., which → a as
// a → 0 (and equals a at all a in Einstein–de Sitter); growth_factor(a) = D(a)/D(1), so D(1) = 1.
// The growth rate f = dlnD/dlna follows in closed form from the same integral:
//   f(a) = −(3Ω_m a⁻³ + 2Ω_k a⁻²) / (2E²) + 5Ω_m / (2 a² E² D_early(a)).
#pragma once

namespace strata::cosmology {

// 100 km/s/Mpc in s⁻¹ and the megaparsec in cm.
inline constexpr double kMpcCm = 3.0856775814913673e24;
inline constexpr double kHubble100Cgs = 1.0e7 / kMpcCm;  // 3.2407792894e-18 s⁻¹

class Cosmology {
 public:
  // H0 = 100 h km/s/Mpc. Needs Ω_m > 0, 0 ≤ Ω_b ≤ Ω_m, h > 0, and E(a)² > 0 on (0, 1].
  // Throws strata::InputError otherwise.
  Cosmology(double omega_m, double omega_lambda, double omega_b, double h);

  double omega_m() const { return omega_m_; }
  double omega_lambda() const { return omega_lambda_; }
  double omega_b() const { return omega_b_; }
  double omega_k() const { return omega_k_; }
  double h() const { return h_; }
  double hubble0_cgs() const { return h_ * kHubble100Cgs; }  // H0 in s⁻¹

  double E(double a) const;                // H(a)/H0
  double adot(double a) const;             // ȧ/H0 = a E(a)
  double omega_m_at(double a) const;       // Ω_m(a) = Ω_m a⁻³ / E²
  double omega_lambda_at(double a) const;  // Ω_Λ(a) = Ω_Λ / E²

  double age(double a) const;              // H0 t(a), t(0) = 0
  double scale_factor(double h0_t) const;  // a(t), the inverse of age(); h0_t = H0 t > 0
  // (a recollapsing universe's a(t) is searched only on doubling brackets where H² > 0: past that a
  // strata::RuntimeFailure is thrown)

  double growth_factor(double a) const;        // D(a), normalised D(1) = 1
  double growth_factor_early(double a) const;  // D(a) normalised so D → a as a → 0
  double growth_rate(double a) const;          // f = dlnD/dlna

 private:
  double e2(double a) const;
  double growth_integral(double a) const;  // ∫0^a da'/(a'E)³

  double omega_m_, omega_lambda_, omega_b_, omega_k_, h_;
  double d_early_today_;  // growth_factor_early(1)
};

}  // namespace strata::cosmology
