// Inter-level operators: limited conservative prolongation, restriction, time interpolation and the
// refluxing flux register, on 1 and several MPI ranks. Follows Berger & Colella (1989), JCP 82, 64.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "strata/core/sum.hpp"
#include "strata/mesh/interlevel.hpp"
#include "strata/mesh/level.hpp"

using namespace strata;

namespace {

IntVect ratio_for(int dim, Index r) { return {r, dim >= 2 ? r : 1, dim >= 3 ? r : 1}; }
IntVect in_active(int dim, Index n) { return {n, dim >= 2 ? n : 0, dim >= 3 ? n : 0}; }
Box cube(int dim, Index lo, Index hi) {
  return {{lo, dim >= 2 ? lo : 0, dim >= 3 ? lo : 0}, {hi, dim >= 2 ? hi : 0, dim >= 3 ? hi : 0}};
}

// Cell centre along one dimension in coarse cell widths, for a level refined by r.
double centre(Index i, Index r) { return (double(i) + 0.5) / double(r); }

double linear(int f, double x, double y, double z) { return 1.0 + f + (0.7 + 0.1 * f) * x - 0.3 * y + 0.45 * z; }

void fill_random(FieldSet& u, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> value(-1.0, 2.0);
  for (double& v : u.raw()) v = value(gen);
}

// [min, max] of coarse field f over the 3^d neighbourhood of cell c.
std::pair<double, double> neighbourhood(const FieldSet& coarse, int f, const IntVect& c, const IntVect& width) {
  double lo = coarse(f, c[0], c[1], c[2]), hi = lo;
  for_each_cell(Box{c, c}.grown(width), [&](Index i, Index j, Index k) {
    lo = std::min(lo, coarse(f, i, j, k));
    hi = std::max(hi, coarse(f, i, j, k));
  });
  return {lo, hi};
}

IntVect coarse_of(const IntVect& fine, const IntVect& ratio) {
  return {floor_div(fine[0], ratio[0]), floor_div(fine[1], ratio[1]), floor_div(fine[2], ratio[2])};
}

}  // namespace

// ---- index helpers ------------------------------------------------------------------------------

TEST(BoxHelpers, GivenTwoBoxes_WhenSubtracted_ThenThePiecesPartitionTheDifference) {
  std::mt19937 gen(11);
  std::uniform_int_distribution<Index> corner(-4, 6), extent(0, 6);
  for (int trial = 0; trial < 300; ++trial) {
    auto random_box = [&] {
      const IntVect lo{corner(gen), corner(gen), corner(gen)};
      return Box{lo, lo + IntVect{extent(gen), extent(gen), extent(gen)}};
    };
    const Box a = random_box();
    const std::vector<Box> cut{random_box(), random_box(), random_box()};
    const std::vector<Box> pieces = subtract_boxes(a, cut);
    Index cells = 0;
    for (std::size_t n = 0; n < pieces.size(); ++n) {
      EXPECT_TRUE(a.contains(pieces[n]));
      for (const Box& c : cut) EXPECT_FALSE(pieces[n].intersects(c));
      for (std::size_t m = n + 1; m < pieces.size(); ++m) EXPECT_FALSE(pieces[n].intersects(pieces[m]));
      cells += pieces[n].cells();
    }
    Index expected = 0;
    for_each_cell(a, [&](Index i, Index j, Index k) {
      bool in_cut = false;
      for (const Box& c : cut) in_cut = in_cut || c.contains(IntVect{i, j, k});
      if (!in_cut) ++expected;
    });
    EXPECT_EQ(cells, expected);
  }
}

TEST(BoxHelpers, GivenCells_WhenTakingTheirFaces_ThenTheBoxGrowsByOneFaceAlongTheDirection) {
  const Box cells{{2, 3, 4}, {5, 6, 7}};
  EXPECT_EQ(face_box(cells, 1), (Box{{2, 3, 4}, {5, 7, 7}}));
  EXPECT_TRUE(aligned_to_ratio(Box{{4, 2, 0}, {7, 5, 0}}, {2, 2, 1}));
  EXPECT_FALSE(aligned_to_ratio(Box{{4, 3, 0}, {7, 5, 0}}, {2, 2, 1}));
}

// ---- prolongation -------------------------------------------------------------------------------

class Prolongation : public ::testing::TestWithParam<std::tuple<int, Index>> {};

TEST_P(Prolongation, GivenLinearCoarseData_WhenProlongedIntoInteriorAndGhosts_ThenFineDataAreTheSameLinearFunction) {
  const auto [dim, r] = GetParam();
  const IntVect ratio = ratio_for(dim, r);
  FieldSet coarse(cube(dim, 0, 5), in_active(dim, 2), 2);
  for (int f = 0; f < 2; ++f)
    for_each_cell(coarse.grown(), [&](Index i, Index j, Index k) {
      coarse(f, i, j, k) = linear(f, centre(i, 1), centre(j, 1), centre(k, 1));
    });
  // Fine patch over coarse cells 1..2 with 3 ghost cells, which reach coarse cells 0..3 (-1..4 for
  // r = 2: negative indices), whose slope stencils lie in the coarse grown box.
  FieldSet fine(cube(dim, r, 3 * r - 1), in_active(dim, 3), 2);
  prolong(coarse, fine, fine.grown(), ratio, 0, 2);
  for (int f = 0; f < 2; ++f)
    for_each_cell(fine.grown(), [&](Index i, Index j, Index k) {
      const double exact = linear(f, centre(i, ratio[0]), centre(j, ratio[1]), centre(k, ratio[2]));
      ASSERT_NEAR(fine(f, i, j, k), exact, 1e-13) << "field " << f << " at " << IntVect{i, j, k};
    });
}

