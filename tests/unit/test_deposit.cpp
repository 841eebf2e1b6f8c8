// CIC/TSC particle-mesh coupling: kernel weights, mass conservation across patch and periodic
// faces in 1D/2D/3D, uniform lattices, exact interpolation of linear fields, no self-force and
// momentum conservation through a symmetric potential and an antisymmetric gradient, deposits on
// two levels, and bit-identity of deposit, interpolation and migration with the one-rank result
// (run under mpirun -n 2 and -n 4 by the mpi label).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "particle_fixtures.hpp"
#include "strata/gravity/deposit.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/particles/particles.hpp"

using namespace strata;
using namespace strata::gravity;

using test::uniform01;
using test::periodic_geometry;

namespace {

enum Field { kRho = 0, kPhi = 1, kGx = 2 };  // gx, gy, gz are fields 2, 3, 4



std::vector<FieldInfo> fields() { return {{"rho", -1}, {"phi", -1}, {"gx", 0}, {"gy", 1}, {"gz", 2}}; }

// Root n^dim in tiles of `tile` (patch faces inside the domain), ghost width 2.
std::unique_ptr<Hierarchy> root_only(const Geometry& g, Index tile, const Comm& comm) {
  return std::make_unique<Hierarchy>(g, 2, fields(), 2, tile_box(g.root_box(), tile, 4), comm);
}

// Plus a level 1 of two boxes in the middle of a 16^dim root.
std::unique_ptr<Hierarchy> two_levels(const Geometry& g, const Comm& comm) {
  auto h = root_only(g, 8, comm);
  const int dim = g.dimensionality();
  auto box = [&](Index x0, Index x1) {
    return Box{{x0, dim >= 2 ? 8 : 0, dim >= 3 ? 8 : 0}, {x1, dim >= 2 ? 23 : 0, dim >= 3 ? 19 : 0}};
  };
  h->set_level(1, h->make_level(1, {box(8, 15), box(16, 23)}));
  return h;
}

double cell_volume(const Level& level) { return level.dx(0) * level.dx(1) * level.dx(2); }

// Σ ρ ΔV over the interiors of the level (collective; per-patch sums in patch order).
double level_mass(const Level& level, int field = kRho) {
  std::vector<double> per_patch(static_cast<std::size_t>(level.num_patches()), 0.0);
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      per_patch[static_cast<std::size_t>(p)] += level.data(p)(field, i, j, k);
    });
  level.comm().sum(per_patch);
  double m = 0;
  for (double v : per_patch) m += v;
  return m * cell_volume(level);
}

// A random position in the domain, some exactly on patch faces (multiples of 1/4 of the domain)
// and at the periodic faces.
std::array<double, 3> position(const Geometry& g, std::int64_t id) {
  std::array<double, 3> x{};
  for (std::size_t d = 0; d < 3; ++d) {
    const double length = g.hi[d] - g.lo[d];
    double u = uniform01(std::uint64_t(id), d);
    if (id % 5 == 0) u = double(id % 4) / 4.0;        // patch faces of a 16-cell, 4-tile root
    if (id % 13 == 0) u = std::nextafter(1.0, 0.0);  // just below the high periodic face
    x[d] = g.lo[d] + length * u;
  }
  return x;
}

// Particles id ≡ rank (mod size) of `total`, unit-ish masses.
Particles make_particles(const Geometry& g, std::int64_t total, const Comm& comm) {
  Particles p;
  for (std::int64_t id = comm.rank(); id < total; id += comm.size())
    p.add(id, 0.5 + uniform01(std::uint64_t(id), 9), position(g, id),
          {uniform01(std::uint64_t(id), 3) - 0.5, uniform01(std::uint64_t(id), 4) - 0.5, uniform01(std::uint64_t(id), 5) - 0.5});
  return p;
}

double total_mass(const Particles& p, const Comm& comm) {
  double m = 0;
  for (double v : p.masses()) m += v;
  return comm.sum(m);
}

