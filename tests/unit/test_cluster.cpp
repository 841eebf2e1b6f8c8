// Flag fields, Berger–Rigoutsos clustering into blocked patches, and proper nesting, in 1D/2D/3D.
// Follows Berger & Rigoutsos (1991), IEEE Trans. Systems, Man, and Cybernetics 21, 1278.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "strata/mesh/cluster.hpp"

using namespace strata;

namespace {

FlagField flags_on(const Box& field, const std::vector<Box>& regions) {
  FlagField flags(field);
  for (const Box& r : regions) flags.set(r);
  return flags;
}

ClusterOptions options(const Box& domain, Index blocking = 4, double efficiency = 0.7, Index max_size = 64,
                       Index min_size = 0) {
  ClusterOptions opt;
  opt.domain = domain;
  opt.blocking = blocking;
  opt.efficiency = efficiency;
  opt.max_size = max_size;
  opt.min_size = min_size;
  return opt;
}

bool sorted_zyx(const std::vector<Box>& boxes) {
  for (std::size_t n = 1; n < boxes.size(); ++n) {
    const Box& a = boxes[n - 1];
    const Box& b = boxes[n];
    const bool before = a.lo[2] != b.lo[2]   ? a.lo[2] < b.lo[2]
                        : a.lo[1] != b.lo[1] ? a.lo[1] < b.lo[1]
                                             : a.lo[0] < b.lo[0];
    if (!before) return false;
  }
  return true;
}

// Everything cluster_flags promises, checked from the definitions rather than the implementation.
void expect_valid_clustering(const std::vector<Box>& boxes, const FlagField& flags, const ClusterOptions& opt) {
  const Box& domain = opt.domain;
  IntVect block = IntVect::uniform(1);
  for (int d = 0; d < 3; ++d)
    if (domain.length(d) > 1) block[d] = std::min(opt.blocking, domain.length(d));
  const FlagField blocks = flags.coarsened(block);

  for (const Box& b : boxes) {
    ASSERT_FALSE(b.empty());
    EXPECT_TRUE(domain.contains(b)) << b << " outside " << domain;
    bool splittable = false;
    for (int d = 0; d < 3; ++d) {
      if (domain.length(d) == 1) {
        EXPECT_EQ(b.lo[d], domain.lo[d]) << b;  // unused dimension: never split, blocking 1
        EXPECT_EQ(b.hi[d], domain.hi[d]) << b;
        continue;
      }
      EXPECT_EQ(floor_div(b.lo[d], block[d]) * block[d], b.lo[d]) << b << " lo not blocked along " << d;
      EXPECT_EQ(b.length(d) % block[d], 0) << b << " length not blocked along " << d;
      const Index max_len = (opt.max_size / block[d]) * block[d];
      EXPECT_LE(b.length(d), max_len) << b << " longer than max_size along " << d;
      const Index min_len = std::max<Index>(1, (opt.min_size + block[d] - 1) / block[d]) * block[d];
      EXPECT_GE(b.length(d), std::min(min_len, domain.length(d))) << b << " shorter than min_size along " << d;
      if (domain.length(d) > block[d] && b.length(d) >= 2 * min_len) splittable = true;
    }
    // Efficiency at the blocking granularity: flagged blocks over blocks. Only a box that cannot
    // be cut any more (every side shorter than two minimum sides) may fall short.
    const Box coarse = b.coarsened(block);
    const double efficiency = double(blocks.count(coarse)) / double(coarse.cells());
    if (splittable) {
      EXPECT_GE(efficiency, opt.efficiency) << b;
    }
    EXPECT_GT(blocks.count(coarse), 0) << b << " holds no flag";
  }
  for (std::size_t m = 0; m < boxes.size(); ++m)
    for (std::size_t n = m + 1; n < boxes.size(); ++n)
      EXPECT_FALSE(boxes[m].intersects(boxes[n])) << boxes[m] << " overlaps " << boxes[n];
  Index uncovered = 0;
  for_each_cell(intersect(flags.box(), domain), [&](Index i, Index j, Index k) {
    if (!flags.get(i, j, k)) return;
    bool covered = false;
    for (const Box& b : boxes) covered = covered || b.contains(IntVect{i, j, k});
    if (!covered) ++uncovered;
  });
  EXPECT_EQ(uncovered, 0);
  EXPECT_TRUE(sorted_zyx(boxes));
}

// Whether every cell within `buffer` (clipped to the domain, a cube in the used dimensions) of
// `cell` lies in some coarse box.
bool properly_nested(const IntVect& cell, const std::vector<Box>& coarse, Index buffer, const Box& domain) {
  IntVect reach;
  for (int d = 0; d < 3; ++d) reach[d] = domain.length(d) > 1 ? buffer : 0;
  bool ok = true;
  for_each_cell(intersect(Box{cell, cell}.grown(reach), domain), [&](Index i, Index j, Index k) {
    bool covered = false;
    for (const Box& c : coarse) covered = covered || c.contains(IntVect{i, j, k});
    ok = ok && covered;
  });
  return ok;
}

Box random_box(std::mt19937& rng, const Box& within, Index max_side) {
  Box b;
  for (int d = 0; d < 3; ++d) {
    const Index n = within.length(d);
    std::uniform_int_distribution<Index> side(1, std::min(max_side, n));
    const Index len = side(rng);
    std::uniform_int_distribution<Index> start(within.lo[d], within.hi[d] - len + 1);
    b.lo[d] = start(rng);
    b.hi[d] = b.lo[d] + len - 1;
  }
  return b;
}

// A few random rectangles, a sphere shell and scattered single cells.
FlagField random_flags(std::mt19937& rng, const Box& domain) {
  FlagField flags(domain);
  std::uniform_int_distribution<int> n_boxes(0, 4);
  const int boxes = n_boxes(rng);
  for (int n = 0; n < boxes; ++n) flags.set(random_box(rng, domain, std::max<Index>(1, domain.length(0) / 3)));
  std::uniform_int_distribution<int> shell(0, 1);
  if (shell(rng) == 1) {
    const double r = 0.3 * double(domain.length(0));
    for_each_cell(domain, [&](Index i, Index j, Index k) {
      double r2 = 0;
      const IntVect p{i, j, k};
      for (int d = 0; d < 3; ++d)
        if (domain.length(d) > 1) {
          const double x = double(p[d]) + 0.5 - 0.5 * double(domain.lo[d] + domain.hi[d] + 1);
          r2 += x * x;
        }
      if (r2 > (r - 1.5) * (r - 1.5) && r2 < r * r) flags.set(i, j, k);
    });
  }
  std::uniform_int_distribution<int> n_points(0, 12);
  const int points = n_points(rng);
  for (int n = 0; n < points; ++n) flags.set(random_box(rng, domain, 1));
  return flags;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FlagField

TEST(FlagField, GivenAFieldOverABox_WhenCellsAreSet_ThenGetCountAndTheXFastestBytesSeeThem) {
  FlagField flags(Box{{-2, 0, 0}, {5, 3, 1}});  // 8 x 4 x 2
  EXPECT_EQ(flags.count(), 0);
  EXPECT_TRUE(flags.bounding_box().empty());
  flags.set(-1, 0, 0);
  flags.set(IntVect{-2, 1, 0});
  flags.set(-2, 0, 1);
  EXPECT_TRUE(flags.get(-1, 0, 0));
  EXPECT_FALSE(flags.get(0, 0, 0));
  EXPECT_FALSE(flags.get(100, 0, 0));  // outside the box: not flagged
  EXPECT_EQ(flags.count(), 3);
  EXPECT_EQ(flags.data()[1], 1);   // (-1,0,0): one step in x
  EXPECT_EQ(flags.data()[8], 1);   // (-2,1,0): one row of 8
  EXPECT_EQ(flags.data()[32], 1);  // (-2,0,1): one plane of 32
  EXPECT_EQ(flags.count(Box{{-2, 0, 0}, {5, 3, 0}}), 2);
  EXPECT_EQ(flags.bounding_box(), (Box{{-2, 0, 0}, {-1, 1, 1}}));
  flags.set(-1, 0, 0, false);
  EXPECT_EQ(flags.count(), 2);
  EXPECT_THROW(flags.set(6, 0, 0), std::out_of_range);
  flags.set(Box{{4, 2, 0}, {9, 9, 9}});  // clipped to the field's box
  EXPECT_EQ(flags.count(), 2 + 2 * 2 * 2);
}

TEST(FlagField, GivenOneFlagInside_WhenGrownByTwo_ThenACubeOfSideFiveIsFlaggedInTheUsedDimensions) {
  FlagField f3(Box{{0, 0, 0}, {15, 15, 15}});
  f3.set(7, 8, 9);
  f3.grow(2);
  EXPECT_EQ(f3.count(), 125);
  EXPECT_EQ(f3.bounding_box(), (Box{{5, 6, 7}, {9, 10, 11}}));

  FlagField f2(Box{{0, 0, 0}, {15, 15, 0}});
  f2.set(7, 8, 0);
  f2.grow(2);
  EXPECT_EQ(f2.count(), 25);

  FlagField f1(Box{{0, 0, 0}, {15, 0, 0}});
  f1.set(7, 0, 0);
  f1.grow(2);
  EXPECT_EQ(f1.bounding_box(), (Box{{5, 0, 0}, {9, 0, 0}}));
}

TEST(FlagField, GivenFlagsNearTheEdge_WhenGrownClippedToTheDomain_ThenNoFlagLeavesTheDomain) {
  const Box domain{{0, 0, 0}, {15, 15, 0}};
  FlagField flags(domain.grown({2, 2, 0}));  // a field with a margin around the domain
  flags.set(0, 15, 0);
  flags.set(-2, 3, 0);  // outside the domain: it spreads into the domain, then itself is dropped
  flags.grow(2, domain);
  EXPECT_EQ(flags.count(), 3 * 3 + 1 * 5);
  EXPECT_EQ(flags.bounding_box(), (Box{{0, 1, 0}, {2, 15, 0}}));
  // A clip one cell thick in y keeps the growth along x only.
  FlagField thin(Box{{0, -3, 0}, {15, 3, 0}});
  thin.set(8, 0, 0);
  thin.grow(1, Box{{0, 0, 0}, {15, 0, 0}});
  EXPECT_EQ(thin.bounding_box(), (Box{{7, 0, 0}, {9, 0, 0}}));
  EXPECT_EQ(thin.count(), 3);
}

TEST(FlagField, GivenRandomFlags_WhenGrown_ThenTheyMatchABruteForceDilationClippedToTheBox) {
  for (unsigned seed = 1; seed <= 18; ++seed) {
    std::mt19937 rng(seed);
    const int dims = 1 + int(seed % 3);
    const Box field{{-3, 2, 1}, {12, dims > 1 ? 13 : 2, dims > 2 ? 10 : 1}};
    const Box clip{{-1, 0, 0}, {9, dims > 1 ? 11 : 2, dims > 2 ? 7 : 1}};
    const Index buffer = Index(seed % 4);
    FlagField flags(field);
    std::bernoulli_distribution flagged(0.04);
    for_each_cell(field, [&](Index i, Index j, Index k) { flags.set(i, j, k, flagged(rng)); });
    FlagField grown = flags;
    grown.grow(buffer, clip);
    SCOPED_TRACE("seed " + std::to_string(seed));
    for_each_cell(field, [&](Index i, Index j, Index k) {
      bool near = false;
      for_each_cell(Box{{i, j, k}, {i, j, k}}.grown(IntVect::uniform(buffer)),
                    [&](Index x, Index y, Index z) { near = near || flags.get(x, y, z); });
      EXPECT_EQ(grown.get(i, j, k), near && clip.contains(IntVect{i, j, k})) << IntVect{i, j, k};
    });
  }
}

TEST(FlagField, GivenFineFlags_WhenCoarsened_ThenACoarseCellIsFlaggedIfAnyOfItsFineCellsIs) {
  FlagField fine(Box{{-4, 0, 0}, {11, 7, 0}});
  fine.set(-1, 0, 0);
  fine.set(5, 6, 0);
  fine.set(4, 7, 0);
  const FlagField coarse = fine.coarsened({4, 4, 1});
  EXPECT_EQ(coarse.box(), (Box{{-1, 0, 0}, {2, 1, 0}}));
  EXPECT_EQ(coarse.count(), 2);
  EXPECT_TRUE(coarse.get(-1, 0, 0));
  EXPECT_TRUE(coarse.get(1, 1, 0));
}

// ---------------------------------------------------------------------------------------------
// cluster_flags: known patterns

TEST(Cluster, GivenNoFlags_WhenClustered_ThenThereAreNoBoxes) {
  const Box domain{{0, 0, 0}, {31, 31, 0}};
  EXPECT_TRUE(cluster_flags(FlagField(domain), options(domain)).empty());
}

TEST(Cluster, GivenOneSquareBlob_WhenClustered_ThenOneBoxSnappedOutwardToTheBlocks) {
  const Box domain{{0, 0, 0}, {31, 31, 0}};
  const FlagField flags = flags_on(domain, {Box{{9, 9, 0}, {14, 14, 0}}});
  const auto boxes = cluster_flags(flags, options(domain));
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_EQ(boxes[0], (Box{{8, 8, 0}, {15, 15, 0}}));
  expect_valid_clustering(boxes, flags, options(domain));
}

TEST(Cluster, GivenTwoBlobsSeparatedByAHole_WhenClustered_ThenTwoBoxesSplitAtTheHole) {
  const Box domain{{0, 0, 0}, {31, 31, 0}};
  const FlagField flags = flags_on(domain, {Box{{0, 4, 0}, {7, 11, 0}}, Box{{20, 8, 0}, {27, 15, 0}}});
  const auto boxes = cluster_flags(flags, options(domain));
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0], (Box{{0, 4, 0}, {7, 11, 0}}));
  EXPECT_EQ(boxes[1], (Box{{20, 8, 0}, {27, 15, 0}}));
  expect_valid_clustering(boxes, flags, options(domain));
}

