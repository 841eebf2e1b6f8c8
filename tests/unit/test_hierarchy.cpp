// The AMR hierarchy: level management, proper nesting, old state and the coarse-fine ghost fill
// (sibling copies, space-time interpolation from the parent, physical faces; Berger & Colella 1989).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "strata/mesh/hierarchy.hpp"
#include "strata/mesh/interlevel.hpp"

using namespace strata;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr Index kGhosts = 4;

Box make_box(int dim, std::array<Index, 2> x, std::array<Index, 2> y, std::array<Index, 2> z) {
  return {{x[0], dim >= 2 ? y[0] : 0, dim >= 3 ? z[0] : 0}, {x[1], dim >= 2 ? y[1] : 0, dim >= 3 ? z[1] : 0}};
}

std::vector<FieldInfo> test_fields() {
  return {{"density", -1}, {"momentum_x", 0}, {"momentum_y", 1}, {"momentum_z", 2}};
}

Geometry make_geometry(int dim, Index n, std::array<std::array<Boundary, 2>, 3> faces) {
  Geometry g;
  g.root_dims = {n, dim >= 2 ? n : 1, dim >= 3 ? n : 1};
  g.boundary = faces;
  return g;
}

std::unique_ptr<Hierarchy> make_hierarchy(const Geometry& geometry, Index ratio, const Comm& comm) {
  return std::make_unique<Hierarchy>(geometry, ratio, test_fields(), kGhosts, tile_box(geometry.root_box(), 8, 4),
                                     comm);
}

// A linear function of the cell centre, periodic-wrapped where `jump[d]` >= 0: the coordinate is
// measured from jump[d] modulo the domain length (1), so the data are linear across the periodic
// face and jump at x = jump[d] instead. `time` adds a constant per field: 0 old, 1 new.
struct Linear {
  std::array<double, 3> jump{-1.0, -1.0, -1.0};
  std::array<double, 3> use{1.0, 1.0, 1.0};  // 0 makes the data constant along that dimension

  static double gradient(int f, int d) {
    const double g[3] = {0.7 + 0.1 * f, -0.3 + 0.05 * f, 0.45 - 0.1 * f};
    return g[d];
  }
  double operator()(const Level& level, int f, const IntVect& c, double time) const {
    double v = 1.0 + f + time * (0.25 + 0.5 * f);
    for (int d = 0; d < 3; ++d) {
      if (!level.geometry().active(d)) continue;
      double x = level.centre(d, c[d]);
      if (jump[static_cast<std::size_t>(d)] >= 0.0) {
        x -= jump[static_cast<std::size_t>(d)];
        x -= std::floor(x);
      }
      v += use[static_cast<std::size_t>(d)] * gradient(f, d) * x;
    }
    return v;
  }
};

double tag(int patch, int f) { return 1000.0 * (patch + 1) + 10.0 * f; }
double inflow_value(int f) { return -7.0 - f; }

void inflow_fill(FieldSet& u, int /*dim*/, int /*side*/, const Box& region) {
  for (int f = 0; f < u.num_fields(); ++f)
    for_each_cell(region, [&](Index i, Index j, Index k) { u(f, i, j, k) = inflow_value(f); });
}

// Interior from `value(patch, f, cell)`, ghosts NaN (so a ghost nobody fills is seen).
template <class F>
void set_level_data(Level& level, F&& value) {
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    for (int f = 0; f < u.num_fields(); ++f)
      for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
        u(f, i, j, k) = u.interior().contains(IntVect{i, j, k}) ? value(p, f, IntVect{i, j, k}) : kNaN;
      });
  }
}

bool outside_nonperiodic(const Level& level, const IntVect& c, int d) {
  const Geometry& g = level.geometry();
  return g.active(d) && !g.periodic(d) && (c[d] < level.domain().lo[d] || c[d] > level.domain().hi[d]);
}

std::vector<IntVect> shifts_of(const Level& level) {
  std::vector<IntVect> shifts;
  const Geometry& g = level.geometry();
  for (Index sz = -1; sz <= 1; ++sz)
    for (Index sy = -1; sy <= 1; ++sy)
      for (Index sx = -1; sx <= 1; ++sx) {
        const Index s[3] = {sx, sy, sz};
        bool ok = true;
        for (int d = 0; d < 3; ++d)
          if (s[d] != 0 && (!g.active(d) || !g.periodic(d))) ok = false;
        if (ok)
          shifts.push_back(
              {sx * level.domain().length(0), sy * level.domain().length(1), sz * level.domain().length(2)});
      }
  return shifts;
}

struct GhostCounts {
  Index sibling = 0, interpolated = 0, physical = 0, periodic_interpolated = 0;
};

