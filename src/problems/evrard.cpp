// The adiabatic collapse of a cold gas sphere (Evrard 1988, MNRAS 235, 911): ρ = M / (2π R² r)
// for r < R, at rest, uniform specific internal energy u = 0.05 GM/R, γ = 5/3, isolated gravity.
//
// Cell averages of the 1/r density are integrals, not samples: a cell inside the sphere takes the
// closed form of ∫ dV / r over a box (the corner sums of evrard_box_integral below, exact also for
// the cell that holds the centre, where 1/r is singular but integrable); a cell cut by r = R
// integrates 1/r exactly along x over the chord inside the sphere at Gauss–Legendre nodes in
// (y, z). Outside R a uniform ambient medium of density ρ_a at the sphere's temperature fills the
// domain; ρ_a is also added inside and does not gravitate (Problem::background_density), so the
// gravitating mass is the Evrard sphere alone.
#include "strata/problems/evrard.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "strata/core/quadrature.hpp"
#include "strata/problems/problem.hpp"

namespace strata {

namespace {
// ∫_0^a ∫_0^b ∫_0^c dx dy dz / sqrt(x² + y² + z²) for a, b, c ≥ 0: the antiderivative
//   b c asinh(a / sqrt(b²+c²)) + a c asinh(b / sqrt(a²+c²)) + a b asinh(c / sqrt(a²+b²))
//   − ½a² atan(bc / (a r)) − ½b² atan(ac / (b r)) − ½c² atan(ab / (c r)),  r = sqrt(a²+b²+c²),
// which vanishes on the coordinate planes (differentiate once in each variable to check).
double octant_integral(double a, double b, double c) {
  if (a <= 0.0 || b <= 0.0 || c <= 0.0) return 0.0;
  const double r = std::sqrt(a * a + b * b + c * c);
  return b * c * std::asinh(a / std::hypot(b, c)) + a * c * std::asinh(b / std::hypot(a, c)) +
         a * b * std::asinh(c / std::hypot(a, b)) - 0.5 * a * a * std::atan(b * c / (a * r)) -
         0.5 * b * b * std::atan(a * c / (b * r)) - 0.5 * c * c * std::atan(a * b / (c * r));
}
// The same from the origin to a signed corner: 1/r is even in each coordinate.
double signed_integral(double x, double y, double z) {
  const double sign = (x < 0 ? -1.0 : 1.0) * (y < 0 ? -1.0 : 1.0) * (z < 0 ? -1.0 : 1.0);
  return sign * octant_integral(std::fabs(x), std::fabs(y), std::fabs(z));
}
}  // namespace

double evrard_box_integral(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  // Inclusion–exclusion over the 8 corners of the antiderivative from the origin.
  double sum = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const double x = (corner & 1) ? hi[0] : lo[0], y = (corner & 2) ? hi[1] : lo[1], z = (corner & 4) ? hi[2] : lo[2];
    const int lows = ((corner & 1) ? 0 : 1) + ((corner & 2) ? 0 : 1) + ((corner & 4) ? 0 : 1);
    sum += (lows % 2 == 0 ? 1.0 : -1.0) * signed_integral(x, y, z);
  }
  return sum;
}

