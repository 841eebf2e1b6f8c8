// Index boxes and field-array layout: intersection, growth, refinement, coarsening, iteration.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/box_index.hpp"
#include "strata/core/field.hpp"

using namespace strata;

TEST(Box, GivenTwoOverlappingBoxes_WhenIntersected_ThenTheCommonCellsRemain) {
  const Box a{{0, 0, 0}, {7, 7, 0}};
  const Box b{{4, -2, 0}, {10, 3, 0}};
  const Box c = intersect(a, b);
  EXPECT_EQ(c, (Box{{4, 0, 0}, {7, 3, 0}}));
  EXPECT_EQ(c.cells(), 16);
  EXPECT_TRUE(intersect(a, Box{{8, 0, 0}, {9, 1, 0}}).empty());
}

TEST(Box, GivenABox_WhenGrownAndShrunk_ThenOnlyTheRequestedDimensionsChange) {
  const Box a{{0, 0, 0}, {7, 7, 0}};
  const Box g = a.grown({2, 3, 0});
  EXPECT_EQ(g, (Box{{-2, -3, 0}, {9, 10, 0}}));
  EXPECT_EQ(g.grown({-2, -3, 0}), a);
}

TEST(Box, GivenABox_WhenRefinedThenCoarsened_ThenItComesBack) {
  const Box a{{-3, 2, 5}, {4, 9, 5}};
  const Box r = a.refined({2, 2, 1});
  EXPECT_EQ(r, (Box{{-6, 4, 5}, {9, 19, 5}}));
  EXPECT_EQ(r.cells(), a.cells() * 4);
  EXPECT_EQ(r.coarsened({2, 2, 1}), a);
  // Coarsening rounds outwards, also for negative indices.
  EXPECT_EQ((Box{{-3, 1, 0}, {2, 2, 0}}).coarsened({2, 2, 1}), (Box{{-2, 0, 0}, {1, 1, 0}}));
  EXPECT_EQ(floor_div(-1, 2), -1);
  EXPECT_EQ(floor_div(-2, 2), -1);
  EXPECT_EQ(floor_div(-3, 2), -2);
}

TEST(Box, GivenABox_WhenIterated_ThenEveryCellIsVisitedOnceXFastest) {
  const Box a{{1, 2, 3}, {3, 4, 4}};
  std::vector<IntVect> seen;
  for_each_cell(a, [&](Index i, Index j, Index k) { seen.push_back({i, j, k}); });
  ASSERT_EQ(static_cast<Index>(seen.size()), a.cells());
  EXPECT_EQ(seen[0], (IntVect{1, 2, 3}));
  EXPECT_EQ(seen[1], (IntVect{2, 2, 3}));
  EXPECT_EQ(seen[3], (IntVect{1, 3, 3}));
  EXPECT_EQ(seen.back(), (IntVect{3, 4, 4}));
}

TEST(FieldSet, GivenGhostZones_WhenIndexed_ThenEachFieldIsOneContiguousArrayXFastest) {
  const Box interior{{4, 0, 0}, {11, 5, 0}};
  FieldSet f(interior, {2, 2, 0}, 3);
  EXPECT_EQ(f.grown(), (Box{{2, -2, 0}, {13, 7, 0}}));
  EXPECT_EQ(f.field_size(), 12 * 10);
  EXPECT_EQ(f.layout().index(2, -2, 0), 0);
  EXPECT_EQ(f.layout().index(3, -2, 0), 1);
  EXPECT_EQ(f.layout().index(2, -1, 0), 12);
  EXPECT_EQ(f.field(1) - f.field(0), f.field_size());
  f(2, 13, 7, 0) = 5.0;
  EXPECT_EQ(f.raw().back(), 5.0);
  EXPECT_EQ(f.bytes(), 3u * 120u * sizeof(double));
}

TEST(FieldSet, GivenAOneDimensionalPatch_ThenThereAreNoGhostsInYOrZ) {
  FieldSet f(Box{{0, 0, 0}, {15, 0, 0}}, {3, 0, 0}, 5);
  EXPECT_EQ(f.layout().ny, 1);
  EXPECT_EQ(f.layout().nz, 1);
  EXPECT_EQ(f.field_size(), 22);
}

TEST(BoxIndex, GivenRandomBoxesOfMixedSizes_WhenQueried_ThenItFindsExactlyTheBoxesABruteForceScanFinds) {
  // Boxes from 1 to 24 cells per side anywhere in [-40, 120)³ (negative indices as periodic images
  // and ghost zones have), some empty; regions from a single cell to wider than the whole list.
  std::mt19937 rng(12345);
  std::uniform_int_distribution<Index> corner(-40, 119), side(1, 24), wide(1, 200);
  std::vector<Box> boxes;
  for (int n = 0; n < 400; ++n) {
    const IntVect lo{corner(rng), corner(rng), corner(rng)};
    boxes.push_back(Box{lo, lo + IntVect{side(rng) - 1, side(rng) - 1, side(rng) - 1}});
  }
  boxes.push_back(Box{});  // empty: never found
  const BoxIndex index(boxes);
  std::vector<int> found;
  for (int q = 0; q < 500; ++q) {
    const IntVect lo{corner(rng), corner(rng), corner(rng)};
    const Index s = q % 5 == 0 ? wide(rng) : side(rng);
    const Box region{lo, lo + IntVect{s - 1, s - 1, s - 1}};
    std::vector<int> expect;
    for (std::size_t n = 0; n < boxes.size(); ++n)
      if (boxes[n].intersects(region)) expect.push_back(static_cast<int>(n));
    index.query(region, found);
    EXPECT_EQ(found, expect) << "region " << region;
  }
  // Several regions at once: each box once, ascending.
  const std::vector<Box> regions{Box{{0, 0, 0}, {30, 30, 30}}, Box{{20, 20, 20}, {50, 50, 50}}};
  std::vector<int> expect;
  for (std::size_t n = 0; n < boxes.size(); ++n)
    if (boxes[n].intersects(regions[0]) || boxes[n].intersects(regions[1])) expect.push_back(static_cast<int>(n));
  index.query_any(regions, found);
  EXPECT_EQ(found, expect);
  EXPECT_TRUE(BoxIndex{}.query(regions[0]).empty());
}