TEST(Cluster, GivenTwoBlobsSeparatedAlongZ_WhenClusteredIn3D_ThenTwoBoxesInZOrder) {
  const Box domain{{0, 0, 0}, {31, 31, 31}};
  const FlagField flags = flags_on(domain, {Box{{0, 0, 24}, {7, 7, 31}}, Box{{16, 8, 0}, {23, 15, 7}}});
  const auto boxes = cluster_flags(flags, options(domain));
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0], (Box{{16, 8, 0}, {23, 15, 7}}));
  EXPECT_EQ(boxes[1], (Box{{0, 0, 24}, {7, 7, 31}}));
  expect_valid_clustering(boxes, flags, options(domain));
}

// Blocks: Σ_x = 8,8,8,8,8,8,1,0,0,0,1. The strongest inflection is at x = 5|6, inside the dense
// part; the hole comes first (§3), and the part left of it is then efficient enough as it is.
TEST(Cluster, GivenAHoleAndAStrongerInflection_WhenClustered_ThenTheHoleIsCutFirst) {
  const Box domain{{0, 0, 0}, {63, 31, 0}};
  const FlagField flags =
      flags_on(domain, {Box{{0, 0, 0}, {23, 31, 0}}, Box{{24, 0, 0}, {27, 3, 0}}, Box{{40, 0, 0}, {43, 3, 0}}});
  const auto boxes = cluster_flags(flags, options(domain));
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0], (Box{{0, 0, 0}, {27, 31, 0}}));
  EXPECT_EQ(boxes[1], (Box{{40, 0, 0}, {43, 3, 0}}));
  expect_valid_clustering(boxes, flags, options(domain));
}

