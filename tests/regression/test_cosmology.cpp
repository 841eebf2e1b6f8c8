// Comoving evolution against analytic answers: uniform gas in an expanding box (T ∝ a⁻², v ∝ 1/a
// from the expansion terms alone) and the Zel'dovich pancake (exact before its caustic; after it,
// positive temperatures and shocks that converge with resolution).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "run_problem.hpp"
#include "strata/cosmology/zeldovich.hpp"
#include "strata/hydro/fields.hpp"

using namespace strata;

namespace {

// Specific internal energy and velocity of every root cell, in cell order (one rank's patches;
// the tests run on one rank).
struct Profile {
  std::vector<double> x, density, velocity, energy;
};

Profile root_profile(const Simulation& sim) {
  const Level& root = sim.root();
  const hydro::FieldMap fields = [&] {
    hydro::FieldMap f;
    f.dual_energy = sim.params().get_bool("hydro.dual_energy");
    return f;
  }();
  Profile out;
  for (int p = 0; p < root.num_patches(); ++p) {
    const FieldSet& u = root.data(p);
    for_each_cell(root.box(p), [&](Index i, Index j, Index k) {
      const double rho = u(hydro::kDensity, i, j, k);
      out.x.push_back(root.centre(0, i));
      out.density.push_back(rho);
      out.velocity.push_back(u(hydro::kMomentumX, i, j, k) / rho);
      out.energy.push_back(u(fields.internal_energy(), i, j, k) / rho);
    });
  }
  return out;
}

double temperature(const Simulation& sim, double e) {
  return sim.cosmology()->units.temperature(e, sim.params().get_real("hydro.gamma"), sim.cosmology()->mean_molecular_weight);
}

}  // namespace

TEST(AdiabaticExpansion, TemperatureFallsAsAToTheMinusTwoAndVelocityAsOneOverA) {
  for (const char* z_stop : {"10.0", "0.0"}) {
    auto sim = test::run_problem("problems/cosmology/adiabatic_expansion.toml",
                                 {"domain.root_dims=[8,8,8]", std::string("time.stop_redshift=") + z_stop, "output.redshifts=[]"},
                                 std::string("adiabatic_") + z_stop);
    const double ai = sim->cosmology()->initial_scale_factor, a = sim->scale_factor();
    EXPECT_NEAR(1.0 / a - 1.0, std::stod(z_stop), 1e-12);
    const double t0 = sim->params().get_real("problem.adiabatic_expansion.temperature");
    const double v0 = sim->params().get_real("problem.adiabatic_expansion.velocity_kms") * 1e5 / sim->cosmology()->units.velocity;
    const Profile p = root_profile(*sim);
    double t_err = 0, v_err = 0, transverse = 0;
    for (std::size_t n = 0; n < p.x.size(); ++n) {
      t_err = std::max(t_err, std::fabs(temperature(*sim, p.energy[n]) / (t0 * (ai / a) * (ai / a)) - 1.0));
      v_err = std::max(v_err, std::fabs(p.velocity[n] / (v0 * ai / a) - 1.0));
    }
    const Level& root = sim->root();
    for (int q = 0; q < root.num_patches(); ++q)
      for_each_cell(root.box(q), [&](Index i, Index j, Index k) {
        transverse = std::max({transverse, std::fabs(root.data(q)(hydro::kMomentumY, i, j, k)),
                               std::fabs(root.data(q)(hydro::kMomentumZ, i, j, k))});
      });
    std::printf("adiabatic expansion to z = %s (%lld steps): T/(T_i (a_i/a)^2) - 1 = %.3e, v/(v_i a_i/a) - 1 = %.3e\n", z_stop,
                sim->cycle(), t_err, v_err);
    // Round-off accumulated over the steps, measured 9.597e-13 / 2.229e-12 (T) and 1.554e-15 / 1.443e-15 (v) at
    // z = 10 / 0: limits of 1.5x the measured values (a round-off sum moves by tens of percent between
    // compilers, an error of the expansion terms by orders of magnitude).
    const bool z10 = std::string(z_stop) == "10.0";
    EXPECT_LT(t_err, 1.5 * (z10 ? 9.597e-13 : 2.229e-12));
    EXPECT_LT(v_err, 1.5 * (z10 ? 1.554e-15 : 1.443e-15));
    EXPECT_EQ(transverse, 0.0);
  }
}

