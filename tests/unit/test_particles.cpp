// Particles: storage and attributes, the comoving kick-drift-kick pieces against analytic
// solutions (harmonic oscillator, power-law and exponential expansion), the time-step limit, and
// migration to the rank of the finest containing patch of a two-level hierarchy with periodic,
// reflecting and outflow faces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <memory>
#include <numbers>
#include <vector>

#include "particle_fixtures.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/particles/particles.hpp"

using namespace strata;

using test::uniform01;
using test::periodic_geometry;

namespace {



std::vector<FieldInfo> fields() { return {{"density", -1}}; }

// Root 16^dim in tiles of 8, and a level 1 of two boxes in the middle of the domain.
std::unique_ptr<Hierarchy> two_levels(const Geometry& g, const Comm& comm) {
  auto h = std::make_unique<Hierarchy>(g, 2, fields(), 2, tile_box(g.root_box(), 8, 4), comm);
  const int dim = g.dimensionality();
  auto box = [&](Index x0, Index x1) {
    return Box{{x0, dim >= 2 ? 8 : 0, dim >= 3 ? 8 : 0}, {x1, dim >= 2 ? 23 : 0, dim >= 3 ? 19 : 0}};
  };
  h->set_level(1, h->make_level(1, {box(4, 15), box(16, 27)}));
  return h;
}

// The finest (level, patch) containing x, by brute force over every box.
std::pair<int, int> finest_by_search(const Hierarchy& h, const std::array<double, 3>& x) {
  for (int l = h.num_levels() - 1; l >= 0; --l) {
    const Level& level = h.level(l);
    const IntVect c = cell_of(level, x);
    for (int p = 0; p < level.num_patches(); ++p)
      if (level.box(p).contains(c)) return {l, p};
  }
  return {-1, -1};
}

// Checks the state after assign_to_hierarchy: wrapped, owned here by the finest patch, sorted
// by id, each of the `total` ids exactly once over all ranks.
void expect_assigned(const Hierarchy& h, const Particles& parts, std::int64_t total) {
  const Geometry& g = h.geometry();
  const int me = h.comm().rank();
  std::vector<std::int64_t> seen(static_cast<std::size_t>(total), 0);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto x = parts.position_of(i);
    for (int d = 0; d < 3; ++d) {
      if (!g.active(d)) continue;
      EXPECT_GE(x[static_cast<std::size_t>(d)], g.lo[static_cast<std::size_t>(d)]);
      EXPECT_LT(x[static_cast<std::size_t>(d)], g.hi[static_cast<std::size_t>(d)]);
    }
    const auto [l, p] = finest_by_search(h, x);
    ASSERT_GE(l, 0);
    EXPECT_EQ(parts.level(i), l);
    EXPECT_EQ(parts.patch(i), p);
    EXPECT_EQ(h.level(l).owner()[static_cast<std::size_t>(p)], me);
    if (i > 0) {
      EXPECT_LT(parts.ids()[i - 1], parts.ids()[i]);
    }
    ++seen[static_cast<std::size_t>(parts.ids()[i])];
    EXPECT_EQ(parts.attribute("tag")[i], 0.5 * double(parts.ids()[i]));
  }
  h.comm().sum(seen);
  for (std::int64_t id = 0; id < total; ++id) EXPECT_EQ(seen[static_cast<std::size_t>(id)], 1) << "id " << id;
}

}  // namespace

