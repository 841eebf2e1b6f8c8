// Timings of the Poisson solvers (figures for docs/performance.md, not a timed test):
//  - the root FFT solve (PoissonFFT::solve: redistribution, transforms, Green's function) at 64³
//    and 128³ against a bare FFTW forward + inverse of the same grid with the same plan flags;
//  - the level multigrid solve of a 64³ level (8 patches of 32³) of a Gaussian with analytic
//    Dirichlet ghosts: set-up time, solve time, iterations, time per cell and iteration, for
//    PCG+PFMG and for PFMG alone.
// Usage: perf_gravity [repetitions]   (mpirun -n N perf_gravity for the parallel figures)
#include <fftw3-mpi.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <utility>
#include <vector>

#include "strata/gravity/poisson_fft.hpp"
#include "strata/gravity/poisson_mg.hpp"
#include "strata/mesh/hierarchy.hpp"

using namespace strata;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

template <class F>
double median_time(int reps, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = now();
    f();
    MPI_Barrier(MPI_COMM_WORLD);
    t.push_back(now() - t0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

Geometry cube(Index n, Boundary b) {
  Geometry g;
  g.root_dims = IntVect::uniform(n);
  for (auto& face : g.boundary) face = {b, b};
  return g;
}

// A bare FFTW MPI forward + inverse of an n³ real grid, in place, with PoissonFFT's plan flags.
struct BareFFT {
  fftw_plan fwd = nullptr, bwd = nullptr;
  double* data = nullptr;
  explicit BareFFT(Index n) {
    const ptrdiff_t N = static_cast<ptrdiff_t>(n);
    ptrdiff_t ln0, s0, ln1, s1;
    const ptrdiff_t alloc = fftw_mpi_local_size_3d_transposed(N, N, N / 2 + 1, MPI_COMM_WORLD, &ln0, &s0, &ln1, &s1);
    data = fftw_alloc_real(static_cast<std::size_t>(2 * std::max<ptrdiff_t>(alloc, 1)));
    auto* c = reinterpret_cast<fftw_complex*>(data);
    fwd = fftw_mpi_plan_dft_r2c_3d(N, N, N, data, c, MPI_COMM_WORLD, FFTW_ESTIMATE | FFTW_MPI_TRANSPOSED_OUT);
    bwd = fftw_mpi_plan_dft_c2r_3d(N, N, N, c, data, MPI_COMM_WORLD, FFTW_ESTIMATE | FFTW_MPI_TRANSPOSED_IN);
    for (ptrdiff_t i = 0; i < 2 * alloc; ++i) data[i] = std::sin(0.001 * double(i));
  }
  ~BareFFT() {
    fftw_destroy_plan(fwd);
    fftw_destroy_plan(bwd);
    fftw_free(data);
  }
  void run() {
    fftw_execute(fwd);
    fftw_execute(bwd);
  }
};

// The root FFT solve of an n³ level tiled by 32³ patches.
struct StrataFFT {
  Hierarchy h;
  std::vector<const FieldSet*> rhs;
  std::vector<FieldSet*> phi;
  std::unique_ptr<PoissonFFT> fft;
  StrataFFT(Index n, PoissonFFT::Boundaries b)
      : h(cube(n, b == PoissonFFT::Boundaries::Periodic ? Boundary::Periodic : Boundary::Outflow), 2,
          {{"rhs", -1}, {"phi", -1}}, 1, tile_box(Box{IntVect::uniform(0), IntVect::uniform(n - 1)}, 32, 8)) {
    Level& root = h.level(0);
    for (int p : root.local_patches()) {
      FieldSet& u = root.data(p);
      for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
        u(0, i, j, k) = std::sin(2 * std::numbers::pi * (double(i) + 0.5) / double(n)) * std::cos(0.3 * double(j + k));
      });
      rhs.push_back(&u);
      phi.push_back(&u);
    }
    fft = std::make_unique<PoissonFFT>(root, b);
  }
  void run() { fft->solve(rhs, 0, phi, 1); }
};

// Median times of a and b, timed alternately (the machine's load drifts; both see the same).
template <class A, class B>
std::pair<double, double> alternate(int reps, A& a, B& b) {
  std::vector<double> ta, tb;
  for (int r = 0; r < reps; ++r) {
    ta.push_back(median_time(1, [&] { a.run(); }));
    tb.push_back(median_time(1, [&] { b.run(); }));
  }
  std::sort(ta.begin(), ta.end());
  std::sort(tb.begin(), tb.end());
  return {ta[ta.size() / 2], tb[tb.size() / 2]};
}

