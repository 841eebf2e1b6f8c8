// The Zel'dovich approximation: x(q, a) = q + D(a) ψ(q) in comoving coordinates, exact in 1D
// until shell crossing. The peculiar velocity (DESIGN.md §1, v = a dx/dt) of a displacement
// field x − q = D(a) ψ is
//   v = a dD/dt ψ = a H(a) f(a) (x − q),
// so one factor, zeldovich_velocity_factor(a) = a E(a) f(a) (in units of H0), turns a comoving
// displacement into a peculiar velocity (in H0 × the displacement's length unit).
//
// The plane-wave pancake (Zel'dovich 1970; Anninos et al. 1994; PROBLEMS.md) in any cosmology:
//   x = q − A(a) sin(kq)/k,  A(a) = D(a)/D(a_c),  k = 2π/λ,
//   ρ/ρ̄ = 1 / (1 − A cos(kq)),   v = −a H f A sin(kq)/k,
// with the caustic at q = 0 (mod λ) when a = a_c. In Einstein–de Sitter A = (1+z_c)/(1+z) and
// v = −H0 (1+z_c)(1+z)^(−1/2) sin(kq)/k, PROBLEMS.md's formulae. A problem that puts the pancake
// at the box centre passes q − L/2.
#pragma once

#include "strata/cosmology/friedmann.hpp"

namespace strata::cosmology {

// a E(a) f(a): v = factor · H0 · (x − q) for Zel'dovich displacements.
double zeldovich_velocity_factor(const Cosmology& cosmology, double a);

class ZeldovichPancake {
 public:
  struct State {
    double q = 0;         // Lagrangian coordinate
    double x = 0;         // comoving (Eulerian) position
    double density = 1;   // ρ/ρ̄
    double velocity = 0;  // peculiar velocity, in H0 × the length unit of λ
  };

  // λ > 0 (the box), a_caustic > 0. Throws strata::InputError otherwise.
  ZeldovichPancake(const Cosmology& cosmology, double wavelength, double a_caustic);

  double amplitude(double a) const;            // A(a) = D(a)/D(a_c)
  State lagrangian(double q, double a) const;  // the element that started at q
  // The element at comoving x; needs a < a_c (single stream). Throws strata::RuntimeFailure after
  // the caustic.
  State eulerian(double x, double a) const;

 private:
  Cosmology cosmology_;
  double wavelength_, k_, d_caustic_;
};

}  // namespace strata::cosmology