TEST(ParticleStorage, GivenAttributes_WhenParticlesAreAdded_ThenEveryArrayKeepsOneValuePerParticle) {
  Particles p;
  const int mass2 = p.add_attribute("metallicity");
  EXPECT_THROW(p.add_attribute("metallicity"), std::invalid_argument);
  p.add(7, 2.0, {0.1, 0.2, 0.3}, {1, 2, 3});
  p.add(3, 1.0, {0.4, 0.5, 0.6}, {4, 5, 6});
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.attribute(mass2).size(), 2u);
  EXPECT_EQ(p.attribute_index("nope"), -1);
  EXPECT_THROW(p.attribute("nope"), std::out_of_range);
  p.attribute("metallicity")[1] = 0.02;
  EXPECT_EQ(p.level(0), -1);
  EXPECT_EQ(p.patch(1), -1);
  EXPECT_EQ(p.position(2)[1], 0.6);  // position(d)[i]
  EXPECT_EQ(p.velocity(1)[0], 2.0);
  // Lending an array of one's own: swapped in whole, the old values handed back.
  std::vector<double> mine{0.5, 0.25};
  p.swap_attribute(mass2, mine);
  EXPECT_EQ(p.attribute(mass2)[0], 0.5);
  EXPECT_EQ(p.attribute(mass2)[1], 0.25);
  ASSERT_EQ(mine.size(), 2u);
  EXPECT_EQ(mine[1], 0.02);
  std::vector<double> short_one{1.0};
  EXPECT_THROW(p.swap_attribute(mass2, short_one), std::invalid_argument);
  EXPECT_THROW(p.swap_attribute(5, mine), std::out_of_range);
}

// g = −ω² x supplied analytically; period 1; KDK with a = 1, ȧ = 0.
namespace {
struct Oscillator {
  double omega = 2.0 * std::numbers::pi;
  void accel(const Particles& p, std::array<std::vector<double>, 3>& g) const {
    for (int d = 0; d < 3; ++d) {
      g[static_cast<std::size_t>(d)].resize(p.size());
      for (std::size_t i = 0; i < p.size(); ++i) g[static_cast<std::size_t>(d)][i] = -omega * omega * p.position(d)[i];
    }
  }
  void step(Particles& p, double dt, std::array<std::vector<double>, 3>& g) const {
    accel(p, g);
    p.kick(0.5 * dt, g, 1.0, 0.0);
    p.drift(dt, 1.0);
    accel(p, g);
    p.kick(0.5 * dt, g, 1.0, 0.0);
  }
  double energy(const Particles& p, std::size_t i) const {
    double e = 0;
    for (int d = 0; d < 3; ++d)
      e += 0.5 * p.velocity(d)[i] * p.velocity(d)[i] + 0.5 * omega * omega * p.position(d)[i] * p.position(d)[i];
    return e;
  }
  // Largest relative energy error over the first and the last 10 of `periods` periods.
  std::pair<double, double> run(int steps_per_period, int periods) const {
    Particles p;
    p.add(0, 1.0, {1.0, 0.0, -0.3}, {0.0, 2.0, 1.0});
    const double e0 = energy(p, 0), dt = 1.0 / steps_per_period;
    std::array<std::vector<double>, 3> g;
    double first = 0, last = 0;
    for (int n = 0; n < periods * steps_per_period; ++n) {
      step(p, dt, g);
      const double err = std::fabs(energy(p, 0) - e0) / e0;
      if (n < 10 * steps_per_period) first = std::max(first, err);
      if (n >= (periods - 10) * steps_per_period) last = std::max(last, err);
    }
    return {first, last};
  }
};
}  // namespace

TEST(Leapfrog, GivenAHarmonicOscillator_WhenRunFor100Periods_ThenEnergyErrorIsSecondOrderAndDoesNotDrift) {
  const Oscillator osc;
  const auto [first64, last64] = osc.run(64, 100);
  const auto [first128, last128] = osc.run(128, 100);
  const double wdt = osc.omega / 64.0;
  RecordProperty("max_rel_energy_error_64_first10", std::to_string(first64));
  RecordProperty("max_rel_energy_error_64_last10", std::to_string(last64));
  RecordProperty("max_rel_energy_error_128_first10", std::to_string(first128));
  EXPECT_LT(first64, 0.25 * wdt * wdt);
  // Bounded, not growing: the last periods are no worse than the first.
  EXPECT_LT(last64, 1.001 * first64);
  EXPECT_LT(last128, 1.001 * first128);
  // Second order: halving dt quarters the error.
  EXPECT_NEAR(first64 / first128, 4.0, 0.2);
}

