// The Eisenstein & Hu (1998, ApJ 496, 605; "EH98") fitting formulae for the matter transfer
// function of CDM + baryons, and the linear power spectrum normalised to σ8.
//
// Wavenumbers are in h/Mpc and lengths in Mpc/h throughout the public interface (the paper's
// formulae use Mpc⁻¹; the conversion k_Mpc = h k is done inside). T_cmb defaults to 2.7255 K.
//
// no_wiggle(k): the zero-baryon / no-wiggle form, EH98 eqs. (26) and (28)–(31): the shape of the
//   transfer function with the baryon suppression of power (α_Γ) but without the acoustic
//   oscillations. With Ω_b = 0 it is the pure CDM fit. T → 1 as k → 0, T ∝ ln k / k² as k → ∞.
// full(k): the CDM + baryon form with acoustic oscillations, EH98 eqs. (2)–(24):
//   T = (Ω_b/Ω_m) T_b + (Ω_c/Ω_m) T_c.
#pragma once

#include "strata/cosmology/friedmann.hpp"

namespace strata::cosmology {

class EisensteinHu {
 public:
  explicit EisensteinHu(const Cosmology& cosmology, double t_cmb = 2.7255);

  double no_wiggle(double k_h_mpc) const;
  double full(double k_h_mpc) const;

  double sound_horizon() const { return s_ * h_; }          // eq. (6), Mpc/h
  double sound_horizon_fit() const { return s_fit_ * h_; }  // eq. (26), Mpc/h
  double z_drag() const { return z_d_; }                    // eq. (4)
  double z_equality() const { return z_eq_; }               // eq. (2)
  double k_silk() const { return k_silk_ / h_; }            // eq. (7), h/Mpc

 private:
  // T̃0(k, α_c, β_c) of eqs. (19)–(20), k in Mpc⁻¹.
  double t0_tilde(double k, double alpha_c, double beta_c) const;

  double h_, omega_m_, omega_b_, f_b_, f_c_, theta_;
  // eqs. (2)–(24) (k in Mpc⁻¹, lengths in Mpc)
  double z_eq_, k_eq_, z_d_, r_d_, r_eq_, s_, k_silk_, alpha_c_, beta_c_, alpha_b_, beta_b_, beta_node_;
  // eqs. (26), (31)
  double s_fit_, alpha_gamma_;
};

enum class TransferModel { no_wiggle, full };

// P(k) = A k^n T(k)² at a = 1, A fixed by σ(R = 8 Mpc/h) = σ8 with the real-space top-hat window
// W(x) = 3 (sin x − x cos x)/x³: σ²(R) = (1/2π²) ∫ k² P(k) W(kR)² dk. k in h/Mpc, P in (Mpc/h)³.
class LinearPower {
 public:
  LinearPower(const Cosmology& cosmology, double n_s, double sigma8, TransferModel model = TransferModel::full,
              double t_cmb = 2.7255);

  double transfer(double k_h_mpc) const;
  double operator()(double k_h_mpc) const;         // P(k) today
  double at(double k_h_mpc, double a) const;       // P(k) D(a)², D(1) = 1
  double sigma(double r_mpc_h) const;              // σ(R) today, top hat
  double amplitude() const { return amplitude_; }  // A
  double n_s() const { return n_s_; }
  const Cosmology& cosmology() const { return cosmology_; }

 private:
  double sigma2_unnormalised(double r_mpc_h) const;  // σ² with A = 1

  Cosmology cosmology_;
  EisensteinHu eh_;
  TransferModel model_;
  double n_s_, amplitude_;
};

// The top-hat window W(x) = 3 (sin x − x cos x)/x³, with its series below x = 1e-2.
double top_hat_window(double x);

}  // namespace strata::cosmology