// g_d = −(f[c+e_d] − f[c−e_d]) / (2Δx_d) of field `from` on the interior, active dimensions (0 in
// the others), then the ghost fill: a symmetric (central) gradient stencil.
void central_gradient(Hierarchy& h, int l, int from) {
  Level& level = h.level(l);
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      for (int d = 0; d < 3; ++d) {
        double gd = 0.0;
        if (level.geometry().active(d)) {
          const Index e[3] = {d == 0, d == 1, d == 2};
          gd = -(u(from, i + e[0], j + e[1], k + e[2]) - u(from, i - e[0], j - e[1], k - e[2])) / (2.0 * level.dx(d));
        }
        u(kGx + d, i, j, k) = gd;
      }
    });
  }
  h.fill_ghosts(l, 1.0);
}

}  // namespace

TEST(KernelWeights, GivenAParticleAtACellCentre_WhenWeighted_ThenTscGivesThreeQuartersAndOneEighth) {
  const KernelWeights1D t = kernel_weights(DepositKernel::TSC, 5.5, 5);
  EXPECT_EQ(t.first, 4);
  EXPECT_EQ(t.count, 3);
  EXPECT_EQ(t.w[0], 0.125);
  EXPECT_EQ(t.w[1], 0.75);
  EXPECT_EQ(t.w[2], 0.125);
  const KernelWeights1D c = kernel_weights(DepositKernel::CIC, 5.5, 5);
  EXPECT_EQ(c.first, 5);
  EXPECT_EQ(c.w[0], 1.0);
  EXPECT_EQ(c.w[1], 0.0);
  // Off centre: CIC shares between the two bracketing centres, TSC sums to one.
  const KernelWeights1D c2 = kernel_weights(DepositKernel::CIC, 5.25, 5);
  EXPECT_EQ(c2.first, 4);
  EXPECT_DOUBLE_EQ(c2.w[0], 0.25);
  EXPECT_DOUBLE_EQ(c2.w[1], 0.75);
  const KernelWeights1D t2 = kernel_weights(DepositKernel::TSC, 5.9, 5);
  EXPECT_NEAR(t2.w[0] + t2.w[1] + t2.w[2], 1.0, 1e-15);
  EXPECT_NEAR(t2.w[2], 0.5 * 0.9 * 0.9, 1e-15);
  EXPECT_EQ(deposit_kernel_from_string("cic"), DepositKernel::CIC);
  EXPECT_THROW(deposit_kernel_from_string("ngp"), std::invalid_argument);
}

TEST(Deposit, GivenOneParticleAtACellCentreIn3D_WhenDepositedWithTsc_ThenTheCellsHoldTheProductWeights) {
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(3, 16);
  auto h = root_only(g, 8, comm);
  Level& level = h->level(0);
  Particles p;
  // Centre of cell (0, 7, 15): at two patch faces and the periodic faces at once.
  if (comm.root()) p.add(0, cell_volume(level), {level.centre(0, 0), level.centre(1, 7), level.centre(2, 15)}, {});
  p.assign_to_hierarchy(*h);
  deposit(level, kRho, p, DepositKernel::TSC);
  const double w[3] = {0.125, 0.75, 0.125};
  for (int q : level.local_patches())
    for_each_cell(level.box(q), [&](Index i, Index j, Index k) {
      // Offsets from the particle's cell (0, 7, 15), through the periodic images in x and z.
      const Index di = (i + 8 + 16) % 16 - 8, dj = j - 7, dk = (k - 15 + 8 + 16) % 16 - 8;
      double expected = 0.0;
      if (std::abs(di) <= 1 && std::abs(dj) <= 1 && std::abs(dk) <= 1) expected = w[di + 1] * w[dj + 1] * w[dk + 1];
      EXPECT_EQ(level.data(q)(kRho, i, j, k), expected) << i << ' ' << j << ' ' << k;
    });
}

class MassConservation : public ::testing::TestWithParam<std::tuple<int, DepositKernel>> {};

