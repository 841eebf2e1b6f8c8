// No hidden work in 1D: a whole 1D run (time step, ghost fill, sweeps, state checks) costs per
// cell update at most 1.5× one bare x sweep of the same 1D patch (the sweep_1d benchmark of
// tests/perf). Both are timed in the same process, interleaved, and the medians compared, so the
// ratio holds on a loaded machine. (A 3D set-up with one cell in y and z is the same run: the
// dimensionality comes from domain.root_dims, so there is no separate 3D path to compare.)
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "run_problem.hpp"

using namespace strata;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

TEST(SkipCost, GivenSodIn1D_ThenTheCostPerCellUpdateIsWithin1Point5TimesTheBareSweep) {
  const Index n = 16384;
  const int cycles = 40;
  Params params = load_parameters(test::problem_path("problems/hydro/sod.toml"),
                                  {"domain.root_dims=[" + std::to_string(n) + ", 1, 1]", "output.progress_interval=0",
                                   "time.stop_time=10", "output.dir=\"" + test::temp_output("skip_cost") + "\""});
  Simulation sim(params, Comm::world());
  ASSERT_EQ(sim.root().num_patches(), n / 64);  // tiles of mesh.max_patch_size, as any run

  // The bare sweep: one patch of n cells, PPM + HLLC as the run, ghost zones along x only.
  hydro::HydroConfig c;
  c.gamma = 1.4;
  c.reconstruction = hydro::Reconstruction::PPM;
  c.riemann = hydro::RiemannSolver::HLLC;
  const hydro::HydroSolver solver(c);
  FieldSet u(Box{{0, 0, 0}, {n - 1, 0, 0}}, IntVect{solver.ghosts(), 0, 0}, c.fields.num_fields());
  for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
    const double x = (double(i) + 0.5) / double(n);
    const double rho = x < 0.5 ? 1.0 : 0.125, p = x < 0.5 ? 1.0 : 0.1;
    u(hydro::kDensity, i, j, k) = rho;
    u(hydro::kEnergy, i, j, k) = p / 0.4;
  });
  hydro::SweepScratch scratch;
  const std::array<int, 3> order{0, 1, 2};
  const double dt = 0.5 / (double(n) * 2.0);

  std::vector<double> run, bare;
  for (int rep = 0; rep < 5; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    for (int c2 = 0; c2 < cycles; ++c2) sim.step();
    run.push_back(seconds_since(t0) / (double(cycles) * double(n)));
    t0 = std::chrono::steady_clock::now();
    for (int c2 = 0; c2 < cycles; ++c2) solver.advance(u, order, 1, dt, {1.0 / double(n), 1.0, 1.0}, scratch);
    bare.push_back(seconds_since(t0) / (double(cycles) * double(n)));
  }
  const double ratio = median(run) / median(bare);
  std::printf("1D Sod, %lld cells: whole run %.3g ns per cell update, bare sweep %.3g ns (ratio %.2f)\n",
              (long long)n, 1e9 * median(run), 1e9 * median(bare), ratio);
  EXPECT_LE(ratio, 1.5);
}
