// Jeans (1902) instability of a uniform self-gravitating gas, periodic along x: a linear density
// perturbation δ = A cos(kx), k = 2π n / L_x, on ρ0, p0 (sound speed c² = γ p0 / ρ0). Linear
// theory: ω² = c² k² − 4πG ρ0. Unstable (λ > λ_J = c sqrt(π / (G ρ0))): the growing eigenmode
// δ = A cos(kx) e^{Γt}, v = −(Γ A / k) sin(kx), Γ = sqrt(4πG ρ0 − c² k²), is set (with
// `growing_mode`; otherwise the gas starts at rest, δ = A cos(kx) cosh(Γt)). Stable: a standing
// wave δ = A cos(kx) cos(ωt) from rest. The pressure perturbation is adiabatic, p1 = c² ρ1.
#include <cmath>
#include <numbers>

#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class Jeans final : public Problem {
 public:
  explicit Jeans(const ProblemContext& c) : gamma_(c.gamma) {
    const std::string p = "problem.jeans.";
    density_ = c.params.get_real(p + "density");
    pressure_ = c.params.get_real(p + "pressure");
    amplitude_ = c.params.get_real(p + "amplitude");
    growing_ = c.params.get_bool(p + "growing_mode");
    lo_ = c.geometry.lo[0];
    k_ = 2.0 * std::numbers::pi * double(c.params.get_int(p + "mode")) / (c.geometry.hi[0] - c.geometry.lo[0]);
    const double G = c.params.get_real("gravity.gravitational_constant");
    const double c2 = gamma_ * pressure_ / density_;
    const double rate2 = 4.0 * std::numbers::pi * G * density_ - c2 * k_ * k_;
    growth_ = rate2 > 0.0 ? std::sqrt(rate2) : 0.0;
    if (!c.geometry.active(0) || !c.geometry.periodic(0)) c.params.fail("domain.boundary.x", "jeans needs a periodic x axis");
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    const double h = 0.5 * k_ * dx[0];
    const double sinc = std::sin(h) / h;  // cell averages of cos and sin
    const double x = k_ * (centre[0] - lo_);
    const double c2 = gamma_ * pressure_ / density_;
    GasState s;
    const double delta = amplitude_ * std::cos(x) * sinc;
    s.density = density_ * (1.0 + delta);
    s.pressure = pressure_ + c2 * density_ * delta;
    if (growing_) s.velocity[0] = -(growth_ * amplitude_ / k_) * std::sin(x) * sinc;
    return s;
  }

 private:
  double gamma_, density_ = 1, pressure_ = 0.6, amplitude_ = 1e-4, k_ = 0, lo_ = 0, growth_ = 0;
  bool growing_ = true;
};

const RegisterProblem registration({
    "jeans",
    "Jeans (1902) instability: a linear density wave in self-gravitating gas grows or oscillates per omega^2 = c^2 k^2 - 4 pi G rho",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "density", ParamType::Real, ParamValue{1.0}, "background density rho0", -1, {}, check_greater(0.0)});
      s.declare({p + "pressure", ParamType::Real, ParamValue{0.6}, "background pressure p0", -1, {}, check_greater(0.0)});
      s.declare({p + "amplitude", ParamType::Real, ParamValue{1e-4}, "relative density amplitude A", -1, {},
                 check_greater(0.0)});
      s.declare({p + "mode", ParamType::Int, ParamValue{std::int64_t{1}}, "wavelengths across the box along x", -1, {},
                 check_at_least(1)});
      s.declare({p + "growing_mode", ParamType::Bool, ParamValue{true},
                 "unstable wavelengths: start on the growing eigenmode (false: from rest)", -1, {}, {}});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<Jeans>(c); },
});

}  // namespace
}  // namespace strata
