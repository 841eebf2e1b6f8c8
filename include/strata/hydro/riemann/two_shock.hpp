// Two-shock approximate Riemann solver of PPM (Colella & Woodward 1984, §2; ENZO's default, Bryan et al. 1995 §3):
// both waves on their shock Hugoniots, p* by a fixed number of Newton steps, CW84 sampling at x/t = 0 with linear fan.
// Where the two Hugoniots have no root (states separating faster than any pair of shocks can stop them,
// the near-vacuum of Toro test 2) the flux is HLLC's.
#pragma once

#include <algorithm>
#include <cmath>

#include "strata/hydro/riemann/hllc.hpp"
#include "strata/hydro/state.hpp"

namespace strata::hydro {

namespace two_shock_detail {

// The star state of the two-shock approximation after the start and `Iterations` Newton steps.
struct TwoShockStar {
  double pressure;         // p*
  double velocity;         // u*
  double wave_left;        // Lagrangian wave speeds W_L, W_R at p* (mass fluxes through the shocks)
  double wave_right;
  double velocity_left;    // u*_L, u*_R: the velocities the two Hugoniots give at p*; equal when converged
  double velocity_right;
  bool no_root;            // p* stands at the floor and the Hugoniots still separate there: no two-shock solution
};

// p* is kept above this fraction of min(p_L, p_R): when the states move apart fast enough that no
// pair of shocks can stop them (near vacuum, Toro test 2), the two-shock curves have no positive
// root and the floor stands in for the near-vacuum pressure.
constexpr double kPressureFloor = 1e-10;

// W_K² = C_K² (1 + (γ+1)/(2γ) (p*/p_K − 1)) with C_K² = γ p_K ρ_K (CW84 §2), written as
// γ ρ_K ((1 − β) p_K + β p*), β = (γ+1)/(2γ), which is positive for every p* >= 0.
STRATA_KERNEL double lagrangian_wave_speed(double gamma, double beta, double density, double pressure, double p_star) {
  return std::sqrt(gamma * density * ((1.0 - beta) * pressure + beta * p_star));
}

template <int Iterations>
STRATA_KERNEL TwoShockStar star(const Prim& left, const Prim& right, double gamma) {
  const double beta = (gamma + 1.0) / (2.0 * gamma);
  const double c2_left = gamma * left.pressure * left.density;  // C_K², Lagrangian sound speed squared
  const double c2_right = gamma * right.pressure * right.density;
  const double c_left = std::sqrt(c2_left), c_right = std::sqrt(c2_right);
  const double floor = kPressureFloor * std::min(left.pressure, right.pressure);

  // Start from the acoustic (linearised) solution, the crossing of the Lagrangian characteristics
  // p − p_L = −C_L (u − u_L) and p − p_R = C_R (u − u_R), then take one step of the two-shock
  // relation p = (W_R p_L + W_L p_R + W_L W_R (u_L − u_R))/(W_L + W_R) with W at that value (Toro's
  // two-shock estimate, §9.4.2): for strong pressure ratios the acoustic value is far below p*
  // (Toro test 3: 3.2 against 461.5) and this step puts Newton within reach in the fixed count.
  double p = std::max(floor, (c_right * left.pressure + c_left * right.pressure +
                              c_left * c_right * (left.velocity - right.velocity)) /
                                 (c_left + c_right));
  double w_left = lagrangian_wave_speed(gamma, beta, left.density, left.pressure, p);
  double w_right = lagrangian_wave_speed(gamma, beta, right.density, right.pressure, p);
  p = std::max(floor, (w_right * left.pressure + w_left * right.pressure +
                       w_left * w_right * (left.velocity - right.velocity)) /
                          (w_left + w_right));
  for (int n = 0; n < Iterations; ++n) {
    // Hugoniots through each state: u*_L = u_L − (p* − p_L)/W_L, u*_R = u_R + (p* − p_R)/W_R.
    w_left = lagrangian_wave_speed(gamma, beta, left.density, left.pressure, p);
    w_right = lagrangian_wave_speed(gamma, beta, right.density, right.pressure, p);
    const double u_left = left.velocity - (p - left.pressure) / w_left;
    const double u_right = right.velocity + (p - right.pressure) / w_right;
    // Newton step on u*_R(p) − u*_L(p) = 0: |du*_K/dp| = 1/Z_K with Z_K = 2 W_K³/(W_K² + C_K²),
    // the exact derivative of the Hugoniot.
    const double z_left = 2.0 * w_left * w_left * w_left / (w_left * w_left + c2_left);
    const double z_right = 2.0 * w_right * w_right * w_right / (w_right * w_right + c2_right);
    p = std::max(floor, p - z_left * z_right * (u_right - u_left) / (z_left + z_right));
  }
  w_left = lagrangian_wave_speed(gamma, beta, left.density, left.pressure, p);
  w_right = lagrangian_wave_speed(gamma, beta, right.density, right.pressure, p);
  const double u_left = left.velocity - (p - left.pressure) / w_left;
  const double u_right = right.velocity + (p - right.pressure) / w_right;
  // The contact speed: the W-weighted mean of u*_L and u*_R, in which p* cancels;
  // written with p_L − p_R grouped so that mirrored states give exactly −u*.
  const double u = (w_left * left.velocity + w_right * right.velocity + (left.pressure - right.pressure)) /
                   (w_left + w_right);
  const bool no_root = (p <= floor) && (u_right > u_left);
  return {p, u, w_left, w_right, u_left, u_right, no_root};
}

// The state at x/t = 0 given the star state (CW84 §2): the side K of the contact is the upwind
// side of u*; its wave is a shock when p* > p_K, else a rarefaction with head u_K ∓ c_K and tail
// u* ∓ c*, and when head and tail straddle 0 the state is interpolated linearly between U_K and the
// star state. Selects only, no branches.
STRATA_KERNEL Prim sample(const Prim& left, const Prim& right, double gamma, const TwoShockStar& s) {
  const bool from_left = s.velocity >= 0.0;
  const double orientation = from_left ? 1.0 : -1.0;  // reflect x so that wave K faces left
  const double density = from_left ? left.density : right.density;
  const double velocity = from_left ? left.velocity : right.velocity;
  const double velocity_t1 = from_left ? left.velocity_t1 : right.velocity_t1;
  const double velocity_t2 = from_left ? left.velocity_t2 : right.velocity_t2;
  const double pressure = from_left ? left.pressure : right.pressure;
  const double wave = from_left ? s.wave_left : s.wave_right;

  // Star density on the Hugoniot of K (for a rarefaction too: the two-shock approximation),
  // 1/ρ* = 1/ρ_K − (p* − p_K)/W_K², whose denominator W_K² − ρ_K (p* − p_K) =
  // ρ_K ((γ+1) p_K + (γ−1) p*)/2 is positive.
  const double star_density = wave * wave / (0.5 * ((gamma + 1.0) * pressure + (gamma - 1.0) * s.pressure));
  const double sound = std::sqrt(gamma * pressure / density);
  const double star_sound = std::sqrt(gamma * s.pressure / star_density);

  // Wave speeds in the reflected frame, where x/t = 0 lies between wave K and the contact.
  const bool shock = s.pressure > pressure;
  const double shock_speed = orientation * velocity - wave / density;
  const double head = shock ? shock_speed : orientation * velocity - sound;
  const double tail = shock ? shock_speed : orientation * s.velocity - star_sound;
  // Fraction of the way from U_K (head right of 0) to the star state (tail left of 0). For a shock
  // head = tail and the guarded width makes the ratio ±(up to 1e14), clamped to 0 or 1.
  const double width = std::max(tail - head, 1e-14 * (std::fabs(head) + sound));
  const double f = std::clamp(-head / width, 0.0, 1.0);
  return {density + f * (star_density - density), velocity + f * (s.velocity - velocity), velocity_t1, velocity_t2,
          pressure + f * (s.pressure - pressure)};
}

}  // namespace two_shock_detail

struct RiemannTwoShock {
  static constexpr const char* name = "two_shock";
  // CW84 and ENZO take a fixed handful of iterations; the unit tests measure how close 5 come
  // to the converged two-shock p* on Toro's tests.
  static constexpr int iterations = 5;

  // Where the two-shock curves have no root the state it would sample is not a solution (p* at its
  // floor, the density on the Hugoniot ρ_K (γ−1)/(γ+1) where the gas is near vacuum): HLLC's flux
  // there. On Toro 2 at N = 100 this takes L1(density) from 4.6720e-3 to 3.8055e-3; no other tube
  // changes (docs/accuracy.md, the six tubes).
  static STRATA_KERNEL Flux flux(const Prim& left, const Prim& right, double gamma) {
    const two_shock_detail::TwoShockStar s = two_shock_detail::star<iterations>(left, right, gamma);
    if (s.no_root) return RiemannHLLC::flux(left, right, gamma);
    return euler_flux(gamma, two_shock_detail::sample(left, right, gamma, s));
  }
};

}  // namespace strata::hydro
