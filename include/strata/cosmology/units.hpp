// Cosmological code units derived from the box (DESIGN.md §1–2).
//
// Conventions: a = 1 today; x comoving; ρ comoving (ρ = a³ ρ_proper); v = a dx/dt peculiar.
//
//   length   L   = comoving box size: box_mpc_h · Mpc / h                       [cm]
//   density  ρ_u = Ω_m ρ_crit,0 = Ω_m · 3H0²/(8πG)                              [g cm⁻³]
//                  (the comoving mean matter density, constant in time, so ρ̄_code = 1)
//   time     t_u = 1 / sqrt(4πG ρ_u) = 1 / (H0 sqrt(3Ω_m/2))                    [s]
//
// The time unit is ENZO's choice (ENZO: TimeUnits = 1/sqrt(4πG ρ̄_0 (1+z_i)³) with a = 1 at z_i;
// here a = 1 today so the (1+z_i) factors disappear): 4πG = 1 in code units, the Poisson
// equation of §1 reads ∇²φ = (ρ − ρ̄)/a with ρ̄ = 1 for the total matter, and
// H0 in code units is H0 t_u = sqrt(2/(3Ω_m)), so ȧ_code = H0 t_u · a E(a).
// Derived units: velocity v_u = L / t_u [cm/s] (peculiar, v = a dx/dt, so proper km/s = v·v_u/1e5),
// specific energy and potential e_u = v_u² [erg/g], mass m_u = ρ_u L³ [g],
// acceleration g_u = L / t_u² (the comoving ∇φ, a proper peculiar acceleration is (1/a)∇φ).
// Temperature: T = (γ − 1) μ m_H e / k_B with e = e_code · e_u.
// The box does not change the time unit: only L and hence v_u, m_u depend on box size.
#pragma once

#include <cmath>

#include "strata/cosmology/friedmann.hpp"

namespace strata::cosmology {

inline constexpr double kGravityCgs = 6.67430e-8;          // CODATA 2018, cm³ g⁻¹ s⁻²
inline constexpr double kBoltzmannCgs = 1.380649e-16;      // erg K⁻¹ (exact)
inline constexpr double kHydrogenMassCgs = 1.6735575e-24;  // g (H atom)
inline constexpr double kSolarMassCgs = 1.98841e33;        // g

struct CodeUnits {
  double length = 1;    // cm (comoving)
  double density = 1;   // g cm⁻³ (comoving)
  double time = 1;      // s
  double velocity = 1;  // cm s⁻¹
  double mass = 1;      // g
  double energy = 1;    // erg g⁻¹ (specific)
  double hubble0 = 1;   // H0 in code units, H0 · time

  // Temperature [K] of gas with specific internal energy e_code, γ and mean molecular weight μ.
  double temperature(double e_code, double gamma, double mu) const {
    return (gamma - 1.0) * mu * kHydrogenMassCgs * e_code * energy / kBoltzmannCgs;
  }
  // The specific internal energy (code units) of gas at temperature T [K].
  double internal_energy(double temperature_k, double gamma, double mu) const {
    return temperature_k * kBoltzmannCgs / ((gamma - 1.0) * mu * kHydrogenMassCgs * energy);
  }
};

// ρ_crit,0 = 3H0²/(8πG) [g cm⁻³] = 1.8785e-29 h² g cm⁻³.
inline double critical_density_cgs(double h) {
  const double h0 = h * kHubble100Cgs;
  return 3.0 * h0 * h0 / (8.0 * std::acos(-1.0) * kGravityCgs);
}

// The code units of a periodic box of comoving side box_mpc_h (in Mpc/h) in `cosmology`.
inline CodeUnits code_units(const Cosmology& cosmology, double box_mpc_h) {
  CodeUnits u;
  const double pi = std::acos(-1.0);
  u.length = box_mpc_h * kMpcCm / cosmology.h();
  u.density = cosmology.omega_m() * critical_density_cgs(cosmology.h());
  u.time = 1.0 / std::sqrt(4.0 * pi * kGravityCgs * u.density);
  u.velocity = u.length / u.time;
  u.mass = u.density * u.length * u.length * u.length;
  u.energy = u.velocity * u.velocity;
  u.hubble0 = cosmology.hubble0_cgs() * u.time;  // = sqrt(2/(3Ω_m))
  return u;
}

}  // namespace strata::cosmology