// Checks every ghost cell of every local patch of `level` after a fill:
//  - beyond a non-periodic face: the boundary rule of the last face the fill passes (x, y, z
//    order), applied to the array's own values (inflow: inflow_value);
//  - covered by a sibling or a periodic image: sibling(q, cell in q, f);
//  - otherwise: interpolated(f, cell).
template <class Sibling, class Interpolated>
GhostCounts check_ghosts(const Level& level, Sibling&& sibling, Interpolated&& interpolated, double tolerance) {
  GhostCounts counts;
  const std::vector<IntVect> shifts = shifts_of(level);
  const Geometry& g = level.geometry();
  for (int p : level.local_patches()) {
    const FieldSet& u = level.data(p);
    for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
      const IntVect c{i, j, k};
      if (u.interior().contains(c)) return;
      int last = -1;
      for (int d = 0; d < 3; ++d)
        if (outside_nonperiodic(level, c, d)) last = d;
      for (int f = 0; f < u.num_fields(); ++f) {
        const double got = u(f, i, j, k);
        double expected = kNaN;
        if (last >= 0) {
          const int side = c[last] < level.domain().lo[last] ? 0 : 1;
          const Boundary kind = g.boundary[static_cast<std::size_t>(last)][static_cast<std::size_t>(side)];
          if (kind == Boundary::Inflow) {
            expected = inflow_value(f);
          } else {
            IntVect from = c;
            const Index lo = level.domain().lo[last], hi = level.domain().hi[last];
            if (kind == Boundary::Outflow)
              from[last] = side == 0 ? lo : hi;
            else
              from[last] = side == 0 ? 2 * lo - 1 - c[last] : 2 * hi + 1 - c[last];
            const bool normal = level.fields()[static_cast<std::size_t>(f)].vector_component == last;
            const double sign = (kind == Boundary::Reflecting && normal) ? -1.0 : 1.0;
            expected = sign * u(f, from[0], from[1], from[2]);
          }
          if (f == 0) ++counts.physical;
        } else {
          int owner = -1;
          IntVect source;
          for (int q = 0; q < level.num_patches() && owner < 0; ++q)
            for (const IntVect& s : shifts)
              if (level.box(q).shifted(s).contains(c)) {
                owner = q;
                source = c - s;
                break;
              }
          if (owner >= 0) {
            expected = sibling(owner, source, f);
            if (f == 0) ++counts.sibling;
          } else {
            expected = interpolated(f, c);
            if (f == 0) {
              ++counts.interpolated;
              if (!level.domain().contains(c)) ++counts.periodic_interpolated;
            }
          }
        }
        const double scale = std::max(1.0, std::fabs(expected));
        EXPECT_NEAR(got, expected, tolerance * scale)
            << "level " << level.index() << " patch " << p << " field " << f << " cell " << c;
      }
    });
  }
  return counts;
}

GhostCounts total(const GhostCounts& a, const Comm& comm) {
  GhostCounts s;
  s.sibling = comm.sum(std::int64_t{a.sibling});
  s.interpolated = comm.sum(std::int64_t{a.interpolated});
  s.physical = comm.sum(std::int64_t{a.physical});
  s.periodic_interpolated = comm.sum(std::int64_t{a.periodic_interpolated});
  return s;
}

// ---- the two layouts --------------------------------------------------------------------------

// Outflow on every face, fine levels well inside: level 1 = an L of two boxes in the middle of a
// 24-cell root, level 2 (ratio 2) two boxes side by side inside level 1, every fine stencil
// inside the domain (so linear data are reproduced in every ghost cell).
std::unique_ptr<Hierarchy> interior_layout(int dim, Index ratio, int levels, const Comm& comm) {
  const Boundary o = Boundary::Outflow;
  auto h = make_hierarchy(make_geometry(dim, 24, {{{o, o}, {o, o}, {o, o}}}), ratio, comm);
  const IntVect r = h->refinement_ratio();
  if (levels >= 2)
    h->set_level(1, h->make_level(1, {make_box(dim, {4, 11}, {4, 19}, {4, 11}).refined(r),
                                      make_box(dim, {12, 19}, {4, 11}, {4, 11}).refined(r)}));
  if (levels >= 3)
    h->set_level(2, h->make_level(2, {make_box(dim, {12, 19}, {12, 23}, {12, 19}).refined(r),
                                      make_box(dim, {20, 27}, {12, 19}, {12, 19}).refined(r)}));
  return h;
}

// x periodic (data wrapped-linear in x with the jump at x = 1/2, far from the fine patches),
// y reflecting below and inflow above, z outflow; data constant in y and z. Fine patches touch
// x = 0 and x = 1 (periodic siblings), y = 0 and z = 0, and one touches the inflow face.
std::unique_ptr<Hierarchy> boundary_layout(int dim, int levels, const Comm& comm) {
  const Boundary o = Boundary::Outflow;
  auto h = make_hierarchy(
      make_geometry(dim, 24,
                    {{{Boundary::Periodic, Boundary::Periodic}, {Boundary::Reflecting, Boundary::Inflow}, {o, o}}}),
      2, comm);
  if (levels >= 2) {
    std::vector<Box> level1{make_box(dim, {0, 11}, {0, 15}, {0, 7}), make_box(dim, {36, 47}, {0, 11}, {0, 7})};
    if (dim >= 2) level1.push_back(make_box(dim, {4, 11}, {36, 47}, {0, 7}));
    h->set_level(1, h->make_level(1, level1));
  }
  if (levels >= 3)
    h->set_level(2,
                 h->make_level(2, {make_box(dim, {0, 11}, {0, 11}, {0, 7}),
                                   make_box(dim, dim == 1 ? std::array<Index, 2>{84, 91} : std::array<Index, 2>{84, 95},
                                            {0, 5}, {0, 5})}));
  return h;
}

Linear boundary_model() {
  Linear m;
  m.jump = {0.5, -1.0, -1.0};
  m.use = {1.0, 0.0, 0.0};
  return m;
}

// Old state = model at time 0, new = model at time 1 on every level below the top; the top level
// holds a tag per patch, so that sibling copies and interpolation tell themselves apart.
void set_states(Hierarchy& h, const Linear& model) {
  const int top = h.num_levels() - 1;
  for (int l = 0; l < top; ++l) {
    Level& level = h.level(l);
    set_level_data(level, [&](int, int f, const IntVect& c) { return model(level, f, c, 0.0); });
    h.save_old_state(l);
    set_level_data(level, [&](int, int f, const IntVect& c) { return model(level, f, c, 1.0); });
  }
  set_level_data(h.level(top), [](int p, int f, const IntVect&) { return tag(p, f); });
}

// Fill level l at alpha and check it; below the top the siblings hold the model's new state.
GhostCounts fill_and_check(Hierarchy& h, int l, double alpha, const Linear& model) {
  const bool top = l == h.num_levels() - 1;
  const Level& level = h.level(l);
  set_level_data(h.level(l), [&](int p, int f, const IntVect& c) { return top ? tag(p, f) : model(level, f, c, 1.0); });
  h.fill_ghosts(l, alpha, inflow_fill);
  return check_ghosts(
      level, [&](int q, const IntVect& c, int f) { return top ? tag(q, f) : model(level, f, c, 1.0); },
      [&](int f, const IntVect& c) { return model(level, f, c, alpha); }, 1e-12);
}