TEST_P(Prolongation, GivenRandomCoarseData_WhenProlonged_ThenEachCoarseCellIsTheMeanOfItsFineCellsAndNoExtremaAppear) {
  const auto [dim, r] = GetParam();
  const IntVect ratio = ratio_for(dim, r);
  const IntVect width = in_active(dim, 1);
  FieldSet coarse(cube(dim, 0, 5), width, 3);
  fill_random(coarse, 7u + unsigned(dim) * 10u + unsigned(r));
  const Box covered = cube(dim, 1, 4);
  FieldSet fine(covered.refined(ratio), in_active(dim, 2), 3);
  for (double& v : fine.raw()) v = NAN;
  prolong(coarse, fine, fine.interior(), ratio, 0, 3);
  const double inv_cells = 1.0 / double(ratio[0] * ratio[1] * ratio[2]);
  for (int f = 0; f < 3; ++f) {
    for_each_cell(covered, [&](Index i, Index j, Index k) {
      CompensatedSum sum;
      for_each_cell(Box{{i, j, k}, {i, j, k}}.refined(ratio),
                    [&](Index a, Index b, Index c) { sum.add(fine(f, a, b, c)); });
      ASSERT_NEAR(sum.value() * inv_cells, coarse(f, i, j, k), 1e-14) << "field " << f << " at " << IntVect{i, j, k};
    });
    for_each_cell(fine.interior(), [&](Index i, Index j, Index k) {
      const auto [lo, hi] = neighbourhood(coarse, f, coarse_of({i, j, k}, ratio), width);
      ASSERT_GE(fine(f, i, j, k), lo - 1e-14);
      ASSERT_LE(fine(f, i, j, k), hi + 1e-14);
    });
  }
}

TEST_P(Prolongation, GivenRandomCoarseData_WhenProlongedThenRestricted_ThenTheCoarseDataReturn) {
  const auto [dim, r] = GetParam();
  const IntVect ratio = ratio_for(dim, r);
  FieldSet coarse(cube(dim, 0, 5), in_active(dim, 1), 2);
  fill_random(coarse, 99u + unsigned(dim) * 10u + unsigned(r));
  const Box covered = cube(dim, 1, 4);
  FieldSet fine(covered.refined(ratio), in_active(dim, 1), 2);
  prolong(coarse, fine, fine.interior(), ratio, 0, 2);
  FieldSet back(cube(dim, 0, 5), in_active(dim, 1), 2);
  restrict_average(fine, back, covered, ratio, 0, 2);
  for (int f = 0; f < 2; ++f)
    for_each_cell(covered, [&](Index i, Index j, Index k) {
      ASSERT_NEAR(back(f, i, j, k), coarse(f, i, j, k), 1e-14);
    });
}

// The method evaluated directly, cell by cell, as written in docs/amr.md: MC slopes per dimension,
// one factor α ≤ 1 bounding every sub-cell by the extremes of the 3^d neighbourhood, then
// u_coarse + Σ_d slope_d · offset_d. prolong() computes the extremes by separable passes over
// whole rows; this checks it gives these values bit for bit.
double direct_prolongation(const FieldSet& coarse, int f, const IntVect& fine_cell, const IntVect& ratio) {
  const IntVect c = coarse_of(fine_cell, ratio);
  const double uc = coarse(f, c[0], c[1], c[2]);
  double s[3] = {0.0, 0.0, 0.0}, deviation = 0.0;
  IntVect width{0, 0, 0};
  for (int d = 0; d < 3; ++d) {
    if (ratio[d] == 1) continue;
    width[d] = 1;
    IntVect m = c, p = c;
    m[d] -= 1;
    p[d] += 1;
    const double left = coarse(f, m[0], m[1], m[2]), right = coarse(f, p[0], p[1], p[2]);
    if ((right - uc) * (uc - left) > 0.0) {
      const double central = 0.5 * (right - left);
      s[d] = std::copysign(std::min(std::fabs(central), 2.0 * std::min(std::fabs(right - uc), std::fabs(uc - left))), central);
    }
    deviation += std::fabs(s[d]) * double(ratio[d] - 1) / double(2 * ratio[d]);
  }
  if (deviation > 0.0) {
    const auto [lo, hi] = neighbourhood(coarse, f, c, width);
    const double alpha = std::min({1.0, (hi - uc) / deviation, (uc - lo) / deviation});
    for (double& sd : s) sd *= alpha;
  }
  double o[3];
  for (int d = 0; d < 3; ++d)
    o[d] = (double(fine_cell[d] - c[d] * ratio[d]) + 0.5) / double(ratio[d]) - 0.5;
  return uc + ((s[0] * o[0] + s[1] * o[1]) + s[2] * o[2]);
}