namespace {
struct PancakeErrors {
  double density = 0, velocity = 0, temperature = 0;  // L1 relative to the mean |analytic|
};

// Against the exact cell averages of the pancake (cosmology/zeldovich.hpp; the generator's formulae).
PancakeErrors pancake_errors(const Simulation& sim) {
  const CosmologyContext& c = *sim.cosmology();
  const double a = sim.scale_factor(), ai = c.initial_scale_factor;
  const cosmology::ZeldovichPancake pancake(c.model, 1.0, 1.0 / (1.0 + sim.params().get_real("problem.zeldovich.caustic_redshift")));
  const double amp = pancake.amplitude(a), factor = cosmology::zeldovich_velocity_factor(c.model, a) * c.units.hubble0;
  const double k = 2.0 * std::numbers::pi, dx = sim.root().dx(0);
  const double t0 = sim.params().get_real("problem.zeldovich.initial_temperature");
  const Profile p = root_profile(sim);
  double sum[3] = {0, 0, 0}, norm[3] = {0, 0, 0};
  for (std::size_t n = 0; n < p.x.size(); ++n) {
    const double q_lo = pancake.eulerian(p.x[n] - 0.5 * dx - 0.5, a).q, q_hi = pancake.eulerian(p.x[n] + 0.5 * dx - 0.5, a).q;
    const double rho = (q_hi - q_lo) / dx;
    const double v = factor * amp * (std::cos(k * q_hi) - std::cos(k * q_lo)) / (k * k) / dx / rho;
    const double t = t0 * std::pow(rho, 2.0 / 3.0) * (ai / a) * (ai / a);
    const double got[3] = {p.density[n], p.velocity[n], temperature(sim, p.energy[n])};
    const double want[3] = {rho, v, t};
    for (int f = 0; f < 3; ++f) {
      sum[f] += std::fabs(got[f] - want[f]);
      norm[f] += std::fabs(want[f]);
    }
  }
  return {sum[0] / norm[0], sum[1] / norm[1], sum[2] / norm[2]};
}
}  // namespace

// The measured L1 of density, velocity and temperature at z = 2 (docs/accuracy.md), 256 and 1024 cells.
constexpr double kMargin = 0.03;
constexpr double kPancake256[3] = {3.0012e-4, 7.5590e-5, 2.0324e-3};
constexpr double kPancake1024[3] = {6.1715e-5, 1.9232e-5, 6.9067e-4};

TEST(Zeldovich, BeforeTheCausticDensityAndVelocityFollowTheExactSolution) {
  auto sim = test::run_problem("problems/cosmology/zeldovich.toml", {"time.stop_redshift=2.0", "output.redshifts=[]"},
                               "zeldovich_z2");
  const PancakeErrors e = pancake_errors(*sim);
  std::printf("Zel'dovich pancake, 256 cells, z = 2 (A = 2/3): L1 density %.4e, velocity %.4e, temperature %.4e\n",
              e.density, e.velocity, e.temperature);
  // Limits: the measured values + 3% (deterministic runs; the margin absorbs changes of compiler or platform).
  EXPECT_LT(e.density, kPancake256[0] * (1 + kMargin));
  EXPECT_LT(e.velocity, kPancake256[1] * (1 + kMargin));
  EXPECT_LT(e.temperature, kPancake256[2] * (1 + kMargin));
  // Four times finer: density and velocity converge.
  auto fine = test::run_problem("problems/cosmology/zeldovich.toml",
                                {"time.stop_redshift=2.0", "output.redshifts=[]", "domain.root_dims=[1024,1,1]"}, "zeldovich_z2_fine");
  const PancakeErrors f = pancake_errors(*fine);
  std::printf("Zel'dovich pancake, 1024 cells, z = 2: L1 density %.4e, velocity %.4e, temperature %.4e\n", f.density,
              f.velocity, f.temperature);
  EXPECT_LT(f.velocity, 0.5 * e.velocity);
  EXPECT_LT(f.density, e.density);
  EXPECT_LT(f.density, kPancake1024[0] * (1 + kMargin));
  EXPECT_LT(f.velocity, kPancake1024[1] * (1 + kMargin));
  EXPECT_LT(f.temperature, kPancake1024[2] * (1 + kMargin));
}

TEST(Zeldovich, AfterTheCausticTemperaturesStayPositiveAndTheShocksConverge) {
  // The shocked region: cells hotter than 10^4 K (the infalling gas is below 100 K); its width, and
  // the mean density of the central comoving Mpc/h.
  std::vector<double> width, centre;
  for (int cells : {256, 512, 1024}) {
    auto sim = test::run_problem("problems/cosmology/zeldovich.toml",
                                 {"output.redshifts=[]", "domain.root_dims=[" + std::to_string(cells) + ",1,1]"},
                                 "zeldovich_z0_" + std::to_string(cells));
    EXPECT_NEAR(1.0 / sim->scale_factor() - 1.0, 0.0, 1e-12);
    const Profile p = root_profile(*sim);
    double lo = 1, hi = 0, mass = 0, t_min = HUGE_VAL;
    int inside = 0;
    for (std::size_t n = 0; n < p.x.size(); ++n) {
      const double t = temperature(*sim, p.energy[n]);
      ASSERT_TRUE(std::isfinite(t) && std::isfinite(p.density[n]) && std::isfinite(p.velocity[n]));
      t_min = std::min(t_min, t);
      if (t > 1e4) {
        lo = std::min(lo, p.x[n]);
        hi = std::max(hi, p.x[n]);
      }
      if (std::fabs(p.x[n] - 0.5) < 0.5 / 64.0) {
        mass += p.density[n];
        ++inside;
      }
    }
    EXPECT_GT(t_min, 0.0);
    const double box = sim->cosmology()->box_mpc_h;
    width.push_back((hi - lo) * box);
    centre.push_back(mass / inside);
    std::printf("Zel'dovich pancake at z = 0, %d cells: min T %.3g K, shocked width %.3f Mpc/h, central density %.2f\n", cells,
                t_min, width.back(), centre.back());
  }
  EXPECT_LT(std::fabs(width[2] - width[1]), 0.5 * std::fabs(width[1] - width[0]));
  EXPECT_LT(std::fabs(centre[2] - centre[1]), std::fabs(centre[1] - centre[0]));
}