using Layout = std::tuple<int, Index, int>;  // dimensionality, ratio, levels

class InteriorFill : public ::testing::TestWithParam<Layout> {};

}  // namespace

// ---- ghost fill -----------------------------------------------------------------------------------

TEST_P(InteriorFill, GivenLinearCoarseData_WhenFineGhostsAreFilled_ThenTheyHoldTheLinearValuesAtTheFineTime) {
  const auto [dim, ratio, levels] = GetParam();
  // GIVEN a hierarchy whose coarse levels hold linear data, old and new states a constant apart
  const Comm comm = Comm::world();
  auto h = interior_layout(dim, ratio, levels, comm);
  for (int l = 1; l < levels; ++l) EXPECT_TRUE(h->properly_nested(l, 3));
  const Linear model;
  set_states(*h, model);
  for (double alpha : {0.0, 0.5, 1.0}) {
    for (int l = 1; l < levels; ++l) {
      // WHEN the ghosts of level l are filled at time fraction alpha
      const GhostCounts counts = total(fill_and_check(*h, l, alpha, model), comm);
      // THEN (checked inside) sibling cells hold the sibling's values and every other ghost the
      // linear value at the fine time, and both kinds occur
      EXPECT_GT(counts.sibling, 0) << "alpha " << alpha << " level " << l;
      EXPECT_GT(counts.interpolated, 0) << "alpha " << alpha << " level " << l;
      EXPECT_EQ(counts.physical, 0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, InteriorFill,
                         ::testing::Values(Layout{1, 2, 2}, Layout{2, 2, 2}, Layout{3, 2, 2}, Layout{1, 4, 2},
                                           Layout{2, 4, 2}, Layout{3, 4, 2}, Layout{1, 2, 3}, Layout{2, 2, 3},
                                           Layout{3, 2, 3}),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "D_ratio" +
                                  std::to_string(std::get<1>(info.param)) + "_" +
                                  std::to_string(std::get<2>(info.param)) + "levels";
                         });

class BoundaryFill : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(BoundaryFill, GivenPatchesAtPeriodicAndPhysicalFaces_WhenFilled_ThenImagesWallsAndInflowAreHonoured) {
  const auto [dim, levels] = GetParam();
  // GIVEN fine patches at the periodic faces, a reflecting wall and (2D, 3D) an inflow face
  const Comm comm = Comm::world();
  auto h = boundary_layout(dim, levels, comm);
  for (int l = 1; l < levels; ++l) EXPECT_TRUE(h->properly_nested(l, 3));
  const Linear model = boundary_model();
  set_states(*h, model);
  GhostCounts seen;
  for (double alpha : {0.0, 0.5, 1.0})
    for (int l = 1; l < levels; ++l) {
      // WHEN level l is filled
      const GhostCounts counts = total(fill_and_check(*h, l, alpha, model), comm);
      // THEN (checked inside) periodic images of siblings give their values, other cells across
      // the periodic face are interpolated from the coarse periodic image, walls mirror, inflow
      // faces take the inflow state
      seen.sibling += counts.sibling;
      seen.periodic_interpolated += counts.periodic_interpolated;
      seen.physical += counts.physical;
    }
  EXPECT_GT(seen.sibling, 0);
  // (in 1D the two-level layout's periodic ghosts are all sibling images)
  if (dim >= 2 || levels >= 3) {
    EXPECT_GT(seen.periodic_interpolated, 0);
  }
  if (dim >= 2) {
    EXPECT_GT(seen.physical, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, BoundaryFill, ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(2, 3)),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "D_" +
                                  std::to_string(std::get<1>(info.param)) + "levels";
                         });

TEST(CoarseFineFill, GivenLinearDataAtPhysicalFaces_WhenFilled_ThenTheCoarseStencilFollowsTheBoundaryRule) {
  // GIVEN linear data in 2D, outflow in x and below, inflow above, and level-1 patches on both
  // y faces, away from the x faces
  const Comm comm = Comm::world();
  auto h = make_hierarchy(make_geometry(2, 24,
                                        {{{Boundary::Outflow, Boundary::Outflow},
                                          {Boundary::Outflow, Boundary::Inflow},
                                          {Boundary::Outflow, Boundary::Outflow}}}),
                          2, comm);
  h->set_level(1, h->make_level(1, {make_box(2, {16, 31}, {0, 15}, {0, 0}), make_box(2, {16, 31}, {32, 47}, {0, 0})}));
  const Linear model;
  set_states(*h, model);
  const Level& coarse = h->level(0);
  const Level& fine = h->level(1);
  for (double alpha : {0.0, 0.5, 1.0})
    for (bool extrapolate : {false, true}) {
      // WHEN the stencil cells above the inflow face are left to the default (the nearest inside
      // value) or given by the linear data through `coarse_inflow`
      set_level_data(h->level(1), [](int p, int f, const IntVect&) { return tag(p, f); });
      const InflowFill coarse_inflow = [&](FieldSet& u, int, int, const Box& region) {
        for (int f = 0; f < u.num_fields(); ++f)
          for_each_cell(region, [&](Index i, Index j, Index k) { u(f, i, j, k) = model(coarse, f, {i, j, k}, alpha); });
      };
      h->fill_ghosts(1, alpha, inflow_fill, extrapolate ? coarse_inflow : InflowFill{});
      // THEN interpolated ghosts are linear, except under the coarse cells at an outflow (or
      // defaulted inflow) face, whose normal slope is zero: there y is the coarse centre's
      check_ghosts(
          fine, [](int q, const IntVect&, int f) { return tag(q, f); },
          [&](int f, const IntVect& c) {
            const Index jc = floor_div(c[1], 2);
            const bool flat = jc == coarse.domain().lo[1] || (jc == coarse.domain().hi[1] && !extrapolate);
            const double dy = flat ? fine.centre(1, c[1]) - coarse.centre(1, jc) : 0.0;
            return model(fine, f, c, alpha) - Linear::gradient(f, 1) * dy;
          },
          1e-12);
    }
}

namespace {

// Reproducible "random" values of a cell, the same on every rank.
double hashed(std::uint64_t level, std::uint64_t f, const IntVect& c, std::uint64_t state) {
  std::uint64_t x = level * 0x9e3779b97f4a7c15ULL ^ (f + 1) * 0xbf58476d1ce4e5b9ULL ^ state * 0x94d049bb133111ebULL;
  for (int d = 0; d < 3; ++d) {
    x ^= static_cast<std::uint64_t>(c[d] + 1000) + 0x9e3779b97f4a7c15ULL + (x << 6) + (x >> 2);
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
  }
  return 0.5 + double(x >> 11) * 0x1.0p-53;
}

// Random interiors; the coarse ghosts get `coarse_ghost` (the fill must not read them).
void set_random(Hierarchy& h, double coarse_ghost) {
  const int top = h.num_levels() - 1;
  for (int l = 0; l <= top; ++l) {
    Level& level = h.level(l);
    for (std::uint64_t state : {0u, 1u}) {
      if (l == top && state == 0) continue;
      for (int p : level.local_patches()) {
        FieldSet& u = level.data(p);
        for (int f = 0; f < u.num_fields(); ++f)
          for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
            const IntVect c{i, j, k};
            u(f, i, j, k) = u.interior().contains(c) ? hashed(std::uint64_t(l), std::uint64_t(f), c, state)
                                                     : (l == top ? kNaN : coarse_ghost);
          });
      }
      if (state == 0) h.save_old_state(l);
    }
  }
}

}  // namespace

