// Cells updated per second of one directional sweep and of a full split 3D step, per
// reconstruction and Riemann solver, on one patch with its ghost zones (no MPI, no I/O).
#include <benchmark/benchmark.h>
#include <mpi.h>

#include <cmath>
#include <stdexcept>

#include "strata/hydro/hydro.hpp"

using namespace strata;
using namespace strata::hydro;

namespace {

const char* kRecon[] = {"pcm", "plm", "ppm"};
const char* kRiemann[] = {"hll", "hllc", "two_shock", "exact"};

bool make_config(int r, int s, HydroConfig& c) {
  try {
    c.reconstruction = reconstruction_from_string(kRecon[r]);
    c.riemann = riemann_from_string(kRiemann[s]);
  } catch (const std::invalid_argument&) {
    return false;
  }
  c.gamma = 5.0 / 3.0;
  return true;
}

// A smooth, non-trivial state (every cell differs; subsonic flow) filled over the grown box.
void fill(FieldSet& u, double gamma) {
  for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
    const double x = 0.05 * double(i), y = 0.07 * double(j), z = 0.03 * double(k);
    const double d = 1.0 + 0.3 * std::sin(x + y) * std::cos(z);
    const double vx = 0.2 * std::cos(y), vy = 0.1 * std::sin(z), vz = 0.15 * std::cos(x);
    const double p = 1.0 + 0.2 * std::cos(x - z);
    u(kDensity, i, j, k) = d;
    u(kMomentumX, i, j, k) = d * vx;
    u(kMomentumY, i, j, k) = d * vy;
    u(kMomentumZ, i, j, k) = d * vz;
    u(kEnergy, i, j, k) = p / (gamma - 1.0) + 0.5 * d * (vx * vx + vy * vy + vz * vz);
  });
}

// `ndirs` sweeps per iteration on one patch of n cells per used dimension (`dims` of them): 1 for
// a single x sweep, 3 for a full split 3D step (dt tiny, so the state barely changes between
// iterations). In 1D the patch has ghost zones along x only, as a 1D run's patches.
void advance_patch(benchmark::State& state, int ndirs, int dims) {
  HydroConfig c;
  if (!make_config(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)), c)) {
    state.SkipWithError("combination not available");
    return;
  }
  const Index n = state.range(0);
  const HydroSolver solver(c);
  const Index m = dims == 3 ? n : 1;
  const Index g = solver.ghosts();
  FieldSet u(Box{{0, 0, 0}, {n - 1, m - 1, m - 1}}, dims == 3 ? IntVect::uniform(g) : IntVect{g, 0, 0},
             c.fields.num_fields());
  fill(u, c.gamma);
  SweepScratch scratch;
  const std::array<int, 3> order{0, 1, 2};
  for (auto _ : state) {
    solver.advance(u, order, ndirs, 1e-9, {1.0, 1.0, 1.0}, scratch);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n * m * m);
  state.SetLabel(std::string(kRecon[state.range(1)]) + "+" + kRiemann[state.range(2)]);
}

void sweep_x(benchmark::State& state) { advance_patch(state, 1, 3); }
void step_3d(benchmark::State& state) { advance_patch(state, 3, 3); }
// One x sweep of a 1D patch: the bar for the cost per cell update of a whole 1D run
// (regression_skip_cost).
void sweep_1d(benchmark::State& state) { advance_patch(state, 1, 1); }

void combinations(benchmark::internal::Benchmark* b) {
  for (int n : {32, 64, 128})
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 4; ++s) b->Args({n, r, s});
  b->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(sweep_x)->Apply(combinations);
BENCHMARK(sweep_1d)->Args({4096, 2, 1})->Args({65536, 2, 1})->Unit(benchmark::kMicrosecond);
BENCHMARK(step_3d)->Apply(combinations);

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  MPI_Finalize();
  return 0;
}
