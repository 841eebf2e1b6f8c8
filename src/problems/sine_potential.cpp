// Sine-wave density in a periodic box, the standard check of a periodic Poisson solver (e.g.
// the "sine wave" test of ENZO's gravity suite, Bryan et al. 2014, ApJS 211, 19): gas density
// ρ = ρ0 (1 + A sin(k x)) with k = 2π n / L_x, at rest, uniform pressure. With the mean removed,
// ∇²φ = 4πG ρ0 A sin(kx) gives φ = −4πG ρ0 A sin(kx) / k² and g = −∂φ/∂x = 4πG ρ0 A cos(kx) / k.
#include <cmath>
#include <numbers>

#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class SinePotential final : public Problem {
 public:
  explicit SinePotential(const ProblemContext& c) {
    const std::string p = "problem.sine_potential.";
    density_ = c.params.get_real(p + "density");
    amplitude_ = c.params.get_real(p + "amplitude");
    pressure_ = c.params.get_real(p + "pressure");
    lo_ = c.geometry.lo[0];
    k_ = 2.0 * std::numbers::pi * double(c.params.get_int(p + "mode")) / (c.geometry.hi[0] - c.geometry.lo[0]);
    if (!c.geometry.active(0)) c.params.fail("domain.root_dims", "sine_potential varies along x: needs root_dims[0] > 1");
    if (amplitude_ >= 1.0) c.params.fail(p + "amplitude", "must be < 1 (positive density)");
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    // The exact cell average: the mean of sin over a cell is sin(kx) sin(kh/2)/(kh/2).
    const double h = 0.5 * k_ * dx[0];
    GasState s;
    s.density = density_ * (1.0 + amplitude_ * std::sin(k_ * (centre[0] - lo_)) * std::sin(h) / h);
    s.pressure = pressure_;
    return s;
  }

 private:
  double density_ = 1, amplitude_ = 0.1, pressure_ = 1, k_ = 0, lo_ = 0;
};

const RegisterProblem registration({
    "sine_potential",
    "periodic sine-wave gas density, static: the potential and acceleration are known in closed form",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "density", ParamType::Real, ParamValue{1.0}, "mean density rho0", -1, {}, check_greater(0.0)});
      s.declare({p + "amplitude", ParamType::Real, ParamValue{0.1}, "relative amplitude A of the sine", -1, {},
                 check_greater(0.0)});
      s.declare({p + "mode", ParamType::Int, ParamValue{std::int64_t{1}}, "wavelengths across the box along x", -1, {},
                 check_at_least(1)});
      s.declare({p + "pressure", ParamType::Real, ParamValue{1.0}, "uniform gas pressure", -1, {}, check_greater(0.0)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<SinePotential>(c); },
});

}  // namespace
}  // namespace strata