TEST_P(MassConservation, GivenParticlesOnPatchAndPeriodicFaces_WhenDeposited_ThenTheLevelHoldsTheirMass) {
  const auto [dim, kernel] = GetParam();
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(dim, 16);
  auto h = root_only(g, 4, comm);
  Particles p = make_particles(g, 400, comm);
  p.assign_to_hierarchy(*h);
  deposit(h->level(0), kRho, p, kernel);
  const double m = total_mass(p, comm);
  EXPECT_NEAR(level_mass(h->level(0)), m, 1e-13 * m);
  // Add mode: on top of what is there.
  deposit(h->level(0), kRho, p, kernel, DepositMode::Add);
  EXPECT_NEAR(level_mass(h->level(0)), 2.0 * m, 2e-13 * m);
}

INSTANTIATE_TEST_SUITE_P(Layouts, MassConservation,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(DepositKernel::CIC, DepositKernel::TSC)),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "d_" + to_string(std::get<1>(info.param));
                         });

class Lattice : public ::testing::TestWithParam<std::tuple<int, DepositKernel>> {};

TEST_P(Lattice, GivenOneParticlePerCellAtAFixedOffset_WhenDeposited_ThenTheDensityIsUniform) {
  const auto [dim, kernel] = GetParam();
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(dim, 16);
  auto h = root_only(g, 8, comm);
  Level& level = h->level(0);
  Particles p;
  if (comm.root()) {
    std::int64_t id = 0;
    for_each_cell(level.domain(), [&](Index i, Index j, Index k) {
      const double off[3] = {0.3, 0.71, 0.5};
      std::array<double, 3> x{};
      const Index c[3] = {i, j, k};
      for (std::size_t d = 0; d < 3; ++d) x[d] = g.lo[d] + (double(c[d]) + off[d]) * level.dx(int(d));
      p.add(id++, 2.0, x, {});
    });
  }
  p.assign_to_hierarchy(*h);
  deposit(level, kRho, p, kernel);
  const double expected = 2.0 / cell_volume(level);
  double worst = 0;
  for (int q : level.local_patches())
    for_each_cell(level.box(q), [&](Index i, Index j, Index k) {
      worst = std::max(worst, std::fabs(level.data(q)(kRho, i, j, k) - expected) / expected);
    });
  EXPECT_LT(comm.max(worst), 1e-14);
}

INSTANTIATE_TEST_SUITE_P(Layouts, Lattice,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(DepositKernel::CIC, DepositKernel::TSC)),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "d_" + to_string(std::get<1>(info.param));
                         });

class LinearField : public ::testing::TestWithParam<std::tuple<int, DepositKernel>> {};

TEST_P(LinearField, GivenALinearFieldWithGhosts_WhenInterpolated_ThenParticlesReadItExactly) {
  const auto [dim, kernel] = GetParam();
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(dim, 16);
  auto h = root_only(g, 4, comm);
  Level& level = h->level(0);
  const double grad[3][3] = {{1.5, -2.0, 0.25}, {0.0, 3.0, -1.0}, {-0.5, 0.5, 2.0}};
  auto value = [&](int c, const std::array<double, 3>& x) {
    double v = 1.0 + c;
    for (int d = 0; d < 3; ++d)
      if (g.active(d)) v += grad[c][d] * x[static_cast<std::size_t>(d)];
    return v;
  };
  // Cell-centre values over interior and ghosts (the linear function continued, not wrapped).
  for (int q : level.local_patches())
    for_each_cell(level.data(q).grown(), [&](Index i, Index j, Index k) {
      const std::array<double, 3> x{level.centre(0, i), level.centre(1, j), level.centre(2, k)};
      for (int c = 0; c < 3; ++c) level.data(q)(kGx + c, i, j, k) = value(c, x);
    });
  Particles p;
  for (std::int64_t id = comm.rank(); id < 300; id += comm.size()) {
    std::array<double, 3> x{};
    for (std::size_t d = 0; d < 3; ++d) x[d] = g.lo[d] + (g.hi[d] - g.lo[d]) * uniform01(std::uint64_t(id), d);
    p.add(id, 1.0, x, {});
  }
  p.assign_to_hierarchy(*h);
  std::array<std::vector<double>, 3> acc;
  interpolate_acceleration(level, kGx, p, acc, kernel);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(acc[static_cast<std::size_t>(c)][i], value(c, p.position_of(i)), 1e-13);
}

