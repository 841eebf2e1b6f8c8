// Two point masses on a circular orbit about their centre of mass, isolated boundaries: the
// classic check of a particle-mesh integrator's energy and momentum conservation (Hockney &
// Eastwood 1988, ch. 7). Masses m1 = m and m2 = q m (M = m1 + m2) at x_c + (m2/M) d e_x and
// x_c − (m1/M) d e_x, velocities (m2/M) v e_y and −(m1/M) v e_y with v = sqrt(G M / d), period
// T = 2π d / v; for equal masses v_i = sqrt(G m / (2 d)) and T = π d / v_i. The gas is a uniform background that by default
// neither gravitates nor feels gravity (gravity.gas = false in the problem file).
#include <cmath>
#include <numbers>

#include "strata/problems/problem.hpp"

namespace strata {
namespace {

class TwoBody final : public Problem {
 public:
  explicit TwoBody(const ProblemContext& c) {
    const std::string p = "problem.two_body.";
    mass_ = c.params.get_real(p + "mass");
    ratio_ = c.params.get_real(p + "mass_ratio");
    separation_ = c.params.get_real(p + "separation");
    density_ = c.params.get_real(p + "gas_density");
    pressure_ = c.params.get_real(p + "gas_pressure");
    const auto centre = c.params.get_real_list(p + "centre");
    for (std::size_t d = 0; d < 3; ++d) centre_[d] = centre[d];
    G_ = c.params.get_real("gravity.gravitational_constant");
    if (!c.geometry.active(0) || !c.geometry.active(1)) c.params.fail("domain.root_dims", "two_body orbits in x-y: needs 2D or 3D");
    for (double share : {ratio_ / (1.0 + ratio_), -1.0 / (1.0 + ratio_)}) {
      const double x = centre_[0] + share * separation_;
      if (!(x > c.geometry.lo[0] && x < c.geometry.hi[0])) c.params.fail(p + "separation", "a particle lies outside the domain");
    }
  }

  GasState state(const std::array<double, 3>&, const std::array<double, 3>&) const override {
    GasState s;
    s.density = density_;
    s.pressure = pressure_;
    return s;
  }

  void particles(std::vector<ParticleInit>& out) const override {
    const double m1 = mass_, m2 = ratio_ * mass_, total = m1 + m2;
    const double v = std::sqrt(G_ * total / separation_);
    for (int n = 0; n < 2; ++n) {
      const double share = n == 0 ? m2 / total : -m1 / total;
      ParticleInit q;
      q.id = n;
      q.mass = n == 0 ? m1 : m2;
      q.position = centre_;
      q.position[0] += share * separation_;
      q.velocity = {0.0, share * v, 0.0};
      out.push_back(q);
    }
  }

 private:
  double mass_ = 0.5, ratio_ = 1.0, separation_ = 0.5, density_ = 1, pressure_ = 0.01, G_ = 1;
  std::array<double, 3> centre_{0.5, 0.5, 0.5};
};

const RegisterProblem registration({
    "two_body",
    "two particles on a circular orbit (isolated gravity): energy and momentum conservation of the leapfrog",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "mass", ParamType::Real, ParamValue{0.5}, "mass of the first particle", -1, {}, check_greater(0.0)});
      s.declare({p + "mass_ratio", ParamType::Real, ParamValue{1.0}, "mass of the second particle over the first", -1, {},
                 check_greater(0.0)});
      s.declare({p + "separation", ParamType::Real, ParamValue{0.5}, "distance between the particles", -1, {},
                 check_greater(0.0)});
      s.declare({p + "centre", ParamType::RealList, ParamValue{std::vector<double>{0.5, 0.5, 0.5}},
                 "centre of mass (at rest)", 3, {}, {}});
      s.declare({p + "gas_density", ParamType::Real, ParamValue{1.0}, "density of the uniform background gas", -1, {},
                 check_greater(0.0)});
      s.declare({p + "gas_pressure", ParamType::Real, ParamValue{0.01}, "pressure of the background gas", -1, {},
                 check_greater(0.0)});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<TwoBody>(c); },
});

}  // namespace
}  // namespace strata