class RankIndependence : public ::testing::TestWithParam<std::tuple<int, bool>> {};

TEST_P(RankIndependence, GivenRandomData_WhenFilledOnAllRanksAndOnOne_ThenEveryFineCellIsBitIdentical) {
  const auto [dim, boundaries] = GetParam();
  // GIVEN the same three-level hierarchy and data on all ranks and on each rank alone, the
  // single-rank copy with garbage in the coarse ghost zones
  const Comm world = Comm::world();
  const Comm self(MPI_COMM_SELF);
  // On one rank the two hierarchies would be the same distribution: the comparison runs under
  // mpirun on 2, 3 and 4 ranks (mpi.unit_ranks, tests/regression/CMakeLists.txt).
  if (world.size() == 1) GTEST_SKIP() << "compares a distribution over ranks with one rank: run under mpirun (mpi.unit_ranks)";
  auto spread = boundaries ? boundary_layout(dim, 3, world) : interior_layout(dim, 2, 3, world);
  auto alone = boundaries ? boundary_layout(dim, 3, self) : interior_layout(dim, 2, 3, self);
  set_random(*spread, kNaN);
  set_random(*alone, 1.0e30);
  for (int l = 1; l < 3; ++l) {
    // WHEN the fine levels are filled at an intermediate time
    spread->fill_ghosts(l, 0.3, inflow_fill);
    alone->fill_ghosts(l, 0.3, inflow_fill);
    // THEN each patch's data are the same bits on the distributed hierarchy as on one rank
    const Level& a = spread->level(l);
    const Level& b = alone->level(l);
    int remote_parent = 0;
    for (int p : a.local_patches()) {
      const std::vector<double>& x = a.data(p).raw();
      const std::vector<double>& y = b.data(p).raw();
      ASSERT_EQ(x.size(), y.size());
      EXPECT_EQ(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)), 0) << "level " << l << " patch " << p;
      for (std::size_t n = 0; n < x.size(); ++n) EXPECT_TRUE(std::isfinite(x[n])) << "level " << l << " patch " << p;
      const Box under = a.box(p).grown(a.ghosts()).coarsened(spread->refinement_ratio());
      const Level& parent = spread->level(l - 1);
      for (int q = 0; q < parent.num_patches(); ++q)
        for (const IntVect& s : shifts_of(parent))
          if (parent.box(q).shifted(s).intersects(under) && parent.owner()[static_cast<std::size_t>(q)] != world.rank())
            ++remote_parent;
    }
    // some fine patch lies over a parent (or its periodic image) held by another rank
    EXPECT_GT(world.sum(std::int64_t{remote_parent}), 0) << "level " << l;
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, RankIndependence, ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Bool()),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "D_" +
                                  (std::get<1>(info.param) ? "boundaries" : "interior");
                         });

class NarrowFill : public ::testing::TestWithParam<std::tuple<int, bool, int>> {};