INSTANTIATE_TEST_SUITE_P(Layouts, LinearField,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(DepositKernel::CIC, DepositKernel::TSC)),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "d_" + to_string(std::get<1>(info.param));
                         });

class SelfForce : public ::testing::TestWithParam<std::tuple<int, DepositKernel>> {};

TEST_P(SelfForce, GivenOneParticleInTheGradientOfItsOwnDeposit_WhenInterpolated_ThenItFeelsNoForce) {
  const auto [dim, kernel] = GetParam();
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(dim, 16);
  auto h = root_only(g, 4, comm);
  Level& level = h->level(0);
  // Positions next to patch corners and the periodic faces, off the cell centres.
  const std::vector<std::array<double, 3>> where = {
      {-1.0 + 0.3 * level.dx(0), 0.02, 0.5 + 0.9 * level.dx(2)},
      {0.5 - 0.1 * level.dx(0), 0.5 + 0.45 * level.dx(1), 1.5 - 0.2 * level.dx(2)},
      {1.0 - 0.05 * level.dx(0), 0.999, 2.5 - 0.6 * level.dx(2)}};
  for (std::size_t w = 0; w < where.size(); ++w) {
    Particles p;
    if (comm.root()) p.add(0, cell_volume(level), where[w], {});
    p.assign_to_hierarchy(*h);
    deposit(level, kRho, p, kernel);  // ρ ~ 1, so |∇ρ| ~ 1/Δx
    h->fill_ghosts(0, 1.0);
    central_gradient(*h, 0, kRho);  // ρ itself stands in for φ
    std::array<std::vector<double>, 3> acc;
    interpolate_acceleration(level, kGx, p, acc, kernel);
    double scale = 0;
    for (int q : level.local_patches())
      for_each_cell(level.box(q), [&](Index i, Index j, Index k) {
        for (int c = 0; c < 3; ++c) scale = std::max(scale, std::fabs(level.data(q)(kGx + c, i, j, k)));
      });
    scale = comm.max(scale);
    EXPECT_GT(scale, 1.0);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        EXPECT_LE(std::fabs(acc[static_cast<std::size_t>(c)][i]), 1e-12) << "position " << w << " component " << c;
        EXPECT_LE(std::fabs(acc[static_cast<std::size_t>(c)][i]), 1e-14 * scale);
      }
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, SelfForce,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(DepositKernel::CIC, DepositKernel::TSC)),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "d_" + to_string(std::get<1>(info.param));
                         });

class PairMomentum : public ::testing::TestWithParam<std::tuple<int, DepositKernel>> {};

// φ = S ρ with S symmetric (the cell plus half of each face neighbour), g = −D φ with D the
// antisymmetric central difference: m1 g(x1) + m2 g(x2) = −ρᵀ W (D S) Wᵀ ρ = 0 for any pair.
TEST_P(PairMomentum, GivenTwoParticlesThroughASymmetricPotential_WhenForcesAreInterpolated_ThenTheyAreEqualAndOpposite) {
  const auto [dim, kernel] = GetParam();
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(dim, 16);
  auto h = root_only(g, 4, comm);
  Level& level = h->level(0);
  const double m1 = 1.0 * cell_volume(level), m2 = 2.5 * cell_volume(level);
  Particles p;
  if (comm.root()) {
    // Two cells apart, across a patch face and across the periodic faces in x.
    p.add(0, m1, {-1.0 + 0.37 * level.dx(0), 0.49, 1.45}, {});
    p.add(1, m2, {1.0 - 1.21 * level.dx(0), 0.49 + 1.3 * level.dx(1), 1.45 - 0.8 * level.dx(2)}, {});
  }
  p.assign_to_hierarchy(*h);
  deposit(level, kRho, p, kernel);
  h->fill_ghosts(0, 1.0);
  for (int q : level.local_patches()) {
    FieldSet& u = level.data(q);
    for_each_cell(level.box(q).grown(g.ghosts(1)), [&](Index i, Index j, Index k) {
      double phi = u(kRho, i, j, k);
      for (int d = 0; d < 3; ++d) {
        if (!g.active(d)) continue;
        const Index e[3] = {d == 0, d == 1, d == 2};
        phi += 0.5 * (u(kRho, i + e[0], j + e[1], k + e[2]) + u(kRho, i - e[0], j - e[1], k - e[2]));
      }
      u(kPhi, i, j, k) = phi;
    });
  }
  central_gradient(*h, 0, kPhi);
  std::array<std::vector<double>, 3> acc;
  interpolate_acceleration(level, kGx, p, acc, kernel);
  // Total momentum change over all ranks, and the size of one force.
  std::vector<double> total(3, 0.0), force(3, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t c = 0; c < 3; ++c) {
      total[c] += p.masses()[i] * acc[c][i];
      if (p.ids()[i] == 0) force[c] = p.masses()[i] * acc[c][i];
    }
  comm.sum(total);
  comm.sum(force);
  const double f = std::sqrt(force[0] * force[0] + force[1] * force[1] + force[2] * force[2]);
  EXPECT_GT(f, 1e-6 * m1);
  for (std::size_t c = 0; c < 3; ++c) EXPECT_LE(std::fabs(total[c]), 1e-12 * f) << "component " << c;
}