double evrard_sphere_integral(const std::array<double, 3>& lo, const std::array<double, 3>& hi, double radius,
                              int nodes) {
  // Nearest and farthest points of the box from the origin.
  double near2 = 0.0, far2 = 0.0;
  for (std::size_t d = 0; d < 3; ++d) {
    const double n = std::max({lo[d], 0.0, -hi[d]});
    const double f = std::max(std::fabs(lo[d]), std::fabs(hi[d]));
    near2 += n * n;
    far2 += f * f;
  }
  const double r2 = radius * radius;
  if (near2 >= r2) return 0.0;
  if (far2 <= r2) return evrard_box_integral(lo, hi);
  // Cut by the sphere: for each (y, z) node the x-integral over the chord inside r < R is
  // asinh(x / s) between its ends, s = sqrt(y² + z²) (> 0 at the nodes: the cell is off centre
  // or the rule has no node at 0, as for every even n).
  const GaussLegendre rule(nodes);
  const double wy = hi[1] - lo[1], wz = hi[2] - lo[2];
  double sum = 0.0;
  for (int b = 0; b < rule.size(); ++b)
    for (int c = 0; c < rule.size(); ++c) {
      const double y = 0.5 * (lo[1] + hi[1]) + wy * rule.node(b), z = 0.5 * (lo[2] + hi[2]) + wz * rule.node(c);
      const double s2 = y * y + z * z;
      if (s2 >= r2) continue;
      const double half = std::sqrt(r2 - s2), s = std::sqrt(s2);
      const double x0 = std::max(lo[0], -half), x1 = std::min(hi[0], half);
      if (x1 <= x0) continue;
      sum += rule.weight(b) * rule.weight(c) * (std::asinh(x1 / s) - std::asinh(x0 / s));
    }
  return sum * wy * wz;
}

namespace {

class Evrard final : public Problem {
 public:
  explicit Evrard(const ProblemContext& c) : gamma_(c.gamma) {
    const std::string p = "problem.evrard.";
    if (c.geometry.dimensionality() != 3) c.params.fail("domain.root_dims", "evrard is a 3D problem");
    mass_ = c.params.get_real(p + "mass");
    radius_ = c.params.get_real(p + "radius");
    energy_ = c.params.get_real(p + "internal_energy");
    ambient_ = c.params.get_real(p + "ambient_density");
    const auto centre = c.params.get_real_list(p + "centre");
    for (std::size_t d = 0; d < 3; ++d) centre_[d] = centre[d];
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    std::array<double, 3> lo{}, hi{};
    for (std::size_t d = 0; d < 3; ++d) {
      lo[d] = centre[d] - 0.5 * dx[d] - centre_[d];
      hi[d] = centre[d] + 0.5 * dx[d] - centre_[d];
    }
    // ρ = M / (2π R² r): the cell average is M / (2π R²) ∫ dV / r over the cell ∩ sphere / ΔV.
    const double volume = dx[0] * dx[1] * dx[2];
    GasState s;
    s.density = ambient_ + mass_ / (2.0 * std::numbers::pi * radius_ * radius_) *
                               evrard_sphere_integral(lo, hi, radius_) / volume;
    // One temperature everywhere, u: p = (γ − 1) ρ u.
    s.pressure = (gamma_ - 1.0) * s.density * energy_;
    return s;
  }

  double background_density() const override { return ambient_; }

 private:
  double gamma_ = 5.0 / 3.0, mass_ = 1, radius_ = 1, energy_ = 0.05, ambient_ = 1e-5;
  std::array<double, 3> centre_{0, 0, 0};
};

const RegisterProblem registration({
    "evrard",
    "adiabatic collapse of a cold gas sphere, rho ~ 1/r (Evrard 1988): isolated self-gravity, AMR",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "mass", ParamType::Real, ParamValue{1.0}, "mass M of the sphere", -1, {}, check_greater(0.0)});
      s.declare({p + "radius", ParamType::Real, ParamValue{1.0}, "radius R of the sphere", -1, {}, check_greater(0.0)});
      s.declare({p + "centre", ParamType::RealList, ParamValue{std::vector<double>{0.0, 0.0, 0.0}},
                 "centre of the sphere", 3, {}, {}});
      s.declare({p + "internal_energy", ParamType::Real, ParamValue{0.05},
                 "uniform specific internal energy u of the sphere and the ambient medium (Evrard: 0.05 GM/R)", -1, {},
                 check_greater(0.0)});
      s.declare({p + "ambient_density", ParamType::Real, ParamValue{1e-5},
                 "uniform density added everywhere (the medium outside R; it does not gravitate)", -1, {},
                 check_greater(0.0)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<Evrard>(c); },
});

}  // namespace
}  // namespace strata
