// The Poisson solvers do not depend on the rank count: the root FFT solve (periodic 1D, 2D and 3D,
// isolated 2D and 3D) and the level multigrid solve on 1, 2 and 4 ranks give the same potential to
// round-off (FFT) or to the solver tolerance (multigrid). Run alone this compares one rank with
// itself; ctest's mpi.poisson runs it under mpirun -n 2 and -n 4, where groups of 1, 2 (and 4)
// ranks each solve the same problem and compare with the one-rank answer computed on every rank.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <vector>

#include "strata/gravity/poisson_fft.hpp"
#include "strata/gravity/poisson_mg.hpp"
#include "strata/mesh/hierarchy.hpp"

using namespace strata;

namespace {

constexpr int kRhs = 0;
constexpr int kPhi = 1;

Geometry make_geometry(int dim, Index n, Boundary boundary) {
  Geometry g;
  g.root_dims = {n, dim >= 2 ? n : 1, dim >= 3 ? n : 1};
  for (auto& face : g.boundary) face = {boundary, boundary};
  return g;
}

// A source with many modes and no symmetry, deterministic in the cell centre.
double source(const std::array<double, 3>& x) {
  const double pi = std::numbers::pi;
  return std::sin(2 * pi * x[0] + 0.3) * std::cos(4 * pi * x[1] - 0.2) * std::sin(6 * pi * x[2] + 1.1) +
         0.5 * std::exp(-40.0 *
                        ((x[0] - 0.4) * (x[0] - 0.4) + (x[1] - 0.55) * (x[1] - 0.55) + (x[2] - 0.6) * (x[2] - 0.6)));
}

std::vector<const FieldSet*> const_sets(Level& level) {
  std::vector<const FieldSet*> v;
  for (int p : level.local_patches()) v.push_back(&level.data(p));
  return v;
}
std::vector<FieldSet*> sets(Level& level) {
  std::vector<FieldSet*> v;
  for (int p : level.local_patches()) v.push_back(&level.data(p));
  return v;
}

void fill_source(Level& level) {
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
      const std::array<double, 3> x{level.centre(0, i), level.centre(1, j), level.centre(2, k)};
      u(kRhs, i, j, k) = source(x);
      // φ: zero inside (the multigrid's initial guess), a smooth Dirichlet value in the ghosts.
      u(kPhi, i, j, k) = u.interior().contains(IntVect{i, j, k}) ? 0.0 : -0.1 * source(x);
    });
  }
}

// Solves the problem held by a hierarchy (its level 0 or 1).
using Solve = std::function<void(Hierarchy&)>;

std::unique_ptr<Hierarchy> build(const Geometry& g, Index max_patch, const std::vector<Box>& fine, const Comm& comm) {
  auto h = std::make_unique<Hierarchy>(g, 2, std::vector<FieldInfo>{{"rhs", -1}, {"phi", -1}}, 1,
                                       tile_box(g.root_box(), max_patch, 4), comm);
  if (!fine.empty()) h->set_level(1, h->make_level(1, fine));
  return h;
}

// Max over the world of |φ_group − φ_serial| / max |φ_serial| on the solved level, for every group
// size 1, 2, 4 that fits in the world.
void expect_rank_independent(const Geometry& g, Index max_patch, const std::vector<Box>& fine, const Solve& solve,
                             double tolerance, const char* what) {
  const Comm world = Comm::world();
  const int l = fine.empty() ? 0 : 1;
  auto serial = build(g, max_patch, fine, Comm(MPI_COMM_SELF));
  fill_source(serial->level(l));
  solve(*serial);
  for (int group = 1; group <= 4; group *= 2) {
    if (group > world.size()) break;
    MPI_Comm sub = MPI_COMM_NULL;
    MPI_Comm_split(world.raw(), world.rank() / group, world.rank(), &sub);
    int sub_size = 0;
    MPI_Comm_size(sub, &sub_size);
    double diff = 0.0, ref = 0.0;
    if (sub_size == group) {  // the last group may be short: it sits this round out
      auto h = build(g, max_patch, fine, Comm(sub));
      Level& level = h->level(l);
      fill_source(level);
      solve(*h);
      for (int p : level.local_patches())
        for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
          const double a = level.data(p)(kPhi, i, j, k), b = serial->level(l).data(p)(kPhi, i, j, k);
          diff = std::max(diff, std::abs(a - b));
          ref = std::max(ref, std::abs(b));
        });
    }
    diff = world.max(diff);
    ref = world.max(ref);
    if (world.root())
      std::printf("%s on %d rank(s): max relative difference from 1 rank %.2e\n", what, group, diff / ref);
    EXPECT_LE(diff, tolerance * ref) << what << " on " << group << " ranks";
    MPI_Comm_free(&sub);
  }
}