TEST_P(NarrowFill, GivenRandomData_WhenFilledWithinAWidth_ThenThoseGhostsMatchTheFullFillAndNoOtherIsWritten) {
  const auto [dim, boundaries, width] = GetParam();
  // GIVEN two copies of a three-level hierarchy with the same random data, every top-level ghost NaN
  const Comm comm = Comm::world();
  auto full = boundaries ? boundary_layout(dim, 3, comm) : interior_layout(dim, 2, 3, comm);
  auto thin = boundaries ? boundary_layout(dim, 3, comm) : interior_layout(dim, 2, 3, comm);
  set_random(*full, kNaN);
  set_random(*thin, kNaN);
  for (int l : {0, 2}) {
    // WHEN one is filled whole and the other only within `width` cells of each patch
    full->fill_ghosts(l, 0.3, inflow_fill);
    thin->fill_ghosts(l, 0.3, Index(width), inflow_fill);
    const Level& a = full->level(l);
    const Level& b = thin->level(l);
    const IntVect g = b.ghosts_within(Index(width));
    if (l == 2) {
      EXPECT_EQ(g, (IntVect{Index(width), dim >= 2 ? Index(width) : 0, dim >= 3 ? Index(width) : 0}));
    }
    Index narrow = 0, beyond = 0;
    for (int p : b.local_patches()) {
      const FieldSet& x = a.data(p);
      const FieldSet& y = b.data(p);
      const Box near = b.box(p).grown(g);
      for (int f = 0; f < y.num_fields(); ++f)
        for_each_cell(y.grown(), [&](Index i, Index j, Index k) {
          const IntVect c{i, j, k};
          if (y.interior().contains(c)) return;
          if (near.contains(c)) {
            // THEN the ghosts within the width hold the full fill's bits
            ++narrow;
            const double xv = x(f, i, j, k), yv = y(f, i, j, k);
            ASSERT_EQ(std::memcmp(&xv, &yv, sizeof(double)), 0)
                << "level " << l << " patch " << p << " field " << f << " cell " << i << "," << j << "," << k;
          } else if (l == 2) {
            // AND the fill wrote nothing farther out (those top-level ghosts are still NaN)
            ++beyond;
            ASSERT_TRUE(std::isnan(y(f, i, j, k))) << "level " << l << " patch " << p << " cell " << i << "," << j;
          }
        });
    }
    EXPECT_GT(comm.sum(std::int64_t{narrow}), 0);
    if (l == 2) {
      EXPECT_GT(comm.sum(std::int64_t{beyond}), 0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, NarrowFill,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Bool(), ::testing::Values(1, 2)),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "D_" +
                                  (std::get<1>(info.param) ? "boundaries" : "interior") + "_width" +
                                  std::to_string(std::get<2>(info.param));
                         });

// ---- fine patches at their parent level's edge (the parent's ghost cells in the stencil) ------

namespace {

// Outflow on every face, a 24-cell root refined everywhere below level 1: level 1 = box A
// (root cells 6-13 × 6-17 × 6-13) and box B beside it (14-17 × 6-9 × 6-9); level 2 = box C, the
// 8 level-1 cells in the low corner of A (touching A's low faces, the edge of level 1), and box D,
// the whole of B (touching level 1's edge on every face but the one against A). The coarse cells
// under level 2's ghost zones and their slope stencil, ceil(4 / ratio) + 1 level-1 cells beyond
// each box, are then partly level 1's ghost cells, which level 1's own fill gave from level 0.
std::unique_ptr<Hierarchy> edge_layout(int dim, Index ratio, const Comm& comm) {
  const Boundary o = Boundary::Outflow;
  auto h = make_hierarchy(make_geometry(dim, 24, {{{o, o}, {o, o}, {o, o}}}), ratio, comm);
  const IntVect r = h->refinement_ratio();
  const Box a = make_box(dim, {6, 13}, {6, 17}, {6, 13}).refined(r);
  const Box b = make_box(dim, {14, 17}, {6, 9}, {6, 9}).refined(r);
  h->set_level(1, h->make_level(1, {a, b}));
  const Box c{a.lo, {a.lo[0] + 7, dim >= 2 ? a.lo[1] + 7 : 0, dim >= 3 ? a.lo[2] + 7 : 0}};
  h->set_level(2, h->make_level(2, {c.refined(r), b.refined(r)}));
  return h;
}

// Level 0: old state the model at time 0, new at time 1. Level 1, as the W-cycle leaves it while
// level 2 sub-cycles: a step from time t0 to t1 of level 0's (fractions), its old state saved after
// its ghost fill at t0, its interior then advanced to t1 and its ghosts within `refill` cells filled
// again at t1, the rest NaN (0: all left NaN, as unfilled ghosts would be). Level 2: tags, ghosts NaN.
void set_edge_states(Hierarchy& h, const Linear& model, double t0, double t1, Index refill) {
  Level& root = h.level(0);
  set_level_data(root, [&](int, int f, const IntVect& c) { return model(root, f, c, 0.0); });
  h.save_old_state(0);
  set_level_data(root, [&](int, int f, const IntVect& c) { return model(root, f, c, 1.0); });
  Level& one = h.level(1);
  set_level_data(one, [&](int, int f, const IntVect& c) { return model(one, f, c, t0); });
  h.fill_ghosts(1, t0);
  h.save_old_state(1);
  set_level_data(one, [&](int, int f, const IntVect& c) { return model(one, f, c, t1); });
  if (refill > 0) h.fill_ghosts(1, t1, refill);
  set_level_data(h.level(2), [](int p, int f, const IntVect&) { return tag(p, f); });
}

class EdgeFill : public ::testing::TestWithParam<std::tuple<int, Index>> {};

}  // namespace

TEST_P(EdgeFill, GivenFinePatchesAtTheParentLevelsEdge_WhenFilledBetweenTimes_ThenTheParentGhostsGiveTheLinearValues) {
  const auto [dim, ratio] = GetParam();
  // GIVEN level 2 touching the edge of level 1, so that its stencil reaches level 1's ghost cells
  const Comm comm = Comm::world();
  auto h = edge_layout(dim, ratio, comm);
  EXPECT_TRUE(h->properly_nested(2, 0));
  EXPECT_FALSE(h->properly_nested(2, 1));
  const Linear model;
  const double t0 = 0.25, t1 = 0.75;
  // Level 1's ghosts refilled in full, or only as deep as level 2's fill may read them: the coarse
  // cells under its ghost zones and their slope stencil, ceil(4 / ratio) + 1 beyond a box at the
  // edge, each from the shallowest ghost layer holding it (D's stencil below B is held by B's first
  // layers and, further along, by A's fourth: A comes first by number).
  const Index reach = (kGhosts + ratio - 1) / ratio + 1;
  for (const auto& [alpha, refill] : std::vector<std::pair<double, Index>>{{0.0, kGhosts}, {0.4, kGhosts}, {1.0, kGhosts},
                                                                           {0.4, reach}, {1.0, reach}}) {
    set_edge_states(*h, model, t0, t1, refill);
    // WHEN level 2 is filled at time fraction alpha of level 1's step
    h->fill_ghosts(2, alpha, inflow_fill);
    // THEN every ghost cell holds the linear model at level 2's time, t0 + alpha (t1 − t0), exactly
    // (to round-off): level 1's ghost cells, interpolated from level 0 at t0 (old state) and t1
    // (new), are read where level 1's interior ends
    const double time = t0 + alpha * (t1 - t0);
    const Level& fine = h->level(2);
    const GhostCounts counts = total(
        check_ghosts(
            fine, [](int q, const IntVect&, int f) { return tag(q, f); },
            [&](int f, const IntVect& c) { return model(fine, f, c, time); }, 1e-12),
        comm);
    EXPECT_GT(counts.interpolated, 0) << "alpha " << alpha << " refill " << refill;
    EXPECT_EQ(counts.physical, 0);
  }
  // WHEN level 1's ghost cells were not filled after its step (NaN) and level 2 is filled at
  // alpha > 0: THEN the NaN reach level 2's ghosts (the fill does read them)
  set_edge_states(*h, model, t0, t1, 0);
  h->fill_ghosts(2, 0.4, inflow_fill);
  std::int64_t bad = 0;
  for (int p : h->level(2).local_patches())
    for (double v : h->level(2).data(p).raw()) bad += std::isfinite(v) ? 0 : 1;
  EXPECT_GT(comm.sum(bad), 0);
}

INSTANTIATE_TEST_SUITE_P(Layouts, EdgeFill,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(Index{2}, Index{4})),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "D_ratio" +
                                  std::to_string(std::get<1>(info.param));
                         });