INSTANTIATE_TEST_SUITE_P(Layouts, PairMomentum,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(DepositKernel::CIC, DepositKernel::TSC)),
                         [](const auto& info) {
                           return std::to_string(std::get<0>(info.param)) + "d_" + to_string(std::get<1>(info.param));
                         });

TEST(Deposit, GivenParticlesOfTwoLevels_WhenEachLevelIsDeposited_ThenTheRootHoldsAllAndLevelOneItsOwn) {
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(3, 16);
  auto h = two_levels(g, comm);
  Particles p = make_particles(g, 600, comm);
  p.assign_to_hierarchy(*h);
  const Level& fine = h->level(1);
  // Level 1 is [8..23]x[8..23]x[8..19] (two boxes): the clouds of its particles more than one
  // cell inside lie wholly in it; the others may spill over its coarse-fine boundary.
  // Coarse particles within one fine cell of it reach in.
  const Box inside{{9, 9, 9}, {22, 22, 18}}, near{{7, 7, 7}, {24, 24, 20}};
  double inner = 0, owned = 0, reaching = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const IntVect c = cell_of(fine, p.position_of(i));
    if (p.level(i) == 1) owned += p.masses()[i];
    if (p.level(i) == 1 && inside.contains(c)) inner += p.masses()[i];
    if (p.level(i) == 0 && near.contains(c)) reaching += p.masses()[i];
  }
  inner = comm.sum(inner);
  owned = comm.sum(owned);
  reaching = comm.sum(reaching);
  deposit(h->level(0), kRho, p);
  deposit(h->level(1), kRho, p);
  const double m = total_mass(p, comm);
  EXPECT_NEAR(level_mass(h->level(0)), m, 1e-13 * m);
  const double m1 = level_mass(h->level(1));
  EXPECT_GT(inner, 0.0);
  EXPECT_GE(m1, inner * (1 - 1e-13));
  EXPECT_GT(reaching, 0.0);
  EXPECT_LE(m1, (owned + reaching) * (1 + 1e-13));
  EXPECT_LT(owned, m);
}

TEST(Deposit, GivenAParticleAtTheCentreOfAnEdgeCellOfAnOutflowDomain_WhenDeposited_ThenTheEighthBeyondTheFaceIsDropped) {
  const Comm comm = Comm::world();
  Geometry g = periodic_geometry(1, 16);
  g.boundary[0] = {Boundary::Outflow, Boundary::Outflow};
  auto h = root_only(g, 8, comm);
  Level& level = h->level(0);
  Particles p;
  if (comm.root()) {
    p.add(0, 1.0, {level.centre(0, 0), 0.5, 1.5}, {});
    p.add(1, 2.0, {level.centre(0, 9), 0.5, 1.5}, {});  // inside, at a patch face: all kept
  }
  p.assign_to_hierarchy(*h);
  deposit(level, kRho, p);
  EXPECT_NEAR(level_mass(level), 1.0 * 7.0 / 8.0 + 2.0, 1e-14);
}