TEST(Leapfrog, GivenAnOscillatorRunForward_WhenRunBackWithMinusDt_ThenItReturnsToTheStartToRoundOff) {
  const Oscillator osc;
  Particles p;
  p.add(0, 1.0, {1.0, 0.0, -0.3}, {0.0, 2.0, 1.0});
  p.add(1, 1.0, {-0.2, 0.7, 0.1}, {0.5, -1.0, 0.0});
  const Particles start = p;
  std::array<std::vector<double>, 3> g;
  const double dt = 1.0 / 64.0;
  for (int n = 0; n < 64 * 100; ++n) osc.step(p, dt, g);
  EXPECT_GT(std::fabs(p.velocity(0)[1] - start.velocity(0)[1]), 1e-6);  // it did move
  for (int n = 0; n < 64 * 100; ++n) osc.step(p, -dt, g);
  double worst = 0;
  for (std::size_t i = 0; i < 2; ++i)
    for (int d = 0; d < 3; ++d)
      worst = std::max({worst, std::fabs(p.position(d)[i] - start.position(d)[i]),
                        std::fabs(p.velocity(d)[i] - start.velocity(d)[i])});
  char text[32];
  std::snprintf(text, sizeof text, "%.3e", worst);
  RecordProperty("max_abs_return_error", text);
  for (std::size_t i = 0; i < 2; ++i)
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(p.position(d)[i], start.position(d)[i], 1e-12);
      EXPECT_NEAR(p.velocity(d)[i], start.velocity(d)[i], 1e-12);
    }
}