TEST(EdgeFill, GivenRandomDataAtTheParentLevelsEdge_WhenFilledOnAllRanksAndOnOne_ThenEveryFineCellIsBitIdentical) {
  // GIVEN the edge layout with the same random data on all ranks and on one (the parent's ghost
  // cells filled by the fill itself, old and new)
  const Comm world = Comm::world();
  const Comm self(MPI_COMM_SELF);
  if (world.size() == 1) GTEST_SKIP() << "compares a distribution over ranks with one rank: run under mpirun (mpi.unit_ranks)";
  for (int dim : {1, 2, 3}) {
    auto spread = edge_layout(dim, 2, world);
    auto alone = edge_layout(dim, 2, self);
    for (Hierarchy* h : {spread.get(), alone.get()}) {
      set_random(*h, kNaN);
      // level 1: its old interior with ghosts filled at 0.3, then its new interior with ghosts at 0.8
      Level& one = h->level(1);
      const auto set_interior = [&](std::uint64_t state) {
        for (int p : one.local_patches()) {
          FieldSet& u = one.data(p);
          for (int f = 0; f < u.num_fields(); ++f)
            for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
              u(f, i, j, k) = hashed(1, std::uint64_t(f), IntVect{i, j, k}, state);
            });
        }
      };
      set_interior(0);
      h->fill_ghosts(1, 0.3, inflow_fill);
      h->save_old_state(1);
      set_interior(1);
      h->fill_ghosts(1, 0.8, inflow_fill);
      // WHEN level 2 is filled in between
      h->fill_ghosts(2, 0.45, inflow_fill);
    }
    // THEN each level-2 patch holds the same bits on all ranks as on one, and no NaN
    const Level& a = spread->level(2);
    const Level& b = alone->level(2);
    for (int p : a.local_patches()) {
      const std::vector<double>& x = a.data(p).raw();
      const std::vector<double>& y = b.data(p).raw();
      ASSERT_EQ(x.size(), y.size());
      EXPECT_EQ(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)), 0) << dim << "D patch " << p;
      for (double v : x) EXPECT_TRUE(std::isfinite(v)) << dim << "D patch " << p;
    }
  }
}

TEST(CoarseFineFill, GivenConstantData_WhenFilled_ThenConservativeInterpolationKeepsTheConstant) {
  // GIVEN a three-level 3D hierarchy holding one constant per field on every level and state
  const Comm comm = Comm::world();
  auto h = boundary_layout(3, 3, comm);
  for (int l = 0; l < 3; ++l) {
    for (int p : h->level(l).local_patches()) {
      FieldSet& u = h->level(l).data(p);
      for (int f = 0; f < u.num_fields(); ++f)
        for_each_cell(u.interior(), [&](Index i, Index j, Index k) { u(f, i, j, k) = 2.0 + f; });
    }
    h->save_old_state(l);
  }
  // WHEN the top level is filled, THEN every ghost inside the domain holds the constant
  h->fill_ghosts(2, 0.5, inflow_fill);
  for (int p : h->level(2).local_patches()) {
    const FieldSet& u = h->level(2).data(p);
    for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
      if (!intersect(h->level(2).domain().grown({8, 0, 0}), u.grown()).contains(IntVect{i, j, k})) return;
      EXPECT_EQ(u(0, i, j, k), 2.0);
      EXPECT_EQ(u(2, i, j, k), 4.0);
    });
  }
}

// ---- levels, nesting, old state --------------------------------------------------------------------

