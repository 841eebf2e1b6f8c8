// A compact mass in a non-gravitating background, isolated boundaries, for the force law on a
// refined hierarchy: outside the mass the acceleration is G M / r² (Newton 1687; the standard
// check of an AMR Poisson solver, e.g. Bryan et al. 2014, ApJS 211, 19, §7.2). The mass is a
// small uniform sphere of gas (radius of a few finest cells; cell averages from a 4^d sub-cell
// sample) so that it lives on the finest level of a static refined region around it.
#include <cmath>
#include <numbers>

#include "strata/problems/cell_average.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class PointMass final : public Problem {
 public:
  explicit PointMass(const ProblemContext& c) : geometry_(c.geometry) {
    const std::string p = "problem.point_mass.";
    mass_ = c.params.get_real(p + "mass");
    radius_ = c.params.get_real(p + "radius");
    background_ = c.params.get_real(p + "background_density");
    pressure_ = c.params.get_real(p + "pressure");
    const auto centre = c.params.get_real_list(p + "centre");
    for (std::size_t d = 0; d < 3; ++d) centre_[d] = centre[d];
    double volume = std::numbers::pi * radius_ * radius_;  // 2D: a disc (mass per unit length)
    if (c.geometry.dimensionality() == 3) volume *= 4.0 / 3.0 * radius_;
    density_ = mass_ / volume;
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    const std::array<bool, 3> active{geometry_.active(0), geometry_.active(1), geometry_.active(2)};
    const double inside = sphere_fraction(centre, dx, active, centre_, radius_);
    GasState s;
    s.density = background_ + density_ * inside;
    s.pressure = pressure_;
    return s;
  }

  double background_density() const override { return background_; }

 private:
  Geometry geometry_;
  double mass_ = 1, radius_ = 0.025, background_ = 1e-3, pressure_ = 1, density_ = 1;
  std::array<double, 3> centre_{0.5, 0.5, 0.5};
};

const RegisterProblem registration({
    "point_mass",
    "a compact mass (small uniform gas sphere) in a non-gravitating background: the 1/r^2 force on a refined hierarchy",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "mass", ParamType::Real, ParamValue{1.0}, "mass above the background", -1, {}, check_greater(0.0)});
      s.declare({p + "radius", ParamType::Real, ParamValue{0.025}, "radius of the sphere holding the mass", -1, {},
                 check_greater(0.0)});
      s.declare({p + "background_density", ParamType::Real, ParamValue{1e-3},
                 "uniform background density (does not gravitate)", -1, {}, check_greater(0.0)});
      s.declare({p + "centre", ParamType::RealList, ParamValue{std::vector<double>{0.5, 0.5, 0.5}}, "position of the mass",
                 3, {}, {}});
      s.declare({p + "pressure", ParamType::Real, ParamValue{1.0}, "uniform gas pressure", -1, {}, check_greater(0.0)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<PointMass>(c); },
});

}  // namespace
}  // namespace strata
