// Uniform gas in an expanding box: the check of the comoving expansion terms on their own. With
// no gradients the fluxes cancel and only the expansion sources of DESIGN.md §1 act:
//   ρv ∝ 1/a (peculiar velocities decay),  ρe ∝ a^(−3(γ−1)), so T ∝ a⁻² for γ = 5/3.
// The gas has the mean baryon density Ω_b/Ω_m (code units: mean matter density 1), temperature
// `temperature` at the initial redshift and an optional uniform peculiar velocity along x.
#include <cmath>

#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class AdiabaticExpansion final : public Problem {
 public:
  explicit AdiabaticExpansion(const ProblemContext& c) {
    if (!c.cosmology) c.params.fail("cosmology.enabled", "adiabatic_expansion is a cosmological test: set cosmology.enabled = true");
    const std::string p = "problem.adiabatic_expansion.";
    const CosmologyContext& cc = *c.cosmology;
    density_ = cc.model.omega_b() > 0.0 ? cc.model.omega_b() / cc.model.omega_m() : 1.0;
    const double e = cc.units.internal_energy(c.params.get_real(p + "temperature"), c.gamma, cc.mean_molecular_weight);
    pressure_ = (c.gamma - 1.0) * density_ * e;
    velocity_ = c.params.get_real(p + "velocity_kms") * 1e5 / cc.units.velocity;
  }

  GasState state(const std::array<double, 3>&, const std::array<double, 3>&) const override {
    GasState s;
    s.density = density_;
    s.velocity = {velocity_, 0.0, 0.0};
    s.pressure = pressure_;
    return s;
  }

 private:
  double density_ = 1, pressure_ = 1, velocity_ = 0;
};

const RegisterProblem registration({
    "adiabatic_expansion",
    "uniform gas in an expanding universe: T ∝ a^-2 and v ∝ 1/a from the comoving expansion terms alone",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "temperature", ParamType::Real, ParamValue{1000.0}, "gas temperature at the initial redshift [K]", -1,
                 {}, check_greater(0.0)});
      s.declare({p + "velocity_kms", ParamType::Real, ParamValue{0.0},
                 "uniform peculiar velocity along x at the initial redshift [km/s]", -1, {}, {}});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<AdiabaticExpansion>(c); },
});

}  // namespace
}  // namespace strata