TEST(Hierarchy, GivenAHierarchy_WhenLevelsAreMadeSetAndTruncated_ThenRatiosOwnersAndChecksHold) {
  // GIVEN a 2D hierarchy with ratio 4
  const Comm comm = Comm::world();
  auto h = interior_layout(2, 4, 2, comm);
  // THEN the ratios apply to the active dimensions only
  EXPECT_EQ(h->refinement_ratio(), (IntVect{4, 4, 1}));
  EXPECT_EQ(h->ratio_to_root(0), (IntVect{1, 1, 1}));
  EXPECT_EQ(h->ratio_to_root(2), (IntVect{16, 16, 1}));
  EXPECT_EQ(h->num_levels(), 2);
  EXPECT_EQ(h->level(1).ratio_to_root(), (IntVect{4, 4, 1}));
  // every patch has an owner on the communicator, and the ranks share the root's work
  for (int owner : h->level(0).owner()) EXPECT_TRUE(owner >= 0 && owner < comm.size());
  EXPECT_GT(comm.sum(std::int64_t{h->level(0).local_cells()}), 0);
  if (comm.size() > 1) {
    EXPECT_GT(h->level(0).local_cells(), 0);
  }
  // bad boxes are refused
  const Box ok = make_box(2, {16, 23}, {16, 23}, {0, 0});
  EXPECT_THROW(h->make_level(1, {make_box(2, {17, 24}, {16, 23}, {0, 0})}), std::invalid_argument);  // misaligned
  EXPECT_THROW(h->make_level(1, {make_box(2, {92, 99}, {0, 7}, {0, 0})}), std::invalid_argument);    // outside
  EXPECT_THROW(h->make_level(1, {ok, ok.shifted({4, 0, 0})}), std::invalid_argument);                // overlap
  EXPECT_THROW(h->make_level(0, {make_box(2, {0, 7}, {0, 7}, {0, 0})}), std::invalid_argument);      // no tiling
  EXPECT_THROW(h->set_level(3, h->make_level(3, {ok})), std::invalid_argument);                      // a gap
  EXPECT_THROW(h->set_level(1, h->make_level(2, {ok})), std::invalid_argument);                      // wrong index
  // WHEN a level is appended and the hierarchy truncated
  h->set_level(2, h->make_level(2, {make_box(2, {96, 111}, {96, 111}, {0, 0})}));
  EXPECT_EQ(h->num_levels(), 3);
  h->truncate(2);
  EXPECT_EQ(h->num_levels(), 2);
  EXPECT_THROW(h->level(2), std::invalid_argument);
  EXPECT_THROW(h->truncate(0), std::invalid_argument);
}

TEST(Hierarchy, GivenLevels_WhenNestingIsChecked_ThenBadlyNestedLevelsAreDetected) {
  // GIVEN a 2D root, outflow in x and periodic in y, and a level 1 of two strips at y = 0 and y = 1
  const Comm comm = Comm::world();
  auto h = make_hierarchy(make_geometry(2, 16,
                                        {{{Boundary::Outflow, Boundary::Outflow},
                                          {Boundary::Periodic, Boundary::Periodic},
                                          {Boundary::Outflow, Boundary::Outflow}}}),
                          2, comm);
  const Box low = make_box(2, {8, 23}, {0, 7}, {0, 0});
  const Box high = make_box(2, {8, 23}, {24, 31}, {0, 0});
  h->set_level(1, h->make_level(1, {low, high}));
  EXPECT_TRUE(h->properly_nested(0, 5));
  EXPECT_TRUE(h->properly_nested(1, 5));
  // WHEN a level-2 box at y = 0 leans on the periodic image of the upper strip: THEN nested
  h->set_level(2, h->make_level(2, {make_box(2, {24, 39}, {0, 7}, {0, 0})}));
  EXPECT_TRUE(h->properly_nested(2, 2));
  // WHEN the image is taken away: THEN not
  h->set_level(1, h->make_level(1, {low}));
  EXPECT_FALSE(h->properly_nested(2, 2));
  EXPECT_TRUE(h->properly_nested(2, 0));
  // WHEN a box touches the level-1 edge: THEN nested only without buffer, and the ghost fill takes
  // the coarse cells beyond that edge from level 1's ghost cells
  h->set_level(1, h->make_level(1, {low, high}));
  h->set_level(2, h->make_level(2, {make_box(2, {16, 31}, {4, 11}, {0, 0})}));
  EXPECT_FALSE(h->properly_nested(2, 1));
  EXPECT_TRUE(h->properly_nested(2, 0));
  for (int l = 0; l < 2; ++l) h->save_old_state(l);
  EXPECT_NO_THROW(h->fill_ghosts(2, 0.5));
  // WHEN its stencil reaches beyond level 1's ghost zones too (4 coarse cells): THEN the fill refuses it
  h->set_level(2, h->make_level(2, {make_box(2, {56, 63}, {4, 11}, {0, 0})}));
  EXPECT_THROW(h->fill_ghosts(2, 0.5), std::logic_error);
  // WHEN a box sticks out of level 1: THEN not nested even without buffer
  h->set_level(2, h->make_level(2, {make_box(2, {24, 39}, {12, 19}, {0, 0})}));
  EXPECT_FALSE(h->properly_nested(2, 0));
  // WHEN level 1 reaches the non-periodic wall and a level-2 box touches it: THEN the wall counts
  h->set_level(1, h->make_level(1, {make_box(2, {0, 15}, {0, 31}, {0, 0})}));
  h->set_level(2, h->make_level(2, {make_box(2, {0, 23}, {24, 39}, {0, 0})}));
  EXPECT_TRUE(h->properly_nested(2, 3));
  EXPECT_FALSE(h->properly_nested(2, 5));  // the buffer reaches x = 16, not refined
}

TEST(Hierarchy, GivenLevelData_WhenOldStateIsSaved_ThenItIsACopyOfInteriorAndGhostsUntilTheLevelChanges) {
  // GIVEN a level with data in interior and ghost cells
  const Comm comm = Comm::world();
  auto h = interior_layout(3, 2, 2, comm);
  EXPECT_FALSE(h->has_old_state(1));
  EXPECT_THROW(h->fill_ghosts(1, 0.5), std::logic_error);  // needs level 0's old state
  Level& level = h->level(1);
  for (int p : level.local_patches())
    for_each_cell(level.data(p).grown(), [&](Index i, Index j, Index k) {
      for (int f = 0; f < level.num_fields(); ++f) level.data(p)(f, i, j, k) = double(i + 3 * j + 7 * k + f);
    });
  // WHEN it is saved and the data change afterwards
  h->save_old_state(1);
  for (int p : level.local_patches()) level.data(p).raw().assign(level.data(p).raw().size(), -1.0);
  // THEN the old state keeps the saved values with the patch's layout
  EXPECT_TRUE(h->has_old_state(1));
  for (int p : level.local_patches()) {
    const FieldSet& old = h->old_data(1, p);
    EXPECT_EQ(old.grown(), level.data(p).grown());
    const Box g = old.grown();
    EXPECT_EQ(old(0, g.lo[0], g.lo[1], g.lo[2]), double(g.lo[0] + 3 * g.lo[1] + 7 * g.lo[2]));
    EXPECT_EQ(old(3, g.hi[0], g.hi[1], g.hi[2]), double(g.hi[0] + 3 * g.hi[1] + 7 * g.hi[2] + 3));
  }
  for (int p = 0; p < level.num_patches(); ++p)
    if (!level.is_local(p)) {
      EXPECT_THROW(h->old_data(1, p), std::invalid_argument);
    }
  // WHEN the level is replaced: THEN its old state is gone
  h->set_level(1, h->make_level(1, h->level(1).boxes()));
  EXPECT_FALSE(h->has_old_state(1));
  for (int p : h->level(1).local_patches()) EXPECT_THROW(h->old_data(1, p), std::logic_error);
}