TEST_P(Prolongation, GivenRandomCoarseData_WhenProlongedIntoAnUnalignedRegion_ThenEveryValueIsTheDirectFormulaBitForBit) {
  const auto [dim, r] = GetParam();
  const IntVect ratio = ratio_for(dim, r);
  FieldSet coarse(cube(dim, 0, 6), in_active(dim, 2), 2);
  fill_random(coarse, 31u + unsigned(dim) * 10u + unsigned(r));
  // Plateaus too, where slopes vanish and the limiter's deviation is zero.
  for_each_cell(cube(dim, 4, 5), [&](Index i, Index j, Index k) { coarse(1, i, j, k) = 0.25; });
  FieldSet fine(cube(dim, r, 5 * r - 1), in_active(dim, 3), 2);
  prolong(coarse, fine, fine.grown(), ratio, 0, 2);
  for (int f = 0; f < 2; ++f)
    for_each_cell(fine.grown(), [&](Index i, Index j, Index k) {
      ASSERT_EQ(fine(f, i, j, k), direct_prolongation(coarse, f, {i, j, k}, ratio)) << "field " << f << " at " << IntVect{i, j, k};
    });
}

TEST_P(Prolongation, GivenSeveralDisjointRegions_WhenProlongedInOneCall_ThenEveryValueIsThatOfOneCallPerRegion) {
  const auto [dim, r] = GetParam();
  const IntVect ratio = ratio_for(dim, r);
  FieldSet coarse(cube(dim, 0, 6), in_active(dim, 2), 2);
  fill_random(coarse, 47u + unsigned(dim) * 10u + unsigned(r));
  for_each_cell(cube(dim, 4, 5), [&](Index i, Index j, Index k) { coarse(1, i, j, k) = 0.25; });
  FieldSet fine(cube(dim, r, 5 * r - 1), in_active(dim, 3), 2);
  for (unsigned seed = 1; seed <= 20; ++seed) {
    // The fine grown box cut into slabs along x, some of them dropped, each cut again along y: a
    // set of disjoint, unaligned regions far apart and side by side.
    std::mt19937 rng(seed);
    std::vector<Box> regions;
    const Box all = fine.grown();
    Index x = all.lo[0];
    while (x <= all.hi[0]) {
      const Index end = std::min(all.hi[0], x + Index(rng() % 5));
      Box slab = all;
      slab.lo[0] = x;
      slab.hi[0] = end;
      x = end + 1;
      if (rng() % 3 == 0) continue;
      if (dim > 1) {
        const Index cut = slab.lo[1] + Index(rng() % std::uint32_t(slab.length(1)));
        Box lower = slab, upper = slab;
        lower.hi[1] = cut - 1;
        upper.lo[1] = cut;
        if (!lower.empty() && rng() % 2 == 0) regions.push_back(lower);
        regions.push_back(upper);
      } else {
        regions.push_back(slab);
      }
    }
    if (regions.empty()) regions.push_back(all);
    FieldSet one(fine.interior(), in_active(dim, 3), 2), each(fine.interior(), in_active(dim, 3), 2);
    for (double& v : one.raw()) v = -3.0;
    for (double& v : each.raw()) v = -3.0;
    prolong(coarse, one, regions, ratio, 0, 2);
    for (const Box& region : regions) prolong(coarse, each, region, ratio, 0, 2);
    SCOPED_TRACE("seed " + std::to_string(seed) + ", " + std::to_string(regions.size()) + " regions");
    for (std::size_t n = 0; n < one.raw().size(); ++n) ASSERT_EQ(one.raw()[n], each.raw()[n]) << "entry " << n;
  }
}

INSTANTIATE_TEST_SUITE_P(DimensionsAndRatios, Prolongation,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(Index{2}, Index{4})));

TEST(Prolongation, GivenAStep_WhenProlonged_ThenFineValuesStayWithinTheStepAndTheStepStaysSharp) {
  for (int dim = 1; dim <= 3; ++dim) {
    const IntVect ratio = ratio_for(dim, 2);
    FieldSet coarse(cube(dim, 0, 7), in_active(dim, 2), 1);
    // A diagonal step (a plane step in 1D): 0 below i + j + k = 6, 1 above.
    for_each_cell(coarse.grown(), [&](Index i, Index j, Index k) { coarse(0, i, j, k) = i + j + k > 6 ? 1.0 : 0.0; });
    FieldSet fine(cube(dim, 0, 7).refined(ratio), in_active(dim, 2), 1);
    prolong(coarse, fine, fine.grown(), ratio, 0, 1);
    for_each_cell(fine.grown(), [&](Index i, Index j, Index k) {
      ASSERT_GE(fine(0, i, j, k), 0.0) << dim << "D at " << IntVect{i, j, k};
      ASSERT_LE(fine(0, i, j, k), 1.0) << dim << "D at " << IntVect{i, j, k};
    });
    if (dim == 1) {
      // Both cells at the step are extrema of their neighbourhood in the one-sided sense: flat.
      for (Index i = 0; i < 16; ++i) EXPECT_EQ(fine(0, i, 0, 0), i < 14 ? 0.0 : 1.0);
    }
  }
}

TEST(Prolongation, GivenAFieldRange_WhenProlonged_ThenOnlyThoseFieldsAreWritten) {
  FieldSet coarse(cube(2, 0, 3), in_active(2, 1), 3);
  fill_random(coarse, 5u);
  FieldSet fine(cube(2, 2, 5), in_active(2, 0), 3);
  for (double& v : fine.raw()) v = -7.0;
  prolong(coarse, fine, fine.interior(), ratio_for(2, 2), 1, 2);
  for_each_cell(fine.interior(), [&](Index i, Index j, Index k) {
    EXPECT_EQ(fine(0, i, j, k), -7.0);
    EXPECT_NE(fine(1, i, j, k), -7.0);
    EXPECT_EQ(fine(2, i, j, k), -7.0);
  });
}