// Blocks: a wide arm [0..7]x[0..1] and a tall arm [0..1]x[2..11]. No plane is empty, so the cut
// is at the inflection: Σ_x = 12,12,2,2,… has Laplacian -10,+10 across x = 1|2, the strongest
// edge (Σ_y's is 12), giving two full boxes. Bisecting the longer y side would not.
TEST(Cluster, GivenAnLShape_WhenClustered_ThenItIsSplitAtTheInflectionIntoTwoFullBoxes) {
  const Box domain{{0, 0, 0}, {31, 47, 0}};
  const FlagField flags = flags_on(domain, {Box{{0, 0, 0}, {31, 7, 0}}, Box{{0, 8, 0}, {7, 47, 0}}});
  const auto boxes = cluster_flags(flags, options(domain));
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0], (Box{{0, 0, 0}, {7, 47, 0}}));
  EXPECT_EQ(boxes[1], (Box{{8, 0, 0}, {31, 7, 0}}));
  expect_valid_clustering(boxes, flags, options(domain));
}

TEST(Cluster, GivenADiagonalLine_WhenClustered_ThenSeveralSmallBoxesFollowIt) {
  const Box domain{{0, 0, 0}, {63, 63, 0}};
  FlagField flags(domain);
  for (Index i = 0; i < 64; ++i) flags.set(i, i, 0);
  // No hole, no inflection (Σ is flat): bisection down to boxes that are efficient enough.
  const auto strict = cluster_flags(flags, options(domain, 4, 0.7));
  ASSERT_EQ(strict.size(), 16u);  // one block per step: a 2x2-block box is only half full
  for (Index n = 0; n < 16; ++n)
    EXPECT_EQ(strict[static_cast<std::size_t>(n)], (Box{{4 * n, 4 * n, 0}, {4 * n + 3, 4 * n + 3, 0}}));
  expect_valid_clustering(strict, flags, options(domain, 4, 0.7));

  const auto loose = cluster_flags(flags, options(domain, 4, 0.5));
  ASSERT_EQ(loose.size(), 8u);
  for (Index n = 0; n < 8; ++n)
    EXPECT_EQ(loose[static_cast<std::size_t>(n)], (Box{{8 * n, 8 * n, 0}, {8 * n + 7, 8 * n + 7, 0}}));
  expect_valid_clustering(loose, flags, options(domain, 4, 0.5));
}