TEST(Hierarchy, GivenAFinerLevel_WhenTheOldStateIsSaved_ThenItHoldsWhatTheFinerFillsReadUntilReleased) {
  // GIVEN a 3D hierarchy with two levels and data on the root
  const Comm comm = Comm::world();
  auto h = interior_layout(3, 2, 2, comm);
  Level& root = h->level(0);
  for (int p : root.local_patches())
    for_each_cell(root.data(p).grown(), [&](Index i, Index j, Index k) {
      for (int f = 0; f < root.num_fields(); ++f) root.data(p)(f, i, j, k) = double(i + 3 * j + 7 * k + f);
    });
  // WHEN the root's old state is saved
  h->save_old_state(0);
  // THEN each local patch's old state holds the saved values in less than the whole patch, and
  // the fill of level 1 at alpha = 0 gives what the same fill from the current state (alpha = 1) does
  std::size_t held = 0, whole = 0;
  for (int p : root.local_patches()) {
    const FieldSet& old = h->old_data(0, p);
    whole += static_cast<std::size_t>(root.data(p).grown().cells());
    held += static_cast<std::size_t>(old.grown().cells());
    if (old.grown().empty()) continue;
    EXPECT_TRUE(root.data(p).grown().contains(old.grown()));
    EXPECT_TRUE(root.box(p).contains(old.interior()));
    for_each_cell(old.grown(), [&](Index i, Index j, Index k) { EXPECT_EQ(old(2, i, j, k), double(i + 3 * j + 7 * k + 2)); });
  }
  EXPECT_LT(comm.sum(double(held)), comm.sum(double(whole)));
  h->fill_ghosts(1, 0.0);
  std::vector<std::vector<double>> from_old;
  for (int p : h->level(1).local_patches()) from_old.push_back(h->level(1).data(p).raw());
  h->fill_ghosts(1, 1.0);
  std::size_t s = 0;
  for (int p : h->level(1).local_patches()) EXPECT_EQ(h->level(1).data(p).raw(), from_old[s++]) << "patch " << p;
  // WHEN it is released: THEN it is gone, and a fill between the times refuses to run
  h->release_old_state(0);
  EXPECT_FALSE(h->has_old_state(0));
  // (On several ranks only the ranks whose patches take part in the fill refuse it; the refusal comes
  // before any message, so every rank returns and the check is whether some rank refused.)
  const auto refused = [&] {
    bool threw = false;
    try {
      h->fill_ghosts(1, 0.5);
    } catch (const std::logic_error&) {
      threw = true;
    }
    return comm.any(threw);
  };
  EXPECT_TRUE(refused());
  // WHEN it was saved for another level 1: THEN the fill between the times refuses it too
  h->save_old_state(0);
  const IntVect r = h->refinement_ratio();
  h->set_level(1, h->make_level(1, {make_box(3, {14, 21}, {14, 21}, {14, 21}).refined(r)}));
  EXPECT_TRUE(refused());
}

TEST(Hierarchy, GivenLinearFineData_WhenRestrictedToTheParent_ThenCoveredParentCellsHoldTheAverages) {
  // GIVEN linear data on level 1 and a marker on level 0
  const Comm comm = Comm::world();
  auto h = interior_layout(2, 2, 2, comm);
  const Linear model;
  set_level_data(h->level(0), [](int, int, const IntVect&) { return -5.0; });
  set_level_data(h->level(1), [&](int, int f, const IntVect& c) { return model(h->level(1), f, c, 0.0); });
  // WHEN restricted
  h->restrict_to_parent(1);
  // THEN covered coarse cells hold the linear value at their centre, the others are untouched
  const Level& coarse = h->level(0);
  std::vector<Box> covered;
  for (const Box& b : h->level(1).boxes()) covered.push_back(b.coarsened(h->refinement_ratio()));
  for (int p : coarse.local_patches())
    for_each_cell(coarse.box(p), [&](Index i, Index j, Index k) {
      const IntVect c{i, j, k};
      bool under = false;
      for (const Box& b : covered) under = under || b.contains(c);
      for (int f = 0; f < coarse.num_fields(); ++f)
        EXPECT_NEAR(coarse.data(p)(f, i, j, k), under ? model(coarse, f, c, 0.0) : -5.0, 1e-13);
    });
  EXPECT_THROW(h->restrict_to_parent(0), std::invalid_argument);
}

TEST(Hierarchy, GivenThePatchMetadata_WhenStated_ThenItIsTheBoxOwnerAndSlotOfEachPatch) {
  // GIVEN/WHEN the stated per-patch metadata, THEN it covers a box and is a few dozen bytes
  const std::size_t bytes = Hierarchy::metadata_bytes_per_patch();
  ::testing::Test::RecordProperty("metadata_bytes_per_patch", std::to_string(bytes));
  EXPECT_GE(bytes, sizeof(Box) + sizeof(int));
  EXPECT_LE(bytes, 64u);
}