TEST(Prolongation, GivenCoarseDataWithoutTheSlopeStencil_WhenProlonged_ThenItIsRefused) {
  FieldSet coarse(cube(2, 0, 3), in_active(2, 0), 1);
  FieldSet fine(cube(2, 0, 7), in_active(2, 0), 1);
  EXPECT_THROW(prolong(coarse, fine, fine.interior(), ratio_for(2, 2), 0, 1), std::invalid_argument);
  EXPECT_NO_THROW(prolong(coarse, fine, cube(2, 2, 5), ratio_for(2, 2), 0, 1));
}

// ---- restriction and time interpolation ---------------------------------------------------------

TEST(Restriction, GivenFineData_WhenAveraged_ThenEachCoarseCellIsTheVolumeAverage) {
  const IntVect ratio{4, 2, 1};  // per-dimension ratios
  FieldSet fine(Box{{0, 0, 0}, {15, 7, 0}}, {1, 1, 0}, 1);
  for_each_cell(fine.grown(), [&](Index i, Index j, Index k) { fine(0, i, j, k) = double(i * i) + 3.0 * double(j); });
  FieldSet coarse(Box{{0, 0, 0}, {3, 3, 0}}, {1, 1, 0}, 1);
  restrict_average(fine, coarse, coarse.interior(), ratio, 0, 1);
  for_each_cell(coarse.interior(), [&](Index i, Index j, Index) {
    double sum = 0.0;
    for (Index a = 4 * i; a < 4 * i + 4; ++a)
      for (Index b = 2 * j; b < 2 * j + 2; ++b) sum += double(a * a) + 3.0 * double(b);
    EXPECT_DOUBLE_EQ(coarse(0, i, j, 0), sum / 8.0);
  });
  EXPECT_THROW(restrict_average(fine, coarse, coarse.grown(), ratio, 0, 1), std::invalid_argument);
}

TEST(TimeInterpolation, GivenDataLinearInTime_WhenInterpolated_ThenTheIntermediateStateIsExactAndTheEndsBitwise) {
  const Box box = cube(2, 0, 5);
  FieldSet old_state(box, in_active(2, 2), 2), new_state(box, in_active(2, 2), 2), out(box, in_active(2, 2), 2);
  auto state = [](int f, Index i, Index j, double t) { return 1.0 + f + 0.1 * double(i) - 0.2 * double(j) + (2.0 + f) * t; };
  const double t0 = 0.3, t1 = 0.7;
  for (int f = 0; f < 2; ++f)
    for_each_cell(old_state.grown(), [&](Index i, Index j, Index k) {
      old_state(f, i, j, k) = state(f, i, j, t0);
      new_state(f, i, j, k) = state(f, i, j, t1);
    });
  const double t = 0.45;
  interpolate_time(old_state, new_state, (t - t0) / (t1 - t0), out, out.grown());
  for (int f = 0; f < 2; ++f)
    for_each_cell(out.grown(), [&](Index i, Index j, Index k) { EXPECT_NEAR(out(f, i, j, k), state(f, i, j, t), 1e-14); });
  interpolate_time(old_state, new_state, 0.0, out, out.grown());
  EXPECT_EQ(out.raw(), old_state.raw());
  interpolate_time(old_state, new_state, 1.0, out, out.grown());
  EXPECT_EQ(out.raw(), new_state.raw());
}

// ---- two-level hierarchies: restriction across ranks and refluxing ------------------------------

namespace {

struct Hierarchy {
  Geometry geometry;
  IntVect ratio;
  std::vector<Box> covered;  // the fine boxes in coarse index space
  std::unique_ptr<Level> coarse, fine;

  bool is_covered(const IntVect& c) const {
    for (const Box& b : covered)
      if (b.contains(c)) return true;
    return false;
  }
};

// Coarse tiles of `tile` cells owned round-robin; fine patches on `fine_boxes` (coarse index space)
// owned by the next rank, so that on several ranks fine and coarse data live apart.
Hierarchy make_hierarchy(int dim, Index n, Index r, Boundary boundary, Index tile, const std::vector<Box>& fine_boxes,
                         int num_fields) {
  Hierarchy h;
  h.geometry.root_dims = {n, dim >= 2 ? n : 1, dim >= 3 ? n : 1};
  for (auto& face : h.geometry.boundary) face = {boundary, boundary};
  h.ratio = ratio_for(dim, r);
  h.covered = fine_boxes;
  const Comm comm = Comm::world();
  std::vector<FieldInfo> fields;
  for (int m = 0; m < num_fields; ++m) fields.push_back({"q" + std::to_string(m), -1});
  const std::vector<Box> tiles = tile_box(h.geometry.root_box(), tile, 2);
  std::vector<int> owner;
  for (std::size_t p = 0; p < tiles.size(); ++p) owner.push_back(int(p) % comm.size());
  h.coarse = std::make_unique<Level>(h.geometry, 0, IntVect{1, 1, 1}, tiles, owner, h.geometry.ghosts(1), fields, comm);
  std::vector<Box> fine;
  std::vector<int> fine_owner;
  for (std::size_t p = 0; p < fine_boxes.size(); ++p) {
    fine.push_back(fine_boxes[p].refined(h.ratio));
    fine_owner.push_back(int(p + 1) % comm.size());
  }
  h.fine = std::make_unique<Level>(h.geometry, 1, h.ratio, fine, fine_owner, h.geometry.ghosts(1), fields, comm);
  return h;
}

double initial_value(int m, Index i, Index j, Index k) {
  return 3.0 + m + 0.5 * std::sin(0.3 * double(i) + 0.5 * double(j) + 0.7 * double(k) + m);
}

void fill_level(Level& level, double scale) {
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    for (int m = 0; m < u.num_fields(); ++m)
      for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
        u(m, i, j, k) = initial_value(m, i, j, k) * scale;
      });
  }
}