TEST(Kick, GivenNoExpansion_WhenKicked_ThenVelocityIsExactlyVPlusGDt) {
  Particles p;
  p.add(0, 1.0, {0, 0, 0}, {0.3, -1.7, 2.9});
  const std::array<std::vector<double>, 3> g{std::vector<double>{0.123}, {-4.56}, {7.89}};
  const double dt = 0.0137;
  p.kick(dt, g, 1.0, 0.0);
  EXPECT_EQ(p.velocity(0)[0], 0.3 + 0.123 * dt);
  EXPECT_EQ(p.velocity(1)[0], -1.7 + -4.56 * dt);
  EXPECT_EQ(p.velocity(2)[0], 2.9 + 7.89 * dt);
  p.drift(dt, 1.0);
  EXPECT_EQ(p.position(0)[0], p.velocity(0)[0] * dt);
  // Drift in comoving form: x += v dt / a.
  p.drift(dt, 2.0);
  EXPECT_DOUBLE_EQ(p.position(0)[0], p.velocity(0)[0] * dt * 1.5);
  EXPECT_THROW(p.kick(dt, {std::vector<double>{}, {}, {}}, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(p.drift(dt, 0.0), std::invalid_argument);
}

TEST(Kick, GivenExponentialExpansion_WhenKicked_ThenTheDragIsIntegratedExactly) {
  // a = e^{Ht}: ȧ/a = H constant, so v(t) = v0 e^{−Ht} (+ the exact g term) for any step size.
  const double h = 0.8, g0 = 0.3;
  Particles p;
  p.add(0, 1.0, {0, 0, 0}, {1.0, 0.0, 0.0});
  std::array<std::vector<double>, 3> g{std::vector<double>{0.0}, {g0}, {0.0}};
  double t = 0.0;
  for (int n = 0; n < 10; ++n, t += 0.25) {
    const double tm = t + 0.125, a = std::exp(h * tm);
    // The g term with a held at tm: (g/a)(1 − e^{−H dt})/H per kick; compare the drag alone.
    p.kick(0.25, g, a, h * a);
  }
  EXPECT_NEAR(p.velocity(0)[0], std::exp(-h * t), 1e-14);
  EXPECT_GT(p.velocity(1)[0], 0.0);
}

namespace {
// dv/dt = −(ȧ/a)v + g/a with a = t^p and constant g: d(av)/dt = g, so a v = a0 v0 + g (t − t0).
// KDK from t = 1 to 8 in n steps, a and ȧ at the middle of every half-kick; returns |v − exact|.
double power_law_error(int n, double g0) {
  const double p = 2.0 / 3.0, t0 = 1.0, t1 = 8.0, v0 = 1.0;
  auto a_of = [&](double t) { return std::pow(t, p); };
  auto adot_of = [&](double t) { return p * std::pow(t, p - 1.0); };
  Particles parts;
  parts.add(0, 1.0, {0, 0, 0}, {v0, 0.0, 0.0});
  const std::array<std::vector<double>, 3> g{std::vector<double>{g0}, {0.0}, {0.0}};
  const double dt = (t1 - t0) / n;
  for (int s = 0; s < n; ++s) {
    const double t = t0 + s * dt;
    parts.kick(0.5 * dt, g, a_of(t + 0.25 * dt), adot_of(t + 0.25 * dt));
    parts.drift(dt, a_of(t + 0.5 * dt));
    parts.kick(0.5 * dt, g, a_of(t + 0.75 * dt), adot_of(t + 0.75 * dt));
  }
  const double exact = (a_of(t0) * v0 + g0 * (t1 - t0)) / a_of(t1);
  return std::fabs(parts.velocity(0)[0] - exact);
}
}  // namespace

TEST(Kick, GivenPowerLawExpansion_WhenIntegrated_ThenVelocityFollowsTheAnalyticDecayAtSecondOrder) {
  for (double g0 : {0.0, 0.7}) {
    const double e1 = power_law_error(40, g0), e2 = power_law_error(80, g0);
    char text[64];
    std::snprintf(text, sizeof text, "%.3e %.3e", e1, e2);
    RecordProperty(g0 == 0.0 ? "error_40_80_steps_g0" : "error_40_80_steps_g07", text);
    EXPECT_LT(e1, 1e-4) << "g = " << g0;
    EXPECT_NEAR(e1 / e2, 4.0, 0.3) << "g = " << g0;
  }
}

TEST(ParticleTimestep, GivenParticlesOfTwoLevels_WhenLimited_ThenCourantTimesADxOverMaxSpeedOfThatLevel) {
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(3, 16);
  auto h = two_levels(g, comm);
  Particles p;
  p.add_attribute("tag");
  if (comm.root()) {
    p.add(0, 1.0, {-0.9, 0.1, 0.6}, {0.5, -3.0, 0.1});  // root level only
    p.add(1, 1.0, {0.0, 0.5, 1.5}, {0.2, 0.1, 1.0});    // inside level 1
  }
  p.assign_to_hierarchy(*h);
  EXPECT_DOUBLE_EQ(p.timestep(h->level(0), 0.5, 2.0), 0.5 * 2.0 * (1.0 / 16.0) / 3.0);
  EXPECT_DOUBLE_EQ(p.timestep(h->level(1), 0.5, 2.0), 0.5 * 2.0 * (2.0 / 32.0) / 1.0);
  Particles none;
  EXPECT_EQ(none.timestep(h->level(0), 0.5, 1.0), std::numeric_limits<double>::infinity());
}

TEST(LevelMigration, GivenParticlesThatMovedBetweenLevels_WhenReassignedAboveAMinLevelOrNoFiner_ThenOnlyThoseLevelsChange) {
  // The W-cycle's migrations: after a level's drift, its particles go to a sibling patch or (having
  // left the level) down, never up (Search::NoFiner); at the end of a level step only the levels
  // from min_level up are reassigned.
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(3, 16);
  auto h = two_levels(g, comm);
  const Level& fine = h->level(1);
  auto at = [&](Index i, Index j, Index k) { return std::array<double, 3>{fine.centre(0, i), fine.centre(1, j), fine.centre(2, k)}; };
  Particles p;
  p.add_attribute("tag");
  if (comm.root()) {
    p.add(0, 1.0, at(10, 16, 12), {0, 0, 0});  // level 1, patch 0
    p.add(1, 1.0, at(20, 16, 12), {0, 0, 0});  // level 1, patch 1
    p.add(2, 1.0, at(0, 0, 0), {0, 0, 0});     // the root only
  }
  p.assign_to_hierarchy(*h);
  auto owner = [&](std::int64_t id) {
    std::vector<double> lp{0.0, 0.0};
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.ids()[i] == id) lp = {double(p.level(i)) + 1.0, double(p.patch(i)) + 1.0};
    comm.sum(lp);
    return std::pair<int, int>{int(lp[0]) - 1, int(lp[1]) - 1};
  };
  EXPECT_EQ(owner(0), (std::pair<int, int>{1, 0}));
  EXPECT_EQ(owner(1), (std::pair<int, int>{1, 1}));
  EXPECT_EQ(owner(2).first, 0);
  auto move = [&](std::int64_t id, const std::array<double, 3>& x) {
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.ids()[i] == id)
        for (int d = 0; d < 3; ++d) p.position(d)[i] = x[static_cast<std::size_t>(d)];
  };
  move(0, at(18, 16, 12));  // into the sibling patch
  move(1, at(30, 16, 12));  // out of level 1
  move(2, at(10, 16, 12));  // a root particle into level 1
  p.assign_to_hierarchy(*h, 0, Particles::Search::NoFiner);
  EXPECT_EQ(owner(0), (std::pair<int, int>{1, 1}));
  EXPECT_EQ(owner(1).first, 0);
  EXPECT_EQ(owner(2).first, 0);  // not promoted
  // min_level 1: the root's particles keep their owner, even inside level 1.
  p.assign_to_hierarchy(*h, 1);
  EXPECT_EQ(owner(2).first, 0);
  EXPECT_EQ(owner(0), (std::pair<int, int>{1, 1}));
  // Handed down by set_level: looked up from that level, whatever min_level.
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.ids()[i] == 0) p.set_level(i, 0);
  p.assign_to_hierarchy(*h, 1, Particles::Search::NoFiner);
  EXPECT_EQ(owner(0).first, 0);
  // Everything from the root up: the finest again.
  p.assign_to_hierarchy(*h);
  EXPECT_EQ(owner(0), (std::pair<int, int>{1, 1}));
  EXPECT_EQ(owner(2), (std::pair<int, int>{1, 0}));
  EXPECT_EQ(owner(1).first, 0);
}

