// Blast wave: a uniform medium with an over-pressured sphere (a disc in 2D), the standard
// multidimensional shock test (e.g. Athena's blast problem; Zachary, Malagoli & Colella 1994).
#include <algorithm>
#include <cmath>

#include "strata/problems/cell_average.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class Blast final : public Problem {
 public:
  explicit Blast(const ProblemContext& c) : geometry_(c.geometry) {
    const std::string p = "problem.blast.";
    density_ = c.params.get_real(p + "density");
    pressure_ = c.params.get_real(p + "pressure");
    blast_pressure_ = c.params.get_real(p + "blast_pressure");
    radius_ = c.params.get_real(p + "radius");
    const auto centre = c.params.get_real_list(p + "centre");
    for (int d = 0; d < 3; ++d) centre_[static_cast<std::size_t>(d)] = centre[static_cast<std::size_t>(d)];
    dye_ = c.params.get_bool(p + "dye");
  }

  std::vector<std::string> scalars() const override {
    if (dye_) return {"dye"};
    return {};
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    // Fraction of the cell inside the sphere from a 4^dim sub-cell sample, so the initial sphere is
    // as round as the grid allows and the same on every decomposition.
    const std::array<bool, 3> active{geometry_.active(0), geometry_.active(1), geometry_.active(2)};
    const double f = sphere_fraction(centre, dx, active, centre_, radius_);
    GasState s;
    s.density = density_;
    s.pressure = f * blast_pressure_ + (1.0 - f) * pressure_;
    s.scalars[0] = f;  // the dye marks the gas that started inside the sphere
    return s;
  }

 private:
  Geometry geometry_;
  double density_ = 1, pressure_ = 0.1, blast_pressure_ = 10, radius_ = 0.1;
  bool dye_ = false;
  std::array<double, 3> centre_{0.5, 0.5, 0.5};
};

const RegisterProblem registration({
    "blast",
    "blast wave: an over-pressured sphere in a uniform medium",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "density", ParamType::Real, ParamValue{1.0}, "density of the medium", -1, {}, check_greater(0.0)});
      s.declare({p + "pressure", ParamType::Real, ParamValue{0.1}, "pressure of the medium", -1, {}, check_greater(0.0)});
      s.declare({p + "blast_pressure", ParamType::Real, ParamValue{10.0}, "pressure inside the sphere", -1, {},
                 check_greater(0.0)});
      s.declare({p + "radius", ParamType::Real, ParamValue{0.1}, "radius of the over-pressured sphere", -1, {},
                 check_greater(0.0)});
      s.declare({p + "centre", ParamType::RealList, ParamValue{std::vector<double>{0.5, 0.5, 0.5}},
                 "centre of the sphere", 3, {}, {}});
      s.declare({p + "dye", ParamType::Bool, ParamValue{false},
                 "advect a passive scalar \"dye\" marking the gas that started inside the sphere", -1, {}, {}});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<Blast>(c); },
});

}  // namespace
}  // namespace strata
