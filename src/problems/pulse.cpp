// A Gaussian density pulse in pressure equilibrium carried by a uniform flow across a periodic box:
// an entropy mode whose exact solution is the initial profile translated by v t, so after a whole
// number of box crossings the exact answer is the initial state. With AMR it tests that a feature
// keeps its shape through coarse–fine boundaries (interpolation, refluxing and regridding).
#include <cmath>
#include <cstddef>

#include "strata/problems/cell_average.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class Pulse final : public Problem {
 public:
  explicit Pulse(const ProblemContext& c) : geometry_(c.geometry), gamma_(c.gamma) {
    const std::string p = "problem.pulse.";
    density_ = c.params.get_real(p + "density");
    amplitude_ = c.params.get_real(p + "amplitude");
    width_ = c.params.get_real(p + "width");
    pressure_ = c.params.get_real(p + "pressure");
    const auto centre = c.params.get_real_list(p + "centre");
    const auto velocity = c.params.get_real_list(p + "velocity");
    for (std::size_t d = 0; d < 3; ++d) {
      centre_[d] = centre[d];
      velocity_[d] = geometry_.active(static_cast<int>(d)) ? velocity[d] : 0.0;
      active_[d] = geometry_.active(static_cast<int>(d));
    }
    rule_ = GaussLegendre(static_cast<int>(c.params.get_int(p + "quadrature_points")));
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    return average_state(rule_, centre, dx, active_, gamma_, [&](const std::array<double, 3>& x) {
      GasState s;
      s.density = density_ + amplitude_ * profile(x);
      s.velocity = velocity_;
      s.pressure = pressure_;
      return s;
    });
  }

 private:
  // The Gaussian summed over its nearest periodic images, so the initial state is periodic.
  double profile(const std::array<double, 3>& x) const {
    double total = 1.0;
    for (std::size_t d = 0; d < 3; ++d) {
      if (!active_[d]) continue;
      const double length = geometry_.hi[d] - geometry_.lo[d];
      double sum = 0.0;
      for (int image = -2; image <= 2; ++image) {
        const double r = (x[d] - centre_[d] - image * length) / width_;
        sum += std::exp(-r * r);
      }
      total *= sum;
    }
    return total;
  }

  Geometry geometry_;
  double gamma_;
  double density_ = 1, amplitude_ = 1, width_ = 0.05, pressure_ = 1;
  std::array<double, 3> centre_{0.5, 0.5, 0.5}, velocity_{1, 1, 0};
  std::array<bool, 3> active_{true, true, false};
  GaussLegendre rule_{3};
};

const RegisterProblem registration({
    "pulse",
    "Gaussian density pulse in pressure equilibrium advected by a uniform flow through a periodic box",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "density", ParamType::Real, ParamValue{1.0}, "background density", -1, {}, check_greater(0.0)});
      s.declare({p + "amplitude", ParamType::Real, ParamValue{1.0}, "peak density excess of the pulse", -1, {},
                 check_greater(-1.0)});
      s.declare({p + "width", ParamType::Real, ParamValue{0.05}, "Gaussian width w: excess ∝ exp(−r²/w²)", -1, {},
                 check_greater(0.0)});
      s.declare({p + "pressure", ParamType::Real, ParamValue{1.0}, "uniform pressure", -1, {}, check_greater(0.0)});
      s.declare({p + "centre", ParamType::RealList, ParamValue{std::vector<double>{0.5, 0.5, 0.5}},
                 "initial centre of the pulse", 3, {}, {}});
      s.declare({p + "velocity", ParamType::RealList, ParamValue{std::vector<double>{1.0, 1.0, 0.0}},
                 "uniform flow velocity", 3, {}, {}});
      s.declare({p + "quadrature_points", ParamType::Int, ParamValue{std::int64_t{3}},
                 "Gauss-Legendre points per dimension for the initial cell averages", -1, {}, check_range(1, 8)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<Pulse>(c); },
});

}  // namespace
}  // namespace strata