TEST(ParticleTimestep, GivenFinerTooWhenLimited_ThenTheFinerLevelsParticlesCountOnThisLevelsMesh) {
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(3, 16);
  auto h = two_levels(g, comm);
  Particles p;
  if (comm.root()) {
    p.add(0, 1.0, {-0.9, 0.1, 0.6}, {0.5, -3.0, 0.1});  // root level only
    p.add(1, 1.0, {0.0, 0.5, 1.5}, {0.2, 0.1, 8.0});    // inside level 1 (Δz = 2/32 there)
  }
  p.assign_to_hierarchy(*h);
  EXPECT_DOUBLE_EQ(p.timestep(h->level(0), 0.5, 2.0), 0.5 * 2.0 * (1.0 / 16.0) / 3.0);
  EXPECT_DOUBLE_EQ(p.timestep(h->level(0), 0.5, 2.0, true), 0.5 * 2.0 * (4.0 / 32.0) / 8.0);
  EXPECT_DOUBLE_EQ(p.timestep(h->level(1), 0.5, 2.0, true), 0.5 * 2.0 * (2.0 / 32.0) / 8.0);
}

class Migration : public ::testing::TestWithParam<int> {};

TEST_P(Migration, GivenParticlesAnywhere_WhenAssignedAndDriftedAcrossPatchesAndRanks_ThenEachEndsOnceOnItsFinestOwner) {
  const int dim = GetParam();
  const Comm comm = Comm::world();
  const Geometry g = periodic_geometry(dim, 16);
  auto h = two_levels(g, comm);
  constexpr std::int64_t kTotal = 1500;
  Particles p;
  p.add_attribute("tag");
  // Each rank starts with an arbitrary share, positions up to half a domain outside it.
  for (std::int64_t id = comm.rank(); id < kTotal; id += comm.size()) {
    std::array<double, 3> x{}, v{};
    for (std::size_t d = 0; d < 3; ++d) {
      const double length = g.hi[d] - g.lo[d];
      x[d] = g.lo[d] + length * (2.0 * uniform01(std::uint64_t(id), d) - 0.5);
      v[d] = length * (uniform01(std::uint64_t(id), d + 3) - 0.5);
    }
    // Some exactly on patch faces and on the periodic faces.
    if (id % 7 == 0) x[0] = id % 2 ? g.lo[0] : 0.0;
    if (id % 11 == 0) x[0] = g.hi[0];
    const std::size_t i = p.add(id, 1.0, x, v);
    p.attribute("tag")[i] = 0.5 * double(id);
  }
  p.assign_to_hierarchy(*h);
  expect_assigned(*h, p, kTotal);
  // Drift far enough to cross patches, ranks and periodic faces, then migrate again.
  for (int round = 0; round < 2; ++round) {
    p.drift(0.37, 1.0);
    const MigrationStats s = p.assign_to_hierarchy(*h);
    EXPECT_EQ(s.removed, 0);
    EXPECT_EQ(comm.sum(s.sent), comm.sum(s.received));
    expect_assigned(*h, p, kTotal);
  }
  // Regrids between migrations: the look-ups kept from the last call must follow level 1's new
  // boxes, its removal and its return with yet other boxes.
  auto box = [&](Index x0, Index x1, Index y0, Index y1) {
    return Box{{x0, dim >= 2 ? y0 : 0, dim >= 3 ? 4 : 0}, {x1, dim >= 2 ? y1 : 0, dim >= 3 ? 27 : 0}};
  };
  h->set_level(1, h->make_level(1, {box(0, 11, 0, 15), box(20, 27, 0, 15), box(28, 31, 8, 31)}));
  p.assign_to_hierarchy(*h);
  expect_assigned(*h, p, kTotal);
  h->truncate(1);
  p.assign_to_hierarchy(*h);
  expect_assigned(*h, p, kTotal);
  h->set_level(1, h->make_level(1, {box(8, 23, 4, 27)}));
  p.drift(0.37, 1.0);
  p.assign_to_hierarchy(*h);
  expect_assigned(*h, p, kTotal);
}