TEST(Cluster, GivenALargeFullRegion_WhenClustered_ThenItIsCutIntoNearEqualBoxesWithinMaxSize) {
  const Box domain{{0, 0, 0}, {127, 127, 0}};
  const FlagField flags = flags_on(domain, {Box{{0, 0, 0}, {99, 99, 0}}});
  const ClusterOptions opt = options(domain, 4, 0.7, 32);
  const auto boxes = cluster_flags(flags, opt);
  // 25 blocks a side, at most 8 per box: 7 + 6 + 6 + 6.
  ASSERT_EQ(boxes.size(), 16u);
  EXPECT_EQ(boxes[0], (Box{{0, 0, 0}, {27, 27, 0}}));
  EXPECT_EQ(boxes[15], (Box{{76, 76, 0}, {99, 99, 0}}));
  Index cells = 0;
  for (const Box& b : boxes) cells += b.cells();
  EXPECT_EQ(cells, 100 * 100);  // a full region is tiled exactly
  expect_valid_clustering(boxes, flags, opt);
}

TEST(Cluster, GivenA1DDomain_WhenClustered_ThenBoxesSplitAtTheHolesAndStayOneCellInYAndZ) {
  const Box domain{{0, 0, 0}, {127, 0, 0}};
  const FlagField flags =
      flags_on(domain, {Box{{3, 0, 0}, {10, 0, 0}}, Box{{50, 0, 0}, {53, 0, 0}}, Box{{100, 0, 0}, {127, 0, 0}}});
  const auto boxes = cluster_flags(flags, options(domain));
  ASSERT_EQ(boxes.size(), 3u);
  EXPECT_EQ(boxes[0], (Box{{0, 0, 0}, {11, 0, 0}}));
  EXPECT_EQ(boxes[1], (Box{{48, 0, 0}, {55, 0, 0}}));
  EXPECT_EQ(boxes[2], (Box{{100, 0, 0}, {127, 0, 0}}));
  expect_valid_clustering(boxes, flags, options(domain));
}

TEST(Cluster, GivenA2DDomainInTheXZPlane_WhenClustered_ThenTheUnusedYIsNeverSplitOrBlocked) {
  const Box domain{{0, 5, 0}, {31, 5, 31}};  // y is unused and need not start on a block
  const FlagField flags = flags_on(domain, {Box{{1, 5, 1}, {2, 5, 2}}, Box{{17, 5, 25}, {30, 5, 30}}});
  const auto boxes = cluster_flags(flags, options(domain));
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0], (Box{{0, 5, 0}, {3, 5, 3}}));
  EXPECT_EQ(boxes[1], (Box{{16, 5, 24}, {31, 5, 31}}));
  expect_valid_clustering(boxes, flags, options(domain));
}

