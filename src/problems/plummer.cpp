// A Plummer (1911, MNRAS 71, 460) sphere of gas, isolated gravity: ρ = 3M b² / (4π (r² + b²)^(5/2))
// and φ = −GM / sqrt(r² + b²) (e.g. Binney & Tremaine 2008, §2.2.2), in hydrostatic equilibrium
// with p = G M² b² / (8π (r² + b²)³) (dp/dr = −ρ dφ/dr; the n = 5 polytrope).
//
// The sphere is truncated at r_t inside the domain: the mass beyond r_t is left out, which only
// shifts the potential inside r_t by the constant G M b² / (r_t² + b²)^(3/2) (the shell's
// potential), so φ = −GM / sqrt(r² + b²) + G M b² / (r_t² + b²)^(3/2) for r ≤ r_t, and
// −G M_t / r outside, M_t = M r_t³ / (r_t² + b²)^(3/2). Outside r_t the pressure keeps its value at
// r_t. A uniform background density is added everywhere and does not gravitate. Cell averages of
// the conserved state by Gauss–Legendre quadrature.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "strata/problems/cell_average.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class Plummer final : public Problem {
 public:
  explicit Plummer(const ProblemContext& c) : geometry_(c.geometry), gamma_(c.gamma), rule_(4) {
    const std::string p = "problem.plummer.";
    if (c.geometry.dimensionality() != 3) c.params.fail("domain.root_dims", "plummer is a 3D problem");
    mass_ = c.params.get_real(p + "mass");
    scale_ = c.params.get_real(p + "scale_radius");
    truncation_ = c.params.get_real(p + "truncation_radius");
    background_ = c.params.get_real(p + "background_density");
    G_ = c.params.get_real("gravity.gravitational_constant");
    const auto centre = c.params.get_real_list(p + "centre");
    for (std::size_t d = 0; d < 3; ++d) centre_[d] = centre[d];
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    const std::array<bool, 3> active{geometry_.active(0), geometry_.active(1), geometry_.active(2)};
    return average_state(rule_, centre, dx, active, gamma_, [&](const std::array<double, 3>& x) {
      double r2 = 0;
      for (std::size_t d = 0; d < 3; ++d) r2 += (x[d] - centre_[d]) * (x[d] - centre_[d]);
      const double b2 = scale_ * scale_;
      const double q = std::min(r2, truncation_ * truncation_) + b2;
      GasState s;
      s.density = background_ + (r2 < truncation_ * truncation_
                                     ? 3.0 * mass_ * b2 / (4.0 * std::numbers::pi * std::pow(r2 + b2, 2.5))
                                     : 0.0);
      s.pressure = G_ * mass_ * mass_ * b2 / (8.0 * std::numbers::pi * q * q * q);
      return s;
    });
  }

  double background_density() const override { return background_; }

 private:
  Geometry geometry_;
  double gamma_;
  GaussLegendre rule_;
  double mass_ = 1, scale_ = 0.2, truncation_ = 0.45, background_ = 1e-6, G_ = 1;
  std::array<double, 3> centre_{0, 0, 0};
};

const RegisterProblem registration({
    "plummer",
    "Plummer (1911) gas sphere in hydrostatic equilibrium (isolated gravity): analytic potential -GM/sqrt(r^2+b^2)",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "mass", ParamType::Real, ParamValue{1.0}, "mass M of the untruncated sphere", -1, {},
                 check_greater(0.0)});
      s.declare({p + "scale_radius", ParamType::Real, ParamValue{0.2}, "Plummer scale radius b", -1, {},
                 check_greater(0.0)});
      s.declare({p + "truncation_radius", ParamType::Real, ParamValue{0.45},
                 "no sphere mass beyond this radius (shifts the inner potential by a constant; keep it inside the domain)",
                 -1, {}, check_greater(0.0)});
      s.declare({p + "centre", ParamType::RealList, ParamValue{std::vector<double>{0.0, 0.0, 0.0}},
                 "centre of the sphere", 3, {}, {}});
      s.declare({p + "background_density", ParamType::Real, ParamValue{1e-6},
                 "uniform background density (does not gravitate)", -1, {}, check_greater(0.0)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<Plummer>(c); },
});

}  // namespace
}  // namespace strata