// Wraps a face index into [0, n) along periodic dimensions, so flux fields are periodic.
struct Wrap {
  IntVect period{0, 0, 0};  // 0 where not periodic
  IntVect operator()(IntVect f) const {
    for (int d = 0; d < 3; ++d)
      if (period[d] > 0) f[d] = ((f[d] % period[d]) + period[d]) % period[d];
    return f;
  }
};

Wrap wrap_for(const Level& level) {
  Wrap w;
  for (int d = 0; d < 3; ++d)
    if (level.geometry().active(d) && level.geometry().periodic(d)) w.period[d] = level.domain().length(d);
  return w;
}

double coarse_flux(int m, int d, const IntVect& face) {
  return 1.0 + m + 0.5 * std::sin(0.7 * double(face[0]) + 1.3 * double(face[1]) + 0.4 * double(face[2]) + 0.9 * d + 0.3 * m);
}
double other_fine_flux(int m, int d, int step, const IntVect& face) {
  return 2.0 + m +
         0.4 * std::cos(0.37 * double(face[0]) - 0.91 * double(face[1]) + 0.23 * double(face[2]) + 0.5 * d + 1.7 * step + 0.2 * m);
}

// One conservative update u -= dt/dx_d (F(i + e_d) - F(i)) of every local patch of `level` with the
// face fluxes flux(m, d, global face), each patch's flux arrays handed to `record` afterwards.
template <class FluxFn, class Record>
void step_level(Level& level, double dt, FluxFn&& flux, Record&& record) {
  const Wrap wrap = wrap_for(level);
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    const Box& box = level.box(p);
    const int nf = u.num_fields();
    for (int d = 0; d < 3; ++d) {
      if (!level.geometry().active(d)) continue;
      const Box faces = face_box(box, d);
      const ArrayLayout layout(faces, {0, 0, 0});
      const Index stride = faces.cells();
      std::vector<double> f(static_cast<std::size_t>(stride * nf));
      for (int m = 0; m < nf; ++m)
        for_each_cell(faces, [&](Index i, Index j, Index k) {
          f[static_cast<std::size_t>(m * stride + layout.index(i, j, k))] = flux(m, d, wrap({i, j, k}));
        });
      IntVect e{0, 0, 0};
      e[d] = 1;
      const double factor = dt / level.dx(d);
      for (int m = 0; m < nf; ++m)
        for_each_cell(box, [&](Index i, Index j, Index k) {
          const double high = f[static_cast<std::size_t>(m * stride + layout.index(i + e[0], j + e[1], k + e[2]))];
          const double low = f[static_cast<std::size_t>(m * stride + layout.index(i, j, k))];
          u(m, i, j, k) -= factor * (high - low);
        });
      record(p, d, faces, f.data());
    }
  }
}

// Σ over uncovered coarse cells of u V_c plus Σ over fine cells of u V_f, per field, all ranks.
std::vector<double> composite_total(const Hierarchy& h) {
  const int nf = h.coarse->num_fields();
  std::vector<CompensatedSum> sums(static_cast<std::size_t>(nf));
  const double vc = h.coarse->dx(0) * h.coarse->dx(1) * h.coarse->dx(2);
  const double vf = h.fine->dx(0) * h.fine->dx(1) * h.fine->dx(2);
  for (int p : h.coarse->local_patches()) {
    const FieldSet& u = h.coarse->data(p);
    for (int m = 0; m < nf; ++m)
      for_each_cell(h.coarse->box(p), [&](Index i, Index j, Index k) {
        if (!h.is_covered({i, j, k})) sums[static_cast<std::size_t>(m)].add(u(m, i, j, k) * vc);
      });
  }
  for (int p : h.fine->local_patches()) {
    const FieldSet& u = h.fine->data(p);
    for (int m = 0; m < nf; ++m)
      for_each_cell(h.fine->box(p), [&](Index i, Index j, Index k) { sums[static_cast<std::size_t>(m)].add(u(m, i, j, k) * vf); });
  }
  std::vector<double> totals;
  for (const CompensatedSum& s : sums) totals.push_back(s.value());
  h.coarse->comm().sum(totals);
  return totals;
}

// Σ over all coarse cells of u V_c, per field, all ranks.
std::vector<double> coarse_total(const Hierarchy& h) {
  const int nf = h.coarse->num_fields();
  std::vector<CompensatedSum> sums(static_cast<std::size_t>(nf));
  const double vc = h.coarse->dx(0) * h.coarse->dx(1) * h.coarse->dx(2);
  for (int p : h.coarse->local_patches())
    for (int m = 0; m < nf; ++m)
      for_each_cell(h.coarse->box(p), [&](Index i, Index j, Index k) {
        sums[static_cast<std::size_t>(m)].add(h.coarse->data(p)(m, i, j, k) * vc);
      });
  std::vector<double> totals;
  for (const CompensatedSum& s : sums) totals.push_back(s.value());
  h.coarse->comm().sum(totals);
  return totals;
}