TEST(Cluster, GivenAMinimumSize_WhenASingleCellIsFlagged_ThenItsBoxIsWidenedInsideTheDomain) {
  const Box domain{{0, 0, 0}, {63, 63, 0}};
  const ClusterOptions opt = options(domain, 4, 0.7, 64, 16);
  FlagField corner(domain);
  corner.set(1, 62, 0);
  EXPECT_EQ(cluster_flags(corner, opt), (std::vector<Box>{Box{{0, 48, 0}, {15, 63, 0}}}));
  FlagField middle(domain);
  middle.set(30, 30, 0);  // block 7, widened to blocks 6..9
  EXPECT_EQ(cluster_flags(middle, opt), (std::vector<Box>{Box{{24, 24, 0}, {39, 39, 0}}}));
  // Two far-apart flags: cut at the hole, each gets its own minimum-size box.
  FlagField pair(domain);
  pair.set(0, 0, 0);
  pair.set(60, 0, 0);
  const auto boxes = cluster_flags(pair, opt);
  expect_valid_clustering(boxes, pair, opt);
  EXPECT_EQ(boxes.size(), 2u);
}

TEST(Cluster, GivenFlagsOutsideTheDomain_WhenClustered_ThenTheyAreIgnored) {
  const Box domain{{0, 0, 0}, {31, 31, 0}};
  const FlagField flags =
      flags_on(domain.grown({8, 8, 0}), {Box{{-8, -8, 0}, {-1, 39, 0}}, Box{{9, 9, 0}, {14, 14, 0}}});
  EXPECT_EQ(cluster_flags(flags, options(domain)), (std::vector<Box>{Box{{8, 8, 0}, {15, 15, 0}}}));
}

TEST(Cluster, GivenBadOptions_WhenClustered_ThenTheyAreRejected) {
  const Box domain{{0, 0, 0}, {31, 31, 0}};
  const FlagField flags(domain);
  EXPECT_THROW(cluster_flags(flags, options(Box{{2, 0, 0}, {33, 31, 0}})), std::invalid_argument);  // lo off-block
  EXPECT_THROW(cluster_flags(flags, options(Box{{0, 0, 0}, {29, 31, 0}})), std::invalid_argument);  // 30 cells
  EXPECT_THROW(cluster_flags(flags, options(domain, 0)), std::invalid_argument);
  EXPECT_THROW(cluster_flags(flags, options(domain, 8, 0.7, 4)), std::invalid_argument);       // max < blocking
  EXPECT_THROW(cluster_flags(flags, options(domain, 4, 1.5)), std::invalid_argument);          // efficiency > 1
  EXPECT_THROW(cluster_flags(flags, options(domain, 4, 0.7, 16, 12)), std::invalid_argument);  // min > (max+b)/2
}

// ---------------------------------------------------------------------------------------------
// cluster_flags: properties

TEST(Cluster, GivenTheSameFlags_WhenClusteredTwice_ThenTheSameBoxesComeOutInTheSameOrder) {
  std::mt19937 rng(7);
  const Box domain{{0, 0, 0}, {47, 47, 15}};
  const FlagField flags = random_flags(rng, domain);
  const ClusterOptions opt = options(domain, 4, 0.8, 16);
  const auto first = cluster_flags(flags, opt);
  const FlagField copy = flags;
  EXPECT_EQ(cluster_flags(copy, opt), first);
  EXPECT_TRUE(sorted_zyx(first));
}

TEST(Cluster, GivenRandomFlagsIn1D2DAnd3D_WhenClustered_ThenEveryInvariantHolds) {
  const std::vector<Index> blockings{1, 2, 4, 8};
  const std::vector<double> efficiencies{0.0, 0.5, 0.7, 0.9, 1.0};
  for (unsigned seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed);
    const int dims = 1 + int(seed % 3);
    const Index blocking = blockings[seed % blockings.size()];
    const Index n = dims == 3 ? 16 + 8 * Index(seed % 3) : (dims == 2 ? 32 + 16 * Index(seed % 3) : 128);
    const Box domain{{8, 0, 0}, {8 + n - 1, dims > 1 ? n - 1 : 0, dims > 2 ? n - 1 : 0}};
    const Index max_size = blocking * (2 + Index((seed / 4) % 4) * 3);
    const Index min_size = (seed % 5 == 0) ? blocking * ((max_size / blocking + 1) / 2) : Index(seed % 2) * blocking;
    const ClusterOptions opt = options(domain, blocking, efficiencies[seed % efficiencies.size()], max_size, min_size);
    FlagField flags = random_flags(rng, domain);
    if (seed % 4 == 0) flags.grow(2, domain);
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto boxes = cluster_flags(flags, opt);
    expect_valid_clustering(boxes, flags, opt);
    EXPECT_EQ(cluster_flags(flags, opt), boxes);
  }
}

