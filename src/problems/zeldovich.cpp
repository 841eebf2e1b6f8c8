// The Zel'dovich pancake (Zel'dovich 1970; Anninos et al. 1994; ENZO's test suite, PROBLEMS.md):
// one plane-wave perturbation of the gas along x in a periodic comoving box, gas-only matter
// (Ω_b = Ω_m), whose caustic forms at the box centre at redshift z_c. Before the caustic every
// fluid element follows x = q − A(a) sin(kq)/k exactly, A = D(a)/D(a_c) (cosmology/zeldovich.hpp),
// with ρ/ρ̄ = 1/(1 − A cos kq) and v = a H f (x − q); the flow is isentropic, so the temperature
// is T = T_i (ρ/ρ̄)^(γ−1) (a_i/a)² (γ = 5/3) with T_i at the mean density at the start.
//
// Cell averages are exact: the mass between the faces x_lo, x_hi is ρ̄ (q(x_hi) − q(x_lo)) and the
// momentum ρ̄ ∫ v dq = ρ̄ a H f A (cos kq_hi − cos kq_lo)/k²; the pressure is that of the
// cell-averaged density on the adiabat.
#include <cmath>
#include <numbers>

#include "strata/cosmology/zeldovich.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class Zeldovich final : public Problem {
 public:
  explicit Zeldovich(const ProblemContext& c)
      : pancake_(require(c).model, 1.0, 1.0 / (1.0 + c.params.get_real("problem.zeldovich.caustic_redshift"))) {
    const CosmologyContext& cc = *c.cosmology;
    const double a = cc.initial_scale_factor;
    if (!(pancake_.amplitude(a) < 1.0))
      c.params.fail("problem.zeldovich.caustic_redshift", "the caustic lies before cosmology.initial_redshift");
    if (std::fabs(cc.model.omega_b() - cc.model.omega_m()) > 1e-12 * cc.model.omega_m())
      c.params.fail("cosmology.omega_baryon", "the pancake is gas only: omega_baryon must equal omega_matter");
    if (c.geometry.dimensionality() != 1 || !c.geometry.active(0))
      c.params.fail("domain.root_dims", "the pancake is one-dimensional along x: root_dims = [N, 1, 1]");
    a_ = a;
    amplitude_ = pancake_.amplitude(a);
    velocity_factor_ = cosmology::zeldovich_velocity_factor(cc.model, a) * cc.units.hubble0;
    gamma_ = c.gamma;
    e_mean_ = cc.units.internal_energy(c.params.get_real("problem.zeldovich.initial_temperature"), c.gamma,
                                      cc.mean_molecular_weight);
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>& dx) const override {
    // Positions relative to the box centre, where the pancake forms.
    const double lo = centre[0] - 0.5 * dx[0] - 0.5, hi = centre[0] + 0.5 * dx[0] - 0.5;
    const double q_lo = pancake_.eulerian(lo, a_).q, q_hi = pancake_.eulerian(hi, a_).q;
    const double k = 2.0 * std::numbers::pi;
    GasState s;
    s.density = (q_hi - q_lo) / dx[0];
    const double momentum = velocity_factor_ * amplitude_ * (std::cos(k * q_hi) - std::cos(k * q_lo)) / (k * k) / dx[0];
    s.velocity = {momentum / s.density, 0.0, 0.0};
    s.pressure = (gamma_ - 1.0) * s.density * e_mean_ * std::pow(s.density, gamma_ - 1.0);
    return s;
  }

 private:
  static const CosmologyContext& require(const ProblemContext& c) {
    if (!c.cosmology) c.params.fail("cosmology.enabled", "the Zel'dovich pancake is cosmological: set cosmology.enabled = true");
    return *c.cosmology;
  }

  cosmology::ZeldovichPancake pancake_;
  double a_ = 1, amplitude_ = 0, velocity_factor_ = 0, gamma_ = 5.0 / 3.0, e_mean_ = 0;
};

const RegisterProblem registration({
    "zeldovich",
    "Zel'dovich pancake: a plane-wave collapse in an expanding box with its caustic at z_c (Anninos et al. 1994)",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "caustic_redshift", ParamType::Real, ParamValue{1.0}, "redshift of the caustic at the box centre", -1,
                 {}, check_at_least(0.0)});
      s.declare({p + "initial_temperature", ParamType::Real, ParamValue{100.0},
                 "gas temperature at the mean density at the initial redshift [K] (the gas is on one adiabat)", -1, {},
                 check_greater(0.0)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<Zeldovich>(c); },
});

}  // namespace
}  // namespace strata
