// Cell averages of initial states for the problem generators: conserved <-> primitive conversion
// and tensor-product Gauss–Legendre quadrature (Abramowitz & Stegun 1964, 25.4.29).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

#include "strata/core/quadrature.hpp"
#include "strata/problems/problem.hpp"

namespace strata {

// Conserved densities of a gas state: ρ, ρv, E = p/(γ−1) + ρv²/2 and ρ·scalar.
struct Conserved {
  double density = 0;
  std::array<double, 3> momentum{0, 0, 0};
  double energy = 0;
  std::array<double, 4> scalars{0, 0, 0, 0};

  Conserved& operator+=(const Conserved& o) {
    density += o.density;
    energy += o.energy;
    for (std::size_t d = 0; d < 3; ++d) momentum[d] += o.momentum[d];
    for (std::size_t q = 0; q < 4; ++q) scalars[q] += o.scalars[q];
    return *this;
  }
  Conserved scaled(double w) const {
    Conserved c = *this;
    c.density *= w;
    c.energy *= w;
    for (double& m : c.momentum) m *= w;
    for (double& s : c.scalars) s *= w;
    return c;
  }
};

inline Conserved conserved_of(const GasState& s, double gamma) {
  Conserved c;
  c.density = s.density;
  double kinetic = 0;
  for (std::size_t d = 0; d < 3; ++d) {
    c.momentum[d] = s.density * s.velocity[d];
    kinetic += 0.5 * s.density * s.velocity[d] * s.velocity[d];
  }
  c.energy = s.pressure / (gamma - 1.0) + kinetic;
  for (std::size_t q = 0; q < 4; ++q) c.scalars[q] = s.density * s.scalars[q];
  return c;
}

// The primitive state whose conserved densities are `c` (what the driver converts back exactly):
// a cell average of conserved variables handed to the driver through GasState.
inline GasState primitive_of(const Conserved& c, double gamma) {
  GasState s;
  s.density = c.density;
  double kinetic = 0;
  for (std::size_t d = 0; d < 3; ++d) {
    s.velocity[d] = c.momentum[d] / c.density;
    kinetic += 0.5 * c.momentum[d] * s.velocity[d];
  }
  s.pressure = (gamma - 1.0) * (c.energy - kinetic);
  for (std::size_t q = 0; q < 4; ++q) s.scalars[q] = c.scalars[q] / c.density;
  return s;
}


// Average over the cell (centre, dx) of the conserved densities of `point(x) -> GasState`, with the
// rule's points along each active dimension (a single point at the centre along inactive ones).
template <class PointState>
Conserved average_conserved(const GaussLegendre& rule, const std::array<double, 3>& centre,
                            const std::array<double, 3>& dx, const std::array<bool, 3>& active, double gamma,
                            PointState&& point) {
  const int n[3] = {active[0] ? rule.size() : 1, active[1] ? rule.size() : 1, active[2] ? rule.size() : 1};
  Conserved sum;
  for (int c = 0; c < n[2]; ++c)
    for (int b = 0; b < n[1]; ++b)
      for (int a = 0; a < n[0]; ++a) {
        const int idx[3] = {a, b, c};
        std::array<double, 3> x = centre;
        double w = 1.0;
        for (std::size_t d = 0; d < 3; ++d) {
          if (!active[d]) continue;
          x[d] += dx[d] * rule.node(idx[d]);
          w *= rule.weight(idx[d]);
        }
        sum += conserved_of(point(x), gamma).scaled(w);
      }
  return sum;
}

// Fraction of the cell (centre, dx) inside the sphere (disc in 2D) of `radius` about `sphere`, from
// an n^d sub-cell sample along the active dimensions: initial spheres as round as the grid allows,
// and the same on every decomposition and level.
inline double sphere_fraction(const std::array<double, 3>& centre, const std::array<double, 3>& dx,
                              const std::array<bool, 3>& active, const std::array<double, 3>& sphere, double radius,
                              int n = 4) {
  int inside = 0, total = 0;
  const int cnt[3] = {active[0] ? n : 1, active[1] ? n : 1, active[2] ? n : 1};
  for (int c = 0; c < cnt[2]; ++c)
    for (int b = 0; b < cnt[1]; ++b)
      for (int a = 0; a < cnt[0]; ++a) {
        const int idx[3] = {a, b, c};
        double r2 = 0;
        for (std::size_t d = 0; d < 3; ++d) {
          if (!active[d]) continue;
          const double x = centre[d] + dx[d] * ((idx[d] + 0.5) / cnt[d] - 0.5);
          r2 += (x - sphere[d]) * (x - sphere[d]);
        }
        inside += r2 < radius * radius ? 1 : 0;
        ++total;
      }
  return double(inside) / double(total);
}

template <class PointState>
GasState average_state(const GaussLegendre& rule, const std::array<double, 3>& centre, const std::array<double, 3>& dx,
                       const std::array<bool, 3>& active, double gamma, PointState&& point) {
  return primitive_of(average_conserved(rule, centre, dx, active, gamma, point), gamma);
}

}  // namespace strata