class CoarseFine : public ::testing::TestWithParam<DepositKernel> {};

// A root-level particle at the centre of the fine cell just outside level 1 (next to its face in
// x, or next to the image of its face across the periodic boundary): TSC puts 1/8 of its mass
// into level 1's first cell layer, CIC nothing.
TEST_P(CoarseFine, GivenACoarseParticleNextToTheFineLevel_WhenLevelOneIsDeposited_ThenItsCloudReachesIn) {
  const DepositKernel kernel = GetParam();
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(3, 16);
  for (int across_periodic = 0; across_periodic < 2; ++across_periodic) {
    auto h = root_only(g, 8, comm);
    const Index x0 = across_periodic ? 24 : 8, x1 = across_periodic ? 31 : 15;
    h->set_level(1, h->make_level(1, {Box{{x0, 8, 8}, {x1, 23, 19}}}));
    const Level& fine = h->level(1);
    const Index outside = across_periodic ? 0 : 7;
    const double m = 3.0 * cell_volume(fine);
    Particles p;
    if (comm.root()) p.add(0, m, {fine.centre(0, outside), fine.centre(1, 12), fine.centre(2, 12)}, {});
    p.assign_to_hierarchy(*h);
    EXPECT_EQ(comm.sum(std::int64_t(p.size() == 1 && p.level(0) == 0)), 1);
    deposit(h->level(1), kRho, p, kernel);
    deposit(h->level(0), kRho, p, kernel);
    const double expected = kernel == DepositKernel::TSC ? m / 8.0 : 0.0;
    EXPECT_NEAR(level_mass(h->level(1)), expected, 1e-15 * m) << (across_periodic ? "periodic image" : "face");
    EXPECT_NEAR(level_mass(h->level(0)), m, 1e-15 * m);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, CoarseFine, ::testing::Values(DepositKernel::CIC, DepositKernel::TSC),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(DepositPlan, GivenAPlanBuiltOnce_WhenReused_ThenItDepositsTheSameBitsAndRefusesAChangedLevel) {
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(3, 16);
  auto h = two_levels(g, comm);
  Particles p = make_particles(g, 500, comm);
  p.assign_to_hierarchy(*h);
  const DepositPlan plan0(h->level(0), DepositKernel::CIC);
  const DepositPlan plan1(h->level(1));
  EXPECT_EQ(plan0.kernel(), DepositKernel::CIC);
  for (int l = 0; l < 2; ++l) {
    Level& level = h->level(l);
    const DepositKernel kernel = l == 0 ? DepositKernel::CIC : DepositKernel::TSC;
    deposit(level, kRho, p, kernel);
    (l == 0 ? plan0 : plan1).deposit(level, kPhi, p);
    for (int q : level.local_patches())
      for_each_cell(level.box(q), [&](Index i, Index j, Index k) {
        ASSERT_EQ(level.data(q)(kRho, i, j, k), level.data(q)(kPhi, i, j, k));
      });
  }
  EXPECT_FALSE(plan0.matches(h->level(1)));
  EXPECT_THROW(plan0.deposit(h->level(1), kRho, p), std::invalid_argument);
  h->set_level(1, h->make_level(1, {Box{{8, 8, 8}, {15, 15, 15}}}));
  EXPECT_FALSE(plan1.matches(h->level(1)));
  EXPECT_TRUE(plan0.matches(h->level(0)));
}

// ---- bit-identity with the one-rank result ---------------------------------------------------

namespace {

std::int64_t bits(double v) {
  std::int64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// The interiors of field `f` of every patch (patch order, cells in C order), as bit patterns;
// each slot is filled by its owner only, so an integer sum over ranks gathers them exactly.
std::vector<std::int64_t> gather_field(const Level& level, int f) {
  std::vector<std::int64_t> out;
  std::vector<std::size_t> offset;
  std::size_t n = 0;
  for (int q = 0; q < level.num_patches(); ++q) {
    offset.push_back(n);
    n += static_cast<std::size_t>(level.box(q).cells());
  }
  out.assign(n, 0);
  for (int q : level.local_patches()) {
    std::size_t at = offset[static_cast<std::size_t>(q)];
    for_each_cell(level.box(q), [&](Index i, Index j, Index k) { out[at++] = bits(level.data(q)(f, i, j, k)); });
  }
  level.comm().sum(out);
  return out;
}

// Per id: position, velocity, level, patch and the accelerations read at the particle.
std::vector<std::int64_t> gather_particles(const Particles& p, const std::array<std::vector<double>, 3>& acc,
                                           std::int64_t total, const Comm& comm) {
  constexpr std::size_t kWords = 11;
  std::vector<std::int64_t> out(static_cast<std::size_t>(total) * kWords, 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::int64_t* w = out.data() + static_cast<std::size_t>(p.ids()[i]) * kWords;
    for (int d = 0; d < 3; ++d) {
      w[d] = bits(p.position(d)[i]);
      w[3 + d] = bits(p.velocity(d)[i]);
      w[6 + d] = bits(acc[static_cast<std::size_t>(d)][i]);
    }
    w[9] = p.level(i) + 1;
    w[10] = p.patch(i) + 1;
  }
  comm.sum(out);
  return out;
}

// Migration, deposit on two levels, a gradient, interpolation, a kick and a drift far enough to
// cross patches and ranks, migration again and a second deposit; everything gathered bitwise.
std::vector<std::vector<std::int64_t>> pipeline(const Comm& comm, int dim) {
  const Geometry g = periodic_geometry(dim, 16);
  auto h = two_levels(g, comm);
  constexpr std::int64_t kTotal = 3000;
  Particles p = make_particles(g, kTotal, comm);
  std::vector<std::vector<std::int64_t>> result;
  for (int round = 0; round < 2; ++round) {
    p.assign_to_hierarchy(*h);
    std::array<std::vector<double>, 3> acc;
    for (int l = 0; l < 2; ++l) {
      deposit(h->level(l), kRho, p, l == 0 ? DepositKernel::TSC : DepositKernel::CIC);
      h->fill_ghosts(l, 1.0);
      central_gradient(*h, l, kRho);
      interpolate_acceleration(h->level(l), kGx, p, acc, l == 0 ? DepositKernel::TSC : DepositKernel::CIC);
      result.push_back(gather_field(h->level(l), kRho));
      result.push_back(gather_field(h->level(l), kGx + 1));
    }
    result.push_back(gather_particles(p, acc, kTotal, comm));
    p.kick(0.01, acc, 1.3, 0.4);
    p.drift(0.3, 1.3);
  }
  return result;
}

}  // namespace

class AcrossRanks : public ::testing::TestWithParam<int> {};

TEST_P(AcrossRanks, GivenTheSameParticles_WhenMigratedDepositedAndInterpolatedOnAnyRankCount_ThenResultsAreBitIdentical) {
  const int dim = GetParam();
  const Comm world = Comm::world();
  const auto parallel = pipeline(world, dim);
  if (!world.root()) return;
  const auto serial = pipeline(Comm(MPI_COMM_SELF), dim);
  ASSERT_EQ(parallel.size(), serial.size());
  // Not vacuous: the deposits and the particle data are there.
  EXPECT_GT(std::count_if(serial[0].begin(), serial[0].end(), [](std::int64_t b) { return b != 0; }), 10);
  EXPECT_GT(std::count_if(serial[4].begin(), serial[4].end(), [](std::int64_t b) { return b != 0; }), 20000);
  for (std::size_t r = 0; r < serial.size(); ++r) {
    ASSERT_EQ(parallel[r].size(), serial[r].size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < serial[r].size(); ++i) differ += parallel[r][i] != serial[r][i];
    EXPECT_EQ(differ, 0u) << "result " << r << " on " << world.size() << " ranks";
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, AcrossRanks, ::testing::Values(1, 2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "d"; });