Solve fft_solve(PoissonFFT::Boundaries b) {
  return [b](Hierarchy& h) {
    Level& root = h.level(0);
    PoissonFFT fft(root, b);
    fft.solve(const_sets(root), kRhs, sets(root), kPhi);
  };
}

TEST(PoissonRanks, GivenAPeriodic3DSource_WhenSolvedByFFTOn1_2_4Ranks_ThenThePotentialsAgreeToRoundOff) {
  expect_rank_independent(make_geometry(3, 32, Boundary::Periodic), 12, {}, fft_solve(PoissonFFT::Boundaries::Periodic),
                          1e-12, "periodic FFT 32^3");
}

TEST(PoissonRanks, GivenAPeriodic2DSource_WhenSolvedByFFTOn1_2_4Ranks_ThenThePotentialsAgreeToRoundOff) {
  expect_rank_independent(make_geometry(2, 64, Boundary::Periodic), 24, {}, fft_solve(PoissonFFT::Boundaries::Periodic),
                          1e-12, "periodic FFT 64^2");
}

TEST(PoissonRanks, GivenAPeriodic1DSource_WhenSolvedByFFTOn1_2_4Ranks_ThenThePotentialsAgreeToRoundOff) {
  expect_rank_independent(make_geometry(1, 64, Boundary::Periodic), 16, {}, fft_solve(PoissonFFT::Boundaries::Periodic),
                          1e-12, "periodic FFT 64");
}

TEST(PoissonRanks, GivenAnIsolated2DSource_WhenSolvedByFFTOn1_2_4Ranks_ThenThePotentialsAgreeToRoundOff) {
  expect_rank_independent(make_geometry(2, 32, Boundary::Outflow), 8, {}, fft_solve(PoissonFFT::Boundaries::Isolated),
                          1e-12, "isolated FFT 32^2");
}

TEST(PoissonRanks, GivenAnIsolated3DSource_WhenSolvedByFFTOn1_2_4Ranks_ThenThePotentialsAgreeToRoundOff) {
  expect_rank_independent(make_geometry(3, 16, Boundary::Outflow), 8, {}, fft_solve(PoissonFFT::Boundaries::Isolated),
                          1e-12, "isolated FFT 16^3");
}

TEST(PoissonRanks, GivenALevelOfEightPatches_WhenSolvedByMultigridOn1_2_4Ranks_ThenThePotentialsAgreeToTolerance) {
  // Level 1 of a periodic 32³ root over its central half: 32³ cells in 8 patches of 16³.
  std::vector<Box> fine;
  for (const Box& b : tile_box(Box{IntVect::uniform(0), IntVect::uniform(31)}, 16, 4))
    fine.push_back(b.shifted(IntVect::uniform(16)));
  const Solve mg = [](Hierarchy& h) {
    Level& level = h.level(1);
    PoissonMGOptions options;
    options.tolerance = 1e-12;
    PoissonMG solver(level, options);
    const PoissonMGResult r = solver.solve(const_sets(level), kRhs, sets(level), kPhi);
    EXPECT_TRUE(r.converged) << r.relative_residual;
  };
  expect_rank_independent(make_geometry(3, 32, Boundary::Periodic), 16, fine, mg, 1e-9, "multigrid 32^3 level");
}

}  // namespace