// The clustering reads only the flagged cells, not how far the field's box reaches: the same
// flags in a field over their bounding box, over the domain and past it give the same boxes (the
// block field spans the field's blocks, grown by the minimum length, not the whole domain).
TEST(Cluster, GivenTheSameFlagsInFieldsOfDifferentBoxes_WhenClustered_ThenTheBoxesAreTheSame) {
  const std::vector<Index> blockings{1, 2, 4};
  int nonempty = 0;
  for (unsigned seed = 1; seed <= 90; ++seed) {
    std::mt19937 rng(seed + 1000);
    const int dims = 1 + int(seed % 3);
    const Index blocking = blockings[seed % blockings.size()];
    const Index n = dims == 3 ? 24 : (dims == 2 ? 48 : 128);
    const Box domain{{-8, 0, 0}, {-8 + n - 1, dims > 1 ? n - 1 : 0, dims > 2 ? n - 1 : 0}};
    const Index max_size = blocking * (2 + Index(seed % 4) * 3);
    const Index min_size = Index(seed % 3) * blocking * ((max_size / blocking + 1) / 4);
    const ClusterOptions opt = options(domain, blocking, 0.7, max_size, std::min(min_size, (max_size + blocking) / 2));
    // Sparse flags: a few small boxes and points, so that their bounding box is well inside the domain.
    FlagField whole(domain);
    std::uniform_int_distribution<int> count(0, 3);
    const int boxes = count(rng);
    for (int b = 0; b < boxes; ++b) whole.set(random_box(rng, domain, 3));
    const int points = count(rng);
    for (int b = 0; b < points; ++b) whole.set(random_box(rng, domain, 1));
    const Box bound = whole.bounding_box();
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto expected = cluster_flags(whole, opt);
    if (bound.empty()) {
      EXPECT_TRUE(expected.empty());
      continue;
    }
    ++nonempty;
    FlagField tight(bound);
    IntVect past;
    for (int d = 0; d < 3; ++d) past[d] = domain.length(d) > 1 ? 5 : 0;
    FlagField beyond(domain.grown(past));
    for_each_cell(bound, [&](Index i, Index j, Index k) {
      if (!whole.get(i, j, k)) return;
      tight.set(i, j, k);
      beyond.set(i, j, k);
    });
    EXPECT_EQ(cluster_flags(tight, opt), expected);
    EXPECT_EQ(cluster_flags(beyond, opt), expected);
  }
  EXPECT_GT(nonempty, 60);
}

// ---------------------------------------------------------------------------------------------
// FlagRuns: the same sets as the flag fields, touching only the flagged rows

TEST(FlagRuns, GivenRandomFields_WhenHeldAsRuns_ThenTheCellsCountAndBoundsAreTheField) {
  for (unsigned seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    const Box domain{{-6, 3, 0}, {17, 20, 11}};
    const FlagField f = random_flags(rng, domain);
    const FlagRuns runs(f);
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_EQ(runs.count(), f.count());
    EXPECT_EQ(runs.bounding_box(), f.bounding_box());
    EXPECT_TRUE(runs.field(domain) == f);
    for_each_cell(domain.grown(IntVect{1, 1, 1}), [&](Index i, Index j, Index k) {
      ASSERT_EQ(runs.contains(i, j, k), f.get(i, j, k)) << IntVect{i, j, k};
    });
    // Canonical: sorted by z, y, x, and two runs of a row at least one cell apart.
    for (std::size_t n = 1; n < runs.runs().size(); ++n) {
      const FlagRuns::Run& a = runs.runs()[n - 1];
      const FlagRuns::Run& b = runs.runs()[n];
      ASSERT_TRUE(a.k < b.k || (a.k == b.k && (a.j < b.j || (a.j == b.j && a.hi + 1 < b.lo))));
    }
  }
}

TEST(FlagRuns, GivenRunsInAnyOrderOverlappingOrAdjacent_WhenMade_ThenTheyAreTheSameAsFromTheField) {
  std::mt19937 rng(11);
  const Box domain{{0, 0, 0}, {15, 15, 7}};
  FlagField f(domain);
  std::vector<FlagRuns::Run> runs;
  for (int n = 0; n < 200; ++n) {
    const Box b = random_box(rng, domain, 5);
    const Box row{{b.lo[0], b.lo[1], b.lo[2]}, {b.hi[0], b.lo[1], b.lo[2]}};
    f.set(row);
    runs.push_back({row.lo[0], row.hi[0], row.lo[1], row.lo[2]});
  }
  std::shuffle(runs.begin(), runs.end(), rng);
  EXPECT_TRUE(FlagRuns(runs) == FlagRuns(f));
}