// Net outflow dt Σ (F A_c) through the domain's faces (all coarse: the fine patches of the
// non-periodic tests stay inside), per field.
std::vector<double> boundary_outflow(const Hierarchy& h, double dt) {
  const Level& level = *h.coarse;
  const Box& domain = level.domain();
  std::vector<double> out(static_cast<std::size_t>(level.num_fields()), 0.0);
  for (int d = 0; d < 3; ++d) {
    if (!level.geometry().active(d) || level.geometry().periodic(d)) continue;
    double area = 1.0;
    for (int e = 0; e < 3; ++e)
      if (e != d) area *= level.dx(e);
    for (int side = 0; side < 2; ++side) {
      Box faces = face_box(domain, d);
      faces.lo[d] = faces.hi[d] = side == 0 ? domain.lo[d] : domain.hi[d] + 1;
      for (int m = 0; m < level.num_fields(); ++m)
        for_each_cell(faces, [&](Index i, Index j, Index k) {
          out[static_cast<std::size_t>(m)] += (side == 0 ? -1.0 : 1.0) * dt * area * coarse_flux(m, d, {i, j, k});
        });
    }
  }
  return out;
}

std::vector<std::vector<double>> snapshot(const Level& level) {
  std::vector<std::vector<double>> data(static_cast<std::size_t>(level.num_patches()));
  for (int p : level.local_patches()) data[static_cast<std::size_t>(p)] = level.data(p).raw();
  return data;
}

enum class FineFlux { Different, SameAsCoarse };

// A coarse step dt with the coarse flux field, two fine sub-steps dt/2 with `fine_kind` fluxes,
// restriction and reflux; checks the composite conservation (or, with equal fluxes, a zero
// correction) and that only uncovered cells next to the fine region change.
void run_reflux_toy(Hierarchy& h, FineFlux fine_kind) {
  const int nf = h.coarse->num_fields();
  fill_level(*h.coarse, 1.0);
  fill_level(*h.fine, 1.01);  // the fine level need not agree with the coarse one initially
  const std::vector<double> before = composite_total(h);

  FluxRegister reg(*h.coarse, *h.fine, nf);
  reg.reset();
  const double dt = 0.01;
  step_level(*h.coarse, dt, coarse_flux, [&](int q, int d, const Box& faces, const double* flux) {
    reg.add_coarse(q, d, faces, flux, dt);
  });
  const IntVect ratio = h.ratio;
  for (int step = 0; step < 2; ++step) {
    auto fine_flux = [&](int m, int d, const IntVect& face) {
      if (fine_kind == FineFlux::SameAsCoarse && face[d] % ratio[d] == 0) {
        IntVect coarse_face = coarse_of(face, ratio);
        return coarse_flux(m, d, coarse_face);
      }
      return other_fine_flux(m, d, step, face);
    };
    step_level(*h.fine, 0.5 * dt, fine_flux, [&](int p, int d, const Box& faces, const double* flux) {
      reg.add_fine(p, d, faces, flux, 0.5 * dt);
    });
  }
  const std::vector<double> unrefluxed = composite_total(h);
  const auto unrefluxed_coarse = snapshot(*h.coarse);
  reg.reflux(*h.coarse);
  const std::vector<double> after = composite_total(h);
  average_down(*h.fine, *h.coarse, 0, nf);
  const std::vector<double> restricted = coarse_total(h);
  const std::vector<double> outflow = boundary_outflow(h, dt);

  const Wrap wrap = wrap_for(*h.coarse);
  for (int m = 0; m < nf; ++m) {
    const std::size_t fm = static_cast<std::size_t>(m);
    const double tolerance = 1e-13 * std::fabs(before[fm]);
    EXPECT_NEAR(after[fm], before[fm] - outflow[fm], tolerance) << "field " << m;
    EXPECT_NEAR(restricted[fm], after[fm], tolerance) << "field " << m;
    if (fine_kind == FineFlux::Different) {
      EXPECT_GT(std::fabs(unrefluxed[fm] - (before[fm] - outflow[fm])), 1e-6) << "the toy must need refluxing";
    }
  }
  // Only uncovered cells with a covered face neighbour may change, and not at all with equal fluxes.
  for (int q : h.coarse->local_patches()) {
    const FieldSet& u = h.coarse->data(q);
    const std::vector<double>& old = unrefluxed_coarse[static_cast<std::size_t>(q)];
    for (int m = 0; m < nf; ++m)
      for_each_cell(h.coarse->box(q), [&](Index i, Index j, Index k) {
        const IntVect c{i, j, k};
        if (h.is_covered(c)) return;
        bool next_to_fine = false;
        for (int d = 0; d < 3; ++d) {
          if (!h.coarse->geometry().active(d)) continue;
          for (int s = -1; s <= 1; s += 2) {
            IntVect n = c;
            n[d] += s;
            next_to_fine = next_to_fine || h.is_covered(wrap(n));
          }
        }
        const double was = old[static_cast<std::size_t>(m * u.field_size() + u.layout().index(i, j, k))];
        if (!next_to_fine || fine_kind == FineFlux::SameAsCoarse) {
          EXPECT_NEAR(u(m, i, j, k), was, 1e-14) << "field " << m << " at " << c;
        } else {
          EXPECT_NE(u(m, i, j, k), was) << "field " << m << " at " << c;
        }
      });
  }
}

}  // namespace

