// A uniform sphere, isolated boundaries: the potential is known in closed form (e.g. Binney &
// Tremaine 2008, §2.2): with ρ0 the density above the background and M = 4/3 π R³ ρ0,
//     φ = −2πG ρ0 (R² − r²/3) for r ≤ R,   φ = −G M / r outside.
// Gas density ρ0 + ρ_b inside and ρ_b outside (cell averages from a 4^d sub-cell sample); the
// uniform background ρ_b does not gravitate (Problem::background_density).
#include <cmath>

#include "strata/problems/cell_average.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class UniformSphere final : public Problem {
 public:
  explicit UniformSphere(const ProblemContext& c) : geometry_(c.geometry) {
    const std::string p = "problem.uniform_sphere.";
    density_ = c.params.get_real(p + "density");
    background_ = c.params.get_real(p + "background_density");
    radius_ = c.params.get_real(p + "radius");
    pressure_ = c.params.get_real(p + "pressure");
    const auto centre = c.params.get_real_list(p + "centre");
    for (std::size_t d = 0; d < 3; ++d) centre_[d] = centre[d];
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
  double density_ = 1, background_ = 1e-3, radius_ = 0.25, pressure_ = 1;
  std::array<double, 3> centre_{0.5, 0.5, 0.5};
};

const RegisterProblem registration({
    "uniform_sphere",
    "uniform sphere in a non-gravitating background (isolated gravity): analytic potential",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "density", ParamType::Real, ParamValue{1.0}, "density of the sphere above the background", -1, {},
                 check_greater(0.0)});
      s.declare({p + "background_density", ParamType::Real, ParamValue{1e-3},
                 "uniform background density (does not gravitate)", -1, {}, check_greater(0.0)});
      s.declare({p + "radius", ParamType::Real, ParamValue{0.25}, "radius of the sphere", -1, {}, check_greater(0.0)});
      s.declare({p + "centre", ParamType::RealList, ParamValue{std::vector<double>{0.5, 0.5, 0.5}},
                 "centre of the sphere", 3, {}, {}});
      s.declare({p + "pressure", ParamType::Real, ParamValue{1.0}, "uniform gas pressure", -1, {}, check_greater(0.0)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<UniformSphere>(c); },
});

}  // namespace
}  // namespace strata
