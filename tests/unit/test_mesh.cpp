// The root level as tiles over ranks, and the ghost fill: same-level copies, periodic images,
// outflow and reflecting faces, in 1D, 2D and 3D.
#include <gtest/gtest.h>

#include <cmath>

#include "strata/mesh/level.hpp"
#include "strata/parallel/distribution.hpp"

using namespace strata;

namespace {

Geometry make_geometry(IntVect dims, Boundary b) {
  Geometry g;
  g.root_dims = dims;
  for (auto& face : g.boundary) face = {b, b};
  return g;
}

// A value that identifies a cell of the domain and a field.
double tag(int f, Index i, Index j, Index k) { return 1e6 * f + 1e4 * double(k) + 1e2 * double(j) + double(i); }

Index wrap(Index i, Index n) { return ((i % n) + n) % n; }

}  // namespace

TEST(Tiling, GivenADomain_WhenTiled_ThenTilesCoverItExactlyWithinTheSizeLimit) {
  const Box domain{{0, 0, 0}, {99, 63, 0}};
  const auto tiles = tile_box(domain, 32, 4);
  Index cells = 0;
  for (const Box& t : tiles) {
    cells += t.cells();
    for (int d = 0; d < 2; ++d) {
      EXPECT_LE(t.length(d), 32);
      EXPECT_EQ(t.length(d) % 4, 0);
    }
    EXPECT_EQ(t.length(2), 1);
    for (const Box& u : tiles) {
      if (&u != &t) {
        EXPECT_FALSE(t.intersects(u));
      }
    }
  }
  EXPECT_EQ(cells, domain.cells());
}

TEST(Distribution, GivenEqualWork_WhenDistributed_ThenRanksGetContiguousEqualShares) {
  const auto tiles = tile_box(Box{{0, 0, 0}, {63, 63, 63}}, 16, 4);
  std::vector<double> w(tiles.size(), 1.0);
  const auto owner = distribute(tiles, w, 4);
  std::vector<int> count(4, 0);
  for (int o : owner) ++count[static_cast<std::size_t>(o)];
  for (int c : count) EXPECT_EQ(c, 16);
  // Along the curve the owners never decrease.
  const auto order = curve_order(tiles);
  for (std::size_t n = 1; n < order.size(); ++n)
    EXPECT_LE(owner[static_cast<std::size_t>(order[n - 1])], owner[static_cast<std::size_t>(order[n])]);
}

class GhostFill : public ::testing::TestWithParam<std::tuple<int, Index>> {};

TEST_P(GhostFill, GivenTaggedCells_WhenGhostsAreFilled_ThenEachGhostHoldsItsSourceCell) {
  const auto [dim, patch] = GetParam();
  const IntVect dims{12, dim >= 2 ? 8 : 1, dim >= 3 ? 8 : 1};
  for (Boundary b : {Boundary::Periodic, Boundary::Outflow, Boundary::Reflecting}) {
    const Geometry g = make_geometry(dims, b);
    const Comm comm = Comm::world();
    auto tiles = tile_box(g.root_box(), patch, 2);
    std::vector<double> w(tiles.size(), 1.0);
    auto owner = distribute(tiles, w, comm.size());
    Level level(g, 0, {1, 1, 1}, tiles, owner, g.ghosts(3), {{"a", -1}, {"vx", 0}, {"vy", 1}, {"vz", 2}}, comm);
    for (int p : level.local_patches()) {
      FieldSet& u = level.data(p);
      for (int f = 0; f < 4; ++f)
        for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
          u(f, i, j, k) = level.box(p).contains(IntVect{i, j, k}) ? tag(f, i, j, k) : NAN;
        });
    }
    level.fill_ghosts();
    long long remote = 0;  // ghosts whose source cell another rank holds
    for (int p : level.local_patches()) {
      const FieldSet& u = level.data(p);
      for (int f = 0; f < 4; ++f)
        for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
          IntVect c{i, j, k};
          double sign = 1.0;
          for (int d = 0; d < 3; ++d) {
            const Index n = dims[d];
            if (c[d] >= 0 && c[d] < n) continue;
            if (b == Boundary::Periodic) c[d] = wrap(c[d], n);
            else if (b == Boundary::Outflow) c[d] = c[d] < 0 ? 0 : n - 1;
            else {
              c[d] = c[d] < 0 ? -1 - c[d] : 2 * n - 1 - c[d];
              if (f == 1 + d) sign = -sign;
            }
          }
          ASSERT_EQ(u(f, i, j, k), sign * tag(f, c[0], c[1], c[2]))
              << "boundary " << to_string(b) << " field " << f << " cell " << IntVect{i, j, k};
          if (f == 0 && !level.box(p).contains(IntVect{i, j, k}))
            for (std::size_t q = 0; q < tiles.size(); ++q)
              if (tiles[q].contains(c) && owner[q] != comm.rank()) ++remote;
        });
    }
    // On several ranks (mpi.unit_ranks) the fill goes over MPI: some ghost's source is remote.
    if (comm.size() > 1 && tiles.size() > 1) {
      EXPECT_GT(comm.sum(std::int64_t(remote)), 0) << "boundary " << to_string(b);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, GhostFill,
                         ::testing::Values(std::make_tuple(1, Index{4}), std::make_tuple(1, Index{12}),
                                           std::make_tuple(2, Index{2}), std::make_tuple(2, Index{4}),
                                           std::make_tuple(3, Index{4}), std::make_tuple(3, Index{8})));