TEST(FlagRuns, GivenRandomFlags_WhenGrownCoarsenedOrGivenBoxes_ThenTheyMatchTheFlagField) {
  for (unsigned seed = 1; seed <= 40; ++seed) {
    std::mt19937 rng(seed + 300);
    const int dims = 1 + int(seed % 3);
    const Index n = dims == 3 ? 20 : (dims == 2 ? 40 : 100);
    const Box domain{{-4, 0, 0}, {-4 + n - 1, dims > 1 ? n - 1 : 0, dims > 2 ? n - 1 : 0}};
    const FlagField f = random_flags(rng, domain);
    SCOPED_TRACE("seed " + std::to_string(seed));
    // Grown within a clip inside the field's box (so that the field's dilation is not cut by it).
    const Index buffer = Index(seed % 3) + 1;
    Box clip = domain;
    for (int d = 0; d < dims; ++d) {
      clip.lo[d] += Index(seed % 4);
      clip.hi[d] -= Index(seed % 3);
    }
    IntVect reach;
    for (int d = 0; d < 3; ++d) reach[d] = d < dims ? buffer : 0;
    FlagField grown = f;
    grown.grow(buffer, clip);
    EXPECT_TRUE(FlagRuns(f).grown(reach, clip) == FlagRuns(grown));
    // Coarsened by 2 or 4 in the used dimensions.
    IntVect ratio;
    for (int d = 0; d < 3; ++d) ratio[d] = d < dims ? (seed % 2 == 0 ? 2 : 4) : 1;
    EXPECT_TRUE(FlagRuns(f).coarsened(ratio) == FlagRuns(f.coarsened(ratio)));
    // Boxes added.
    std::vector<Box> boxes;
    FlagField with = f;
    for (int b = 0; b < 4; ++b) {
      boxes.push_back(random_box(rng, domain, 6));
      with.set(boxes.back());
    }
    EXPECT_TRUE(FlagRuns(f).with(boxes) == FlagRuns(with));
  }
}

TEST(FlagRuns, GivenTwoFields_WhenHeldAsRuns_ThenTheRunsAreEqualExactlyWhenTheFlaggedCellsAre) {
  std::mt19937 rng(5);
  const Box domain{{0, 0, 0}, {23, 23, 23}};
  const FlagField a = random_flags(rng, domain);
  // The same cells in a field over another box: equal.
  const Box bound = a.bounding_box();
  ASSERT_FALSE(bound.empty());
  FlagField tight(bound);
  for_each_cell(bound, [&](Index i, Index j, Index k) { tight.set(i, j, k, a.get(i, j, k)); });
  EXPECT_TRUE(FlagRuns(a) == FlagRuns(tight));
  // Any one cell changed: not equal.
  std::uniform_int_distribution<Index> at(0, 23);
  for (int n = 0; n < 50; ++n) {
    const IntVect c{at(rng), at(rng), at(rng)};
    FlagField b = a;
    b.set(c, !a.get(c));
    EXPECT_FALSE(FlagRuns(a) == FlagRuns(b)) << c;
  }
}

TEST(Cluster, GivenRandomFlags_WhenClusteredAsRunsAndAsAField_ThenTheBoxesAreTheSame) {
  const std::vector<Index> blockings{1, 2, 4, 8};
  for (unsigned seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed + 77);
    const int dims = 1 + int(seed % 3);
    const Index blocking = blockings[seed % blockings.size()];
    const Index n = dims == 3 ? 16 + 8 * Index(seed % 3) : (dims == 2 ? 32 + 16 * Index(seed % 3) : 128);
    const Box domain{{8, 0, 0}, {8 + n - 1, dims > 1 ? n - 1 : 0, dims > 2 ? n - 1 : 0}};
    const Index max_size = blocking * (2 + Index((seed / 4) % 4) * 3);
    const Index min_size = (seed % 5 == 0) ? blocking * ((max_size / blocking + 1) / 2) : Index(seed % 2) * blocking;
    const ClusterOptions opt = options(domain, blocking, 0.7, max_size, min_size);
    // Flags also outside the domain, which both ignore.
    IntVect past;
    for (int d = 0; d < 3; ++d) past[d] = d < dims ? 3 : 0;
    const FlagField flags = random_flags(rng, domain.grown(past));
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_EQ(cluster_flags(FlagRuns(flags), opt), cluster_flags(flags, opt));
  }
}

// ---------------------------------------------------------------------------------------------
// enforce_nesting

TEST(Nesting, GivenACoarseLevelCoveringTheDomain_WhenNested_ThenTheProposedBoxesAreKept) {
  const Box domain{{0, 0, 0}, {63, 63, 0}};
  const std::vector<Box> proposed{Box{{32, 0, 0}, {63, 15, 0}}, Box{{0, 0, 0}, {15, 15, 0}}};
  const auto nested =
      enforce_nesting(proposed, {Box{{0, 0, 0}, {31, 63, 0}}, Box{{32, 0, 0}, {63, 63, 0}}}, 1, domain, 4);
  EXPECT_EQ(nested, (std::vector<Box>{proposed[1], proposed[0]}));  // sorted
}

TEST(Nesting, GivenABoxCrossingTheCoarseEdge_WhenNested_ThenItIsCutABufferInsideOnWholeBlocks) {
  const Box domain{{0, 0, 0}, {63, 63, 0}};
  const std::vector<Box> coarse{Box{{0, 0, 0}, {31, 31, 0}}};
  // Cells 31 are next to uncovered ones; rounded to blocks, 28..31 go. The box's edge at y = 0
  // is the physical boundary: covered, so it stays.
  EXPECT_EQ(enforce_nesting({Box{{16, 0, 0}, {47, 15, 0}}}, coarse, 1, domain, 4),
            (std::vector<Box>{Box{{16, 0, 0}, {27, 15, 0}}}));
  EXPECT_EQ(enforce_nesting({Box{{0, 0, 0}, {15, 15, 0}}}, coarse, 1, domain, 4),
            (std::vector<Box>{Box{{0, 0, 0}, {15, 15, 0}}}));
  // A box wholly in the buffer disappears.
  EXPECT_TRUE(enforce_nesting({Box{{28, 0, 0}, {35, 7, 0}}}, coarse, 1, domain, 4).empty());
  // Without blocking the cut is exactly one cell inside.
  EXPECT_EQ(enforce_nesting({Box{{16, 0, 0}, {47, 15, 0}}}, coarse, 1, domain, 1),
            (std::vector<Box>{Box{{16, 0, 0}, {30, 15, 0}}}));
}