INSTANTIATE_TEST_SUITE_P(Dimensions, Migration, ::testing::Values(1, 2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "d"; });

TEST(MigrationFaces, GivenReflectingAndOutflowFaces_WhenParticlesCrossThem_ThenTheyAreMirroredOrRemoved) {
  const Comm comm = Comm::world();
  Geometry g = periodic_geometry(2, 16);
  g.boundary[0] = {Boundary::Reflecting, Boundary::Reflecting};
  g.boundary[1] = {Boundary::Outflow, Boundary::Outflow};
  auto h = two_levels(g, comm);
  Particles p;
  p.add_attribute("tag");
  if (comm.root()) {
    p.add(0, 1.0, {1.25, 0.5, 1.0}, {2.0, 0.0, 0.0});   // beyond x_hi = 1: back to 0.75, v flips
    p.add(1, 1.0, {-1.5, 0.5, 1.0}, {-1.0, 1.0, 0.0});  // beyond x_lo = −1: back to −0.5
    p.add(2, 1.0, {0.0, -0.01, 1.0}, {0.0, 0.0, 0.0});  // beyond y_lo: removed
    p.add(3, 1.0, {0.0, 1.0, 1.0}, {0.0, 0.0, 0.0});    // on y_hi: outside, removed
    p.add(4, 1.0, {1.0, 0.5, 1.0}, {1.0, 0.0, 0.0});    // on x_hi: mirrored just inside
  }
  const MigrationStats s = p.assign_to_hierarchy(*h);
  EXPECT_EQ(comm.sum(s.removed), 2);
  EXPECT_EQ(comm.sum(std::int64_t(p.size())), 3);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto x = p.position_of(i);
    EXPECT_EQ(finest_by_search(*h, x).first, p.level(i));
    if (p.ids()[i] == 0) {
      EXPECT_DOUBLE_EQ(x[0], 0.75);
      EXPECT_EQ(p.velocity(0)[i], -2.0);
    }
    if (p.ids()[i] == 1) {
      EXPECT_DOUBLE_EQ(x[0], -0.5);
      EXPECT_EQ(p.velocity(0)[i], 1.0);
      EXPECT_EQ(p.velocity(1)[i], 1.0);
    }
    if (p.ids()[i] == 4) {
      EXPECT_LT(x[0], 1.0);
      EXPECT_GT(x[0], 1.0 - 1e-15);
    }
  }
}

