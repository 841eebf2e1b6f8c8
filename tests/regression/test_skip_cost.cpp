// No hidden work in 1D: a whole 1D run (time step, ghost fill, sweeps, state checks) costs per
// cell update at most 1.5× one bare x sweep of the same 1D patch (the sweep_1d benchmark of
// tests/perf). Both are timed in the same process by the thread's CPU clock (time spent
// descheduled by other processes does not count), interleaved in short bursts, and the fastest
// burst of each compared: load from other processes only ever adds time, so the minimum is the
// estimate of the cost itself. ctest runs it alone (RUN_SERIAL), so that no other test shares the
// caches. (A 3D set-up with one cell in y and z is the same run: the
// dimensionality comes from domain.root_dims, so there is no separate 3D path to compare.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ctime>

#include "run_problem.hpp"

using namespace strata;

namespace {
double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double fastest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
}  // namespace

TEST(SkipCost, GivenSodIn1D_ThenTheCostPerCellUpdateIsWithin1Point5TimesTheBareSweep) {
  const Index n = 16384;
  const int cycles = 10, bursts = 15;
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
  for (int rep = 0; rep < bursts; ++rep) {
    double t0 = thread_seconds();
    for (int c2 = 0; c2 < cycles; ++c2) sim.step();
    run.push_back((thread_seconds() - t0) / (double(cycles) * double(n)));
    t0 = thread_seconds();
    for (int c2 = 0; c2 < cycles; ++c2) solver.advance(u, order, 1, dt, {1.0 / double(n), 1.0, 1.0}, scratch);
    bare.push_back((thread_seconds() - t0) / (double(cycles) * double(n)));
  }
  const double ratio = fastest(run) / fastest(bare);
  std::printf("1D Sod, %lld cells: whole run %.3g ns per cell update, bare sweep %.3g ns (ratio %.2f)\n",
              (long long)n, 1e9 * fastest(run), 1e9 * fastest(bare), ratio);
  EXPECT_LE(ratio, 1.5);
}