TEST(Nesting, GivenTwoAdjacentCoarseBoxes_WhenNested_ThenTheirSharedFaceIsNoEdgeButTheInnerCornerIs) {
  const Box domain{{0, 0, 0}, {63, 63, 0}};
  const std::vector<Box> coarse{Box{{0, 0, 0}, {31, 63, 0}}, Box{{32, 0, 0}, {63, 31, 0}}};
  EXPECT_EQ(enforce_nesting({Box{{24, 8, 0}, {39, 23, 0}}}, coarse, 1, domain, 4),
            (std::vector<Box>{Box{{24, 8, 0}, {39, 23, 0}}}));
  EXPECT_EQ(enforce_nesting({Box{{24, 24, 0}, {39, 39, 0}}}, coarse, 1, domain, 4),
            (std::vector<Box>{Box{{24, 24, 0}, {39, 27, 0}}, Box{{24, 28, 0}, {27, 39, 0}}}));
}

TEST(Nesting, GivenAPeriodicDimension_WhenNested_ThenTheUncoveredImageAcrossTheBoundaryCounts) {
  const Box domain{{0, 0, 0}, {63, 0, 0}};
  const std::vector<Box> coarse{Box{{0, 0, 0}, {31, 0, 0}}};
  const std::vector<Box> proposed{Box{{0, 0, 0}, {15, 0, 0}}};
  EXPECT_EQ(enforce_nesting(proposed, coarse, 2, domain, 4), proposed);
  EXPECT_EQ(enforce_nesting(proposed, coarse, 2, domain, 4, {true, false, false}),
            (std::vector<Box>{Box{{4, 0, 0}, {15, 0, 0}}}));
}

TEST(Nesting, GivenRandomCoarseLevels_WhenClusteredAndNested_ThenEveryPieceIsNestedAndNoAllowedBlockIsLost) {
  for (unsigned seed = 1; seed <= 24; ++seed) {
    std::mt19937 rng(seed);
    const bool three_d = seed % 2 == 0;
    const Index n = three_d ? 16 : 48;
    const Box domain{{0, 0, 0}, {n - 1, n - 1, three_d ? n - 1 : 0}};
    const Index blocking = seed % 3 == 0 ? 2 : 4;
    const Index buffer = 1 + Index(seed % 2);
    // A coarse level of random tiles of an 8-cell grid.
    std::vector<Box> coarse;
    std::bernoulli_distribution keep(0.6);
    for_each_cell(domain.coarsened({8, 8, three_d ? 8 : 1}), [&](Index i, Index j, Index k) {
      if (keep(rng)) coarse.push_back(Box{{i, j, k}, {i, j, k}}.refined({8, 8, three_d ? 8 : 1}));
    });
    FlagField flags = random_flags(rng, domain);
    for_each_cell(domain, [&](Index i, Index j, Index k) {
      bool covered = false;
      for (const Box& c : coarse) covered = covered || c.contains(IntVect{i, j, k});
      if (!covered) flags.set(i, j, k, false);
    });
    const ClusterOptions opt = options(domain, blocking, 0.7, 16);
    const auto proposed = cluster_flags(flags, opt);
    const auto nested = enforce_nesting(proposed, coarse, buffer, domain, blocking);
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_TRUE(sorted_zyx(nested));
    for (std::size_t m = 0; m < nested.size(); ++m) {
      const Box& b = nested[m];
      bool inside_a_proposed = false;
      for (const Box& p : proposed) inside_a_proposed = inside_a_proposed || p.contains(b);
      EXPECT_TRUE(inside_a_proposed) << b;
      for (int d = 0; d < 3; ++d)
        if (domain.length(d) > 1) {
          EXPECT_EQ(b.lo[d] % blocking, 0) << b;
          EXPECT_EQ(b.length(d) % blocking, 0) << b;
        }
      for (std::size_t o = m + 1; o < nested.size(); ++o) EXPECT_FALSE(b.intersects(nested[o]));
      for_each_cell(b, [&](Index i, Index j, Index k) {
        EXPECT_TRUE(properly_nested({i, j, k}, coarse, buffer, domain)) << IntVect{i, j, k} << " in " << b;
      });
    }
    // Maximal: every proposed block whose cells are all properly nested survives.
    const IntVect block{blocking, blocking, three_d ? blocking : 1};
    for (const Box& p : proposed)
      for_each_cell(p.coarsened(block), [&](Index i, Index j, Index k) {
        const Box cells = Box{{i, j, k}, {i, j, k}}.refined(block);
        bool allowed = true;
        for_each_cell(cells, [&](Index x, Index y, Index z) {
          allowed = allowed && properly_nested({x, y, z}, coarse, buffer, domain);
        });
        bool kept = false;
        for (const Box& b : nested) kept = kept || b.contains(cells);
        EXPECT_EQ(kept, allowed) << cells;
      });
  }
}