TEST(FluxRegister, GivenAnLShapedFineRegion_WhenBuilt_ThenItHoldsExactlyThePerimeterFaces) {
  // Two fine patches forming an L (the 8×8 square [4,11]² minus its 4×4 corner [8,11]²): 32 faces
  // around it; the face the two patches share is no interface.
  Hierarchy h = make_hierarchy(2, 16, 2, Boundary::Outflow, 8, {Box{{4, 4, 0}, {7, 11, 0}}, Box{{8, 4, 0}, {11, 7, 0}}}, 1);
  const FluxRegister reg(*h.coarse, *h.fine, 1);
  EXPECT_EQ(reg.num_faces(), 32);
  for (const FluxRegister::Interface& face : reg.interfaces()) {
    EXPECT_TRUE(h.coarse->box(face.coarse_patch).contains(face.cells));
    for_each_cell(face.cells, [&](Index i, Index j, Index k) { EXPECT_FALSE(h.is_covered({i, j, k})); });
  }
}

TEST(FluxRegister, GivenAFinePatchAtAPeriodicFace_WhenBuilt_ThenTheInterfaceWrapsToThePeriodicImage) {
  Hierarchy h = make_hierarchy(1, 16, 2, Boundary::Periodic, 8, {Box{{0, 0, 0}, {3, 0, 0}}}, 1);
  const FluxRegister reg(*h.coarse, *h.fine, 1);
  ASSERT_EQ(reg.num_faces(), 2);
  bool wrapped = false;
  for (const FluxRegister::Interface& face : reg.interfaces())
    if (face.side == 0) {
      EXPECT_EQ(face.cells, (Box{{15, 0, 0}, {15, 0, 0}}));
      EXPECT_EQ(face.shift, (IntVect{16, 0, 0}));
      wrapped = true;
    }
  EXPECT_TRUE(wrapped);
  // Without periodicity the face on the domain boundary is no interface.
  Hierarchy open = make_hierarchy(1, 16, 2, Boundary::Outflow, 8, {Box{{0, 0, 0}, {3, 0, 0}}}, 1);
  EXPECT_EQ(FluxRegister(*open.coarse, *open.fine, 1).num_faces(), 1);
}

TEST(FluxRegister, GivenAFineLevelOutsideTheCoarseBoxes_WhenBuilt_ThenItIsRefused) {
  const Comm comm = Comm::world();
  const std::vector<Box> coarse{Box{{0, 0, 0}, {7, 0, 0}}};
  const std::vector<Box> fine{Box{{12, 0, 0}, {15, 0, 0}}};  // coarse cells 6..7; cell 8 is uncovered
  EXPECT_THROW(FluxRegister(coarse, {0}, fine, {0}, {2, 1, 1}, Box{{0, 0, 0}, {15, 0, 0}}, {false, false, false},
                            {1.0 / 16, 1.0, 1.0}, 1, comm),
               std::invalid_argument);
}

TEST(FluxRegister, Given1DFinePatchesWithDifferentFluxes_WhenRefluxed_ThenTheCompositeChangesOnlyByTheBoundaryFluxes) {
  // Two fine patches with a one-cell coarse gap between them: that cell takes two corrections.
  Hierarchy h = make_hierarchy(1, 16, 2, Boundary::Outflow, 4, {Box{{5, 0, 0}, {7, 0, 0}}, Box{{9, 0, 0}, {10, 0, 0}}}, 2);
  run_reflux_toy(h, FineFlux::Different);
}

TEST(FluxRegister, Given1DPeriodicFinePatchAcrossTheBoundary_WhenRefluxed_ThenTheCompositeIsConserved) {
  for (Index r : {Index{2}, Index{4}}) {
    Hierarchy h = make_hierarchy(1, 16, r, Boundary::Periodic, 4, {Box{{0, 0, 0}, {3, 0, 0}}, Box{{12, 0, 0}, {13, 0, 0}}}, 2);
    run_reflux_toy(h, FineFlux::Different);
  }
}

TEST(FluxRegister, Given2DLShapedFineRegionWithDifferentFluxes_WhenRefluxed_ThenTheCompositeChangesOnlyByTheBoundaryFluxes) {
  for (Index r : {Index{2}, Index{4}}) {
    Hierarchy h = make_hierarchy(2, 16, r, Boundary::Outflow, 8,
                                 {Box{{4, 4, 0}, {7, 11, 0}}, Box{{8, 4, 0}, {11, 7, 0}}, Box{{12, 10, 0}, {13, 13, 0}}}, 3);
    run_reflux_toy(h, FineFlux::Different);
  }
}

TEST(FluxRegister, Given2DPeriodicFinePatchAtACorner_WhenRefluxed_ThenTheCompositeIsConserved) {
  Hierarchy h = make_hierarchy(2, 16, 2, Boundary::Periodic, 8, {Box{{0, 0, 0}, {3, 5, 0}}, Box{{12, 8, 0}, {15, 11, 0}}}, 2);
  run_reflux_toy(h, FineFlux::Different);
}

TEST(FluxRegister, Given3DFinePatch_WhenRefluxed_ThenTheCompositeChangesOnlyByTheBoundaryFluxes) {
  Hierarchy h = make_hierarchy(3, 8, 2, Boundary::Outflow, 4, {Box{{2, 2, 2}, {5, 3, 5}}}, 1);
  run_reflux_toy(h, FineFlux::Different);
}

