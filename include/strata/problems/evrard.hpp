// The integrals behind the cell averages of the Evrard (1988) sphere's 1/r density
// (src/problems/evrard.cpp): exposed for the unit tests.
#pragma once

#include <array>

namespace strata {

// ∫ dV / |x| over the box [lo, hi] (any position, the origin included): closed form.
double evrard_box_integral(const std::array<double, 3>& lo, const std::array<double, 3>& hi);

// ∫ dV / |x| over the part of the box [lo, hi] inside |x| < radius: closed form for boxes wholly
// inside, 0 for boxes wholly outside, and for a box cut by the sphere the exact chord integral
// along x at `nodes`² Gauss–Legendre points in (y, z).
double evrard_sphere_integral(const std::array<double, 3>& lo, const std::array<double, 3>& hi, double radius,
                              int nodes = 32);

}  // namespace strata