TEST(Wrap, GivenPositionsOutsideAPeriodicDomain_WhenWrapped_ThenTheyLieInLoHi) {
  const Geometry g = periodic_geometry(3, 16);
  const auto x = wrap_periodic(g, {3.5, -0.25, 2.5});
  EXPECT_DOUBLE_EQ(x[0], -0.5);
  EXPECT_DOUBLE_EQ(x[1], 0.75);
  EXPECT_DOUBLE_EQ(x[2], 0.5);
  const auto y = wrap_periodic(g, {-1.0 - 1e-18, 0.5, 1.0});
  EXPECT_GE(y[0], -1.0);
  EXPECT_LT(y[0], 1.0);
}

// The sparse all-to-all migration and the deposit send through: each rank sends rank + 1 values to
// the next rank and rank + 2 to the one after (nothing to the others, nothing to itself), so on 4
// ranks some pairs exchange nothing; every rank must get exactly its blocks, in rank order.
TEST(ExchangeBlocks, GivenBlocksForSomeRanksOnly_ThenEachRankReceivesItsBlocksInRankOrder) {
  const Comm comm = Comm::world();
  const int n = comm.size(), me = comm.rank();
  auto value = [](int from, int to, int k) { return 1000.0 * from + 10.0 * to + k; };
  std::vector<int> count(static_cast<std::size_t>(n), 0);
  std::vector<std::vector<double>> blocks(static_cast<std::size_t>(n));
  if (n > 1) {
    const int next = (me + 1) % n, after = (me + 2) % n;
    for (int k = 0; k < me + 1; ++k) blocks[static_cast<std::size_t>(next)].push_back(value(me, next, k));
    if (after != me)
      for (int k = 0; k < me + 2; ++k) blocks[static_cast<std::size_t>(after)].push_back(value(me, after, k));
  }
  std::vector<double> send;
  for (int r = 0; r < n; ++r) {
    count[static_cast<std::size_t>(r)] = static_cast<int>(blocks[static_cast<std::size_t>(r)].size());
    send.insert(send.end(), blocks[static_cast<std::size_t>(r)].begin(), blocks[static_cast<std::size_t>(r)].end());
  }
  const std::vector<double> got = comm.exchange_blocks(send, count);
  std::vector<double> expected;
  for (int from = 0; from < n && n > 1; ++from) {
    if ((from + 1) % n == me)
      for (int k = 0; k < from + 1; ++k) expected.push_back(value(from, me, k));
    if ((from + 2) % n == me && (from + 2) % n != from)
      for (int k = 0; k < from + 2; ++k) expected.push_back(value(from, me, k));
  }
  EXPECT_EQ(got, expected) << "rank " << me << " of " << n;
  if (n > 1) {
    EXPECT_FALSE(got.empty());  // rank me − 1 always sends here
  }
  // A block for this rank itself is refused (it is not traffic: the caller keeps it).
  std::vector<int> own(static_cast<std::size_t>(n), 0);
  own[static_cast<std::size_t>(me)] = 1;
  EXPECT_THROW(comm.exchange_blocks({1.0}, own), std::invalid_argument);
}
