// Sedov-Taylor blast in 3D against the similarity solution (Sedov 1959; our own ξ0 from the
// similarity ODEs): shock radius at its measured error (+3%) at 64³ (and 128³, slow), total energy
// conserved.
#include <gtest/gtest.h>

#include <cmath>

#include "run_problem.hpp"
#include "strata/problems/sedov_taylor.hpp"

using namespace strata;

namespace {

// Radius of the maximum of the angle-averaged density: bins of Δx/4 in r, the peak bin refined by
// the parabola through it and its neighbours.
double density_peak_radius(const Simulation& sim) {
  const Level& level = sim.root();
  const double dx = level.dx(0), width = 0.25 * dx;
  const std::size_t nbins = static_cast<std::size_t>(0.9 / width);
  std::vector<double> sum(nbins, 0.0), count(nbins, 0.0);
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      const double x = level.centre(0, i), y = level.centre(1, j), z = level.centre(2, k);
      const std::size_t b = static_cast<std::size_t>(std::sqrt(x * x + y * y + z * z) / width);
      if (b >= nbins) return;
      sum[b] += level.data(p)(hydro::kDensity, i, j, k);
      count[b] += 1;
    });
  Comm::world().sum(sum);
  Comm::world().sum(count);
  std::size_t peak = 1;
  for (std::size_t b = 1; b + 1 < nbins; ++b)
    if (count[b] > 0 && sum[b] / count[b] > sum[peak] / std::max(count[peak], 1.0)) peak = b;
  const double a = sum[peak - 1] / count[peak - 1], c = sum[peak] / count[peak], e = sum[peak + 1] / count[peak + 1];
  const double offset = 0.5 * (a - e) / (a - 2 * c + e);
  return (double(peak) + 0.5 + offset) * width;
}

// `measured`: the shock radius's relative error measured at this resolution (docs/accuracy.md); the
// limit is its size + 3% (deterministic runs; the margin absorbs changes of compiler or platform).
void check_sedov(int n, double measured_error) {
  const std::string dims = "domain.root_dims=[" + std::to_string(n) + ", " + std::to_string(n) + ", " + std::to_string(n) + "]";
  Params params = load_parameters(test::problem_path("problems/hydro/sedov3d.toml"),
                                  {dims, "output.dir=\"" + test::temp_output("sedov0") + "\""});
  const Totals start = Simulation(params, Comm::world()).totals();
  auto sim = test::run_problem("problems/hydro/sedov3d.toml", {dims}, "sedov");
  const Totals end = sim->totals();
  const double gamma = params.get_real("hydro.gamma");
  const sedov_taylor::Blast blast(gamma, 3);
  const double exact = blast.shock_radius(params.get_real("problem.sedov.energy"),
                                          params.get_real("problem.sedov.density"), sim->time());
  const double measured = density_peak_radius(*sim);
  const double energy = std::fabs(end.energy - start.energy) / start.energy;
  std::printf("Sedov 3D %d^3 t=%.3f: shock radius %.6f, exact %.6f (%+.4f%%); energy change %.2e\n", n, sim->time(),
              measured, exact, 100 * (measured / exact - 1), energy);
  EXPECT_LE(std::fabs(measured / exact - 1), std::fabs(measured_error) * 1.03) << "measured " << measured_error;
  EXPECT_LE(energy, 1e-12);
}

}  // namespace

TEST(Sedov, Given64Cubed_ThenTheShockRadiusIsAtItsMeasuredErrorAndEnergyIsConserved) { check_sedov(64, -6.745e-3); }

TEST(SedovSlow, Given128Cubed_ThenTheShockRadiusIsAtItsMeasuredErrorAndEnergyIsConserved) { check_sedov(128, -7.313e-3); }