void multigrid(PoissonMGOptions::Solver solver, int reps, bool print) {
  // Level 1 of a periodic 64³ root covering its central half: 64³ fine cells in 8 patches of 32³.
  const Geometry g = cube(64, Boundary::Periodic);
  Hierarchy h(g, 2, {{"rhs", -1}, {"phi", -1}}, 1, tile_box(g.root_box(), 32, 8));
  std::vector<Box> boxes;
  for (const Box& b : tile_box(Box{IntVect::uniform(0), IntVect::uniform(63)}, 32, 8))
    boxes.push_back(b.shifted(IntVect::uniform(32)));
  h.set_level(1, h.make_level(1, boxes));
  Level& level = h.level(1);
  const double sigma = 0.1;
  auto r_of = [&](Index i, Index j, Index k) {
    const double x = level.centre(0, i) - 0.5, y = level.centre(1, j) - 0.5, z = level.centre(2, k) - 0.5;
    return std::sqrt(x * x + y * y + z * z);
  };
  std::vector<const FieldSet*> rhs;
  std::vector<FieldSet*> phi;
  auto reset = [&] {
    for (int p : level.local_patches()) {
      FieldSet& u = level.data(p);
      for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
        const double r = r_of(i, j, k), s = r / sigma;
        u(0, i, j, k) =
            4 * std::numbers::pi * std::exp(-0.5 * s * s) / std::pow(2 * std::numbers::pi * sigma * sigma, 1.5);
        u(1, i, j, k) = u.interior().contains(IntVect{i, j, k}) ? 0.0 : -std::erf(r / (std::sqrt(2.0) * sigma)) / r;
      });
    }
  };
  for (int p : level.local_patches()) {
    rhs.push_back(&level.data(p));
    phi.push_back(&level.data(p));
  }
  reset();
  PoissonMGOptions options;
  options.solver = solver;
  options.tolerance = 1e-10;
  options.max_iterations = 200;
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = now();
  PoissonMG mg(level, options);
  MPI_Barrier(MPI_COMM_WORLD);
  const double setup = now() - t0;
  PoissonMGResult result;
  const double t = median_time(reps, [&] {
    reset();
    result = mg.solve(rhs, 0, phi, 1);
  });
  // reset() is part of the timed region; time it alone and subtract.
  const double t_reset = median_time(reps, reset);
  const double solve = t - t_reset;
  if (print)
    std::printf(
        "multigrid 64^3 level (8 patches), %-9s: set-up %.3f s, solve %.3f s, %d iterations, residual %.1e, "
        "%.1f ns per cell per iteration\n",
        solver == PoissonMGOptions::Solver::Pfmg ? "PFMG" : "PCG+PFMG", setup, solve, result.iterations,
        result.relative_residual, 1e9 * solve / (double(level.cells()) * std::max(result.iterations, 1)));
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  fftw_mpi_init();
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const int reps = argc > 1 ? std::atoi(argv[1]) : 5;
  if (rank == 0) std::printf("perf_gravity: %d rank(s), median of %d repetitions\n", size, reps);
  for (Index n : {Index(64), Index(128)}) {
    BareFFT bare(n);
    StrataFFT periodic(n, PoissonFFT::Boundaries::Periodic);
    const auto [t_bare, t_solve] = alternate(reps, bare, periodic);
    if (rank == 0)
      std::printf("FFT %lld^3: bare FFTW r2c+c2r %.4f s, PoissonFFT periodic solve %.4f s (%.2fx)\n",
                  static_cast<long long>(n), t_bare, t_solve, t_solve / t_bare);
  }
  {
    BareFFT bare(128);
    StrataFFT isolated(64, PoissonFFT::Boundaries::Isolated);
    const auto [t_bare, t_solve] = alternate(reps, bare, isolated);
    if (rank == 0)
      std::printf("FFT isolated 64^3 (padded to 128^3): PoissonFFT solve %.4f s, bare 128^3 r2c+c2r %.4f s (%.2fx)\n",
                  t_solve, t_bare, t_solve / t_bare);
  }
  multigrid(PoissonMGOptions::Solver::PcgPfmg, reps, rank == 0);
  multigrid(PoissonMGOptions::Solver::Pfmg, reps, rank == 0);
  MPI_Finalize();
  return 0;
}