TEST(FluxRegister, GivenFineFluxesEqualToTheCoarseOnes_WhenRefluxed_ThenTheCorrectionIsZero) {
  Hierarchy h1 = make_hierarchy(1, 16, 2, Boundary::Outflow, 4, {Box{{5, 0, 0}, {10, 0, 0}}}, 2);
  run_reflux_toy(h1, FineFlux::SameAsCoarse);
  for (Index r : {Index{2}, Index{4}}) {
    Hierarchy h2 = make_hierarchy(2, 16, r, Boundary::Outflow, 8, {Box{{4, 4, 0}, {7, 11, 0}}, Box{{8, 4, 0}, {11, 7, 0}}}, 2);
    run_reflux_toy(h2, FineFlux::SameAsCoarse);
  }
}

TEST(AverageDown, GivenFinePatchesOnOtherRanks_WhenAveragedDown_ThenCoveredCoarseCellsHoldTheFineAveragesAndTheRestIsUntouched) {
  Hierarchy h = make_hierarchy(2, 16, 2, Boundary::Outflow, 8, {Box{{2, 6, 0}, {9, 9, 0}}, Box{{10, 6, 0}, {13, 13, 0}}}, 2);
  fill_level(*h.coarse, -1.0);
  for (int p : h.fine->local_patches()) {
    FieldSet& u = h.fine->data(p);
    for (int m = 0; m < 2; ++m)
      for_each_cell(u.grown(), [&](Index i, Index j, Index k) { u(m, i, j, k) = linear(m, centre(i, 2), centre(j, 2), 0.0); });
  }
  average_down(*h.fine, *h.coarse, 0, 2);
  for (int q : h.coarse->local_patches()) {
    const FieldSet& u = h.coarse->data(q);
    for (int m = 0; m < 2; ++m)
      for_each_cell(h.coarse->box(q), [&](Index i, Index j, Index k) {
        const double expected = h.is_covered({i, j, k}) ? linear(m, centre(i, 1), centre(j, 1), 0.0) : -initial_value(m, i, j, k);
        EXPECT_NEAR(u(m, i, j, k), expected, 1e-14) << IntVect{i, j, k};
      });
  }
  // Under mpirun (mpi.unit_ranks) a fine patch and a coarse patch under it belong to different
  // ranks, so the averages travel over MPI.
  const Comm comm = Comm::world();
  if (comm.size() > 1) {
    int remote = 0;
    for (int p = 0; p < h.fine->num_patches(); ++p)
      for (int q = 0; q < h.coarse->num_patches(); ++q)
        if (h.fine->box(p).coarsened(h.ratio).intersects(h.coarse->box(q)) &&
            h.fine->owner()[static_cast<std::size_t>(p)] != h.coarse->owner()[static_cast<std::size_t>(q)])
          ++remote;
    EXPECT_GT(remote, 0);
  }
}

TEST(FluxRegister, GivenAnInterfaceCell_WhenAskedForTheFineCellsBehindItsFace_ThenTheyAreTheFineLayerAcrossThatFace) {
  // Periodic 1D: the fine patch over coarse cells 0..3 (fine 0..7) has its low face against coarse
  // cell 15's periodic image: behind that face is fine cell 0; behind coarse cell 4's face, fine cell 7.
  Hierarchy h = make_hierarchy(1, 16, 2, Boundary::Periodic, 8, {Box{{0, 0, 0}, {3, 0, 0}}}, 1);
  const FluxRegister reg(*h.coarse, *h.fine, 1);
  for (std::size_t n = 0; n < reg.interfaces().size(); ++n) {
    const FluxRegister::Interface& face = reg.interfaces()[n];
    const Box behind = reg.fine_cells(static_cast<int>(n), face.cells.lo);
    EXPECT_EQ(behind, face.side == 0 ? (Box{{0, 0, 0}, {0, 0, 0}}) : (Box{{7, 0, 0}, {7, 0, 0}}));
  }
  // 2D L-shaped region, ratios 2 and 4: each face's fine cells are the r cells of one fine layer,
  // inside the fine patch, whose coarse parent is the cell's neighbour across the face.
  for (Index r : {Index{2}, Index{4}}) {
    Hierarchy l = make_hierarchy(2, 16, r, Boundary::Periodic, 8, {Box{{4, 4, 0}, {7, 11, 0}}, Box{{8, 4, 0}, {11, 7, 0}}}, 1);
    const FluxRegister reg2(*l.coarse, *l.fine, 1);
    Index checked = 0;
    for (std::size_t n = 0; n < reg2.interfaces().size(); ++n) {
      const FluxRegister::Interface& face = reg2.interfaces()[n];
      for_each_cell(face.cells, [&](Index i, Index j, Index k) {
        const IntVect cell{i, j, k};
        const Box behind = reg2.fine_cells(static_cast<int>(n), cell);
        EXPECT_EQ(behind.cells(), r);
        EXPECT_EQ(behind.length(face.dir), 1);
        EXPECT_TRUE(l.fine->box(face.fine_patch).contains(behind));
        IntVect parent = cell - face.shift;
        parent[face.dir] += face.side == 0 ? 1 : -1;
        EXPECT_EQ(behind.coarsened(l.ratio), (Box{parent, parent}));
        ++checked;
      });
    }
    EXPECT_EQ(checked, reg2.num_faces());
    EXPECT_THROW(reg2.fine_cells(0, IntVect{15, 15, 0}), std::invalid_argument);
  }
}
