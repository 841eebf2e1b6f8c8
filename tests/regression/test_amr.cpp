// Adaptive mesh refinement against exact answers: conservation of the composite solution to
// round-off through sub-cycling, refluxing and regridding; AMR Sod against the exact Riemann
// solution and the uniform grid at the finest resolution.
#include <gtest/gtest.h>

#include <cmath>

#include "run_problem.hpp"
#include "strata/problems/sedov_taylor.hpp"

using namespace strata;

namespace {
const hydro::Prim kLeft{1.0, 0.0, 0.0, 0.0, 1.0};
const hydro::Prim kRight{0.125, 0.0, 0.0, 0.0, 0.1};

double relative_change(double a, double b, double scale) { return std::fabs(b - a) / scale; }
}  // namespace

TEST(AmrConservation, GivenThePeriodic3DBlastOnThreeLevels_WhenRunFor100RootStepsWithRegrids_ThenEveryFieldIsConserved) {
  // A small box so that the test stays short: the finest level covers a changing part of the
  // domain through the run, and regrids every second step of each level.
  const std::vector<std::string> sets = {"domain.root_dims=[12, 12, 12]", "mesh.max_patch_size=16",
                                         "problem.blast.radius=0.15", "time.max_cycles=100", "time.stop_time=100.0",
                                         "amr.regrid_interval=2", "amr.flag_buffer=1",
                                         "amr.criteria.slope.threshold=[0.6, 0.3]", "hydro.internal_energy_budget=true"};
  Params params = load_parameters(test::problem_path("problems/hydro/blast3d_amr.toml"),
                                  [&] {
                                    auto s = sets;
                                    s.push_back("output.dir=\"" + test::temp_output("amr_cons0") + "\"");
                                    return s;
                                  }());
  const Simulation fresh(params, Comm::world());
  ASSERT_EQ(fresh.num_levels(), 3);
  const Totals a = fresh.totals();
  auto sim = test::run_problem("problems/hydro/blast3d_amr.toml", sets, "amr_cons");
  ASSERT_EQ(sim->cycle(), 100);
  EXPECT_EQ(sim->num_levels(), 3);
  EXPECT_LT(sim->hierarchy().level(2).cells(), 48 * 48 * 48);  // coarse-fine faces exist
  EXPECT_GT(sim->timers().calls("regrid"), 100);
  const Totals b = sim->totals();
  const double mass = relative_change(a.mass, b.mass, a.mass);
  const double energy = relative_change(a.energy, b.energy, a.energy);
  double momentum = 0;  // starts at zero: measured against the mass times a unit speed
  for (int d = 0; d < 3; ++d) momentum = std::max(momentum, relative_change(a.momentum[d], b.momentum[d], a.mass));
  // Fields: density, momentum xyz, energy, internal energy density, dye density.
  ASSERT_EQ(b.fields.size(), 7u);
  const double dye = relative_change(a.fields[6], b.fields[6], a.fields[6]);
  // ρe is not conserved: dual energy gives it the p dV source and resets it from E where E is
  // trusted. The run tallies those changes over the composite grid; refluxing, restriction and
  // regridding must move ρe's total by exactly that, and nothing more.
  const double ie_change = b.fields[5] - a.fields[5];
  const double ie_sources = sim->internal_energy_sources();
  const double ie_unexplained = std::fabs(ie_change - ie_sources) / a.fields[5];
  std::printf("3 levels, 100 root steps: relative change of mass %.3e, momentum %.3e, energy %.3e, dye %.3e; rho e "
              "changed by %.4e of its total, its sources %.4e, unexplained %.3e\n",
              mass, momentum, energy, dye, ie_change / a.fields[5], ie_sources / a.fields[5], ie_unexplained);
  EXPECT_LE(mass, 1e-13);
  EXPECT_LE(momentum, 1e-13);
  EXPECT_LE(energy, 1e-13);
  EXPECT_LE(dye, 1e-13);
  EXPECT_GT(std::fabs(ie_sources), 1e-3 * a.fields[5]);  // the sources are there to be accounted for
  EXPECT_LE(ie_unexplained, 1e-13);
}

// Limits of the AMR runs: the measured values (docs/accuracy.md, README "Measured") plus this margin
// (deterministic runs, -ffp-contract=off; the margin absorbs changes of compiler or platform).
constexpr double kMargin = 0.03;

TEST(AmrSod, GivenA64CellRootAndThreeLevels_ThenL1AndCostAreTheMeasuredOnesAgainstTheUniformFinestGrid) {
  auto amr = test::run_problem("problems/hydro/sod_amr.toml", {}, "amr_sod");
  ASSERT_EQ(amr->num_levels(), 4);
  const double l1_amr = test::shock_tube_l1_density(*amr, kLeft, kRight, 1.4, 0.5);
  auto uniform = test::run_problem("problems/hydro/sod.toml", {"domain.root_dims=[512, 1, 1]"}, "amr_sod_uniform");
  const double l1_uniform = test::shock_tube_l1_density(*uniform, kLeft, kRight, 1.4, 0.5);
  std::printf("Sod L1(density): AMR 64 + 3 levels %.4e, uniform 512 %.4e (ratio %.4f); cell updates %.0f against "
              "%.0f (%.2f%%), hydro time %.4f s against %.4f s\n",
              l1_amr, l1_uniform, l1_amr / l1_uniform, amr->cell_updates(), uniform->cell_updates(),
              100 * amr->cell_updates() / uniform->cell_updates(), amr->timers().seconds("hydro_sweeps"),
              uniform->timers().seconds("hydro_sweeps"));
  // Measured: L1 6.8339e-4, 1.0026 times the uniform grid's (6.8164e-4), with 25.79% of its cell
  // updates (37100 of 143872), with the 1-cell nesting zone (the coarse-fine fill reads the parent's
  // ghost cells) and PPM's default flattening ramp w2 = 2. (1-cell zone, w2 = 10: 7.1474e-4, 0.9768,
  // 25.95%; 3-cell zone with the keep rule of issue 18, w2 = 10: 8.1295e-4, 1.1110, 25.85%; before
  // that keep rule: 7.8047e-4, 1.0666, 27.81%, or with w2 = 2: 7.3908e-4, 1.0843, 27.61%.)
  EXPECT_LE(l1_amr, 6.8339e-4 * (1 + kMargin));
  EXPECT_LE(l1_amr / l1_uniform, 1.0026 * (1 + kMargin));
  EXPECT_LE(amr->cell_updates() / uniform->cell_updates(), 0.25787 * (1 + kMargin));
}

namespace {
// Volume-weighted L1 of density against the initial (= exact after whole box crossings) cell
// averages, and the largest error far from the pulse (where the exact density is the background).
struct PulseError {
  double l1 = 0, far_max = 0;
};
PulseError pulse_error(const Simulation& sim) {
  PulseError e;
  double sum = 0.0, far = 0.0;
  test::for_each_composite_cell(sim, [&](const Level& level, const FieldSet& u, Index i, Index j, Index k, double w) {
    const std::array<double, 3> c{level.centre(0, i), level.centre(1, j), level.centre(2, k)};
    const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
    const double exact = sim.problem().state(c, dx).density;
    const double err = std::fabs(u(hydro::kDensity, i, j, k) - exact);
    sum += w * err;
    const double r = std::hypot(c[0] - 0.5, c[1] - 0.5);
    if (r > 0.3) far = std::max(far, err);
  });
  e.l1 = Comm::world().sum(sum);
  e.far_max = Comm::world().max(far);
  return e;
}
}  // namespace

TEST(AmrPulse, GivenAPulseAdvectedThroughCoarseFineBoundaries_ThenL1AndCostAreTheMeasuredOnesAgainstTheUniformFinestGrid) {
  auto amr = test::run_problem("problems/hydro/pulse2d_amr.toml", {}, "amr_pulse");
  ASSERT_EQ(amr->num_levels(), 3);
  auto uniform = test::run_problem("problems/hydro/pulse2d_amr.toml", {"domain.root_dims=[128, 128, 1]", "amr.max_level=0"},
                                   "amr_pulse_uniform");
  const PulseError a = pulse_error(*amr), u = pulse_error(*uniform);
  std::printf("pulse after one crossing: L1(density) AMR %.4e, uniform 128^2 %.4e (ratio %.4f); largest error beyond "
              "r = 0.3: AMR %.4e, uniform %.4e; cell updates %.0f against %.0f (%.2f%%)\n",
              a.l1, u.l1, a.l1 / u.l1, a.far_max, u.far_max, amr->cell_updates(), uniform->cell_updates(),
              100 * amr->cell_updates() / uniform->cell_updates());
  // Measured: L1 3.5739e-4, 1.1135 times the uniform grid's, with 20.33% of its cell updates (1222624 of 6012928),
  // with the 1-cell nesting zone. (With the 3-cell zone and the keep rule of issue 18: 3.5782e-4, 1.1148,
  // 1258432 updates; before that keep rule: 3.6504e-4, 1.1373, 1258496 updates.)
  EXPECT_LE(a.l1, 3.5739e-4 * (1 + kMargin));
  EXPECT_LE(a.l1 / u.l1, 1.1135 * (1 + kMargin));
  EXPECT_LE(amr->cell_updates() / uniform->cell_updates(), 0.20333 * (1 + kMargin));
  // No spurious waves from the coarse-fine boundaries: far from the pulse the gas stays at rest in
  // its background state, to the measured 1.9971e-9 of the pulse amplitude (1; uniform grid 7.0e-13)
  // with the 1-cell nesting zone, whose level 2 reaches level 1's edge and reads its interpolated
  // ghost cells (1.3487e-9 with the 3-cell zone and the keep rule of issue 18; 9.4777e-10 before that
  // keep rule, whose level 1 lies nearer the pulse's level 2).
  EXPECT_LE(a.far_max, 1.9971e-9 * (1 + kMargin));
}

// A regrid whose flags did not change since the last one must change nothing: with a static
// refined region the flags never change, so the run that regrids every second step (each time
// reusing the last clustering, no rebuild) ends bit-identical to the run that never regrids.
TEST(AmrRegridSkip, GivenAStaticRegion_WhenRegridding_ThenTheClusteringRunsOnceAndTheRunEqualsOneThatNeverRegrids) {
  const std::vector<std::string> sets = {"amr.criteria.slope.threshold=[]",
                                         "amr.criteria.region.boxes=[0.25, 0.25, 0.0, 0.75, 0.75, 1.0, 0.375, 0.375, 0.0, "
                                         "0.625, 0.625, 1.0]",
                                         "time.stop_time=0.1"};
  auto regrids = test::run_problem("problems/hydro/pulse2d_amr.toml", sets, "amr_skip_regrid");
  auto never = test::run_problem("problems/hydro/pulse2d_amr.toml",
                                 [&] {
                                   auto s = sets;
                                   s.push_back("amr.regrid_interval=1000000");
                                   return s;
                                 }(),
                                 "amr_skip_never");
  ASSERT_EQ(regrids->num_levels(), 3);
  const Timers& t = regrids->timers();
  std::printf("static region: %lld regrids, %lld flaggings, %lld clusterings, %lld reused\n", t.calls("regrid"),
              t.calls("regrid_flag"), t.calls("regrid_cluster"), t.calls("regrid_reuse"));
  EXPECT_GT(t.calls("regrid"), 10);
  EXPECT_EQ(t.calls("regrid_cluster"), 2);  // the initial hierarchy's two levels, never again
  EXPECT_EQ(t.calls("regrid_reuse"), t.calls("regrid_flag") - 2);
  EXPECT_EQ(never->timers().calls("regrid"), 0);
  ASSERT_EQ(regrids->cycle(), never->cycle());
  for (int l = 0; l < 3; ++l) {
    const Level& a = regrids->hierarchy().level(l);
    const Level& b = never->hierarchy().level(l);
    ASSERT_EQ(a.boxes(), b.boxes());
    for (int p : a.local_patches())
      for_each_cell(a.box(p), [&](Index i, Index j, Index k) {
        for (int v = 0; v < a.data(p).num_fields(); ++v) ASSERT_EQ(a.data(p)(v, i, j, k), b.data(p)(v, i, j, k));
      });
  }
}

// The keep rule of the regrid: level l+1 is built large enough for level l+1's own grown flags
// plus the nesting zone, across periodic faces too, so that level l+2 refines every one of them
// (as ENZO's does). A static region flags the same half box on levels 0 and 1, touching the
// periodic face x = 0: without the rule level 2 stops the nesting zone short of level 1's grown
// flags at x = 0.5 (level 1 ends where level 0's grown flags end) and at x = 0 (level 1 ends at the
// face, its periodic image is uncovered).
TEST(AmrNestingKeep, GivenRegionFlagsAtLevelOnesEdgeAndAPeriodicFace_WhenRegridded_ThenLevelTwoCoversEveryGrownFlag) {
  // (The initial hierarchy is built once from the root up, before level 1 has flags of its own:
  // there level 2 misses 226 of the 1122 grown flags; the first regrids bring it to all.)
  const std::vector<std::string> sets = {"amr.criteria.slope.threshold=[]", "amr.flag_buffer=1",
                                         "amr.criteria.region.boxes=[0.0, 0.25, 0.0, 0.5, 0.75, 1.0, 0.0, 0.25, 0.0, "
                                         "0.5, 0.75, 1.0]",
                                         "time.stop_time=0.05"};
  auto sim = test::run_problem("problems/hydro/pulse2d_amr.toml", sets, "amr_nesting_keep");
  ASSERT_EQ(sim->num_levels(), 3);
  EXPECT_GT(sim->timers().calls("regrid"), 2);
  const Hierarchy& h = sim->hierarchy();
  EXPECT_TRUE(h.properly_nested(1, 1));  // the regrid's nesting zone, 1 parent cell
  EXPECT_TRUE(h.properly_nested(2, 1));
  // Level 1's grown flags: the cells of level 1 (64 x 64) whose centres lie in the region, x in
  // [0, 0.5] and y in [0.25, 0.75], grown by one cell inside the domain.
  ASSERT_EQ(h.level(1).dx(0), 1.0 / 64);
  const Box grown{{0, 15, 0}, {32, 48, 0}};
  Index missing = 0;
  for_each_cell(grown, [&](Index i, Index j, Index k) {
    bool covered = false;
    for (const Box& b : h.level(2).boxes()) covered = covered || b.coarsened({2, 2, 1}).contains(IntVect{i, j, k});
    if (!covered) ++missing;
  });
  std::printf("level 1 %lld cells, level 2 %lld cells, %lld of level 1's %lld grown flags not refined\n",
              static_cast<long long>(h.level(1).cells()), static_cast<long long>(h.level(2).cells()),
              static_cast<long long>(missing), static_cast<long long>(grown.cells()));
  EXPECT_EQ(missing, 0);
  // Level 1 wraps across x = 0: it holds cells at the top of x (level 1's x index 60-63).
  bool wraps = false;
  for (const Box& b : h.level(1).boxes()) wraps = wraps || b.hi[0] == 63;
  EXPECT_TRUE(wraps);
}

namespace {
// Radius of the density maximum of a radial profile (bins of `width`), refined by the parabola
// through the peak bin and its neighbours.
double peak_radius(const std::vector<double>& sum, const std::vector<double>& weight, double width) {
  std::size_t peak = 1;
  auto mean = [&](std::size_t b) { return weight[b] > 0 ? sum[b] / weight[b] : 0.0; };
  for (std::size_t b = 1; b + 1 < sum.size(); ++b)
    if (mean(b) > mean(peak)) peak = b;
  const double a = mean(peak - 1), c = mean(peak), e = mean(peak + 1);
  const double denom = a - 2 * c + e;
  const double offset = denom != 0.0 ? 0.5 * (a - e) / denom : 0.0;
  return (double(peak) + 0.5 + offset) * width;
}
}  // namespace

namespace {
void check_amr_sedov(const std::vector<std::string>& sets, int levels) {
  auto sim = test::run_problem("problems/hydro/sedov3d_amr.toml", sets, "amr_sedov");
  ASSERT_EQ(sim->num_levels(), levels);
  const double finest = sim->hierarchy().level(sim->num_levels() - 1).dx(0);
  const double width = 0.5 * finest;
  const std::size_t nbins = static_cast<std::size_t>(0.6 / width);
  // Directions: 6 bins in cos θ and 12 in φ (equal solid angle); one radial profile each, and the
  // angle average (volume-weighted composite cells).
  const int nmu = 6, nphi = 12, ndir = nmu * nphi;
  std::vector<double> sum(nbins * std::size_t(ndir + 1), 0.0), weight(sum.size(), 0.0);
  test::for_each_composite_cell(*sim, [&](const Level& level, const FieldSet& u, Index i, Index j, Index k, double w) {
    const double x = level.centre(0, i), y = level.centre(1, j), z = level.centre(2, k);
    const double r = std::sqrt(x * x + y * y + z * z);
    const std::size_t b = static_cast<std::size_t>(r / width);
    if (b >= nbins || r == 0.0) return;
    const int mu = std::min(nmu - 1, static_cast<int>((z / r + 1.0) * 0.5 * nmu));
    const int phi = std::min(nphi - 1, static_cast<int>((std::atan2(y, x) + M_PI) / (2 * M_PI) * nphi));
    const double rho = u(hydro::kDensity, i, j, k);
    for (std::size_t slot : {std::size_t(mu * nphi + phi), std::size_t(ndir)}) {
      sum[slot * nbins + b] += w * rho;
      weight[slot * nbins + b] += w;
    }
  });
  Comm::world().sum(sum);
  Comm::world().sum(weight);
  auto profile = [&](int slot, std::vector<double>& s, std::vector<double>& wt) {
    s.assign(sum.begin() + slot * std::ptrdiff_t(nbins), sum.begin() + (slot + 1) * std::ptrdiff_t(nbins));
    wt.assign(weight.begin() + slot * std::ptrdiff_t(nbins), weight.begin() + (slot + 1) * std::ptrdiff_t(nbins));
  };
  std::vector<double> s, wt;
  profile(ndir, s, wt);
  const double radius = peak_radius(s, wt, width);
  double spread = 0.0;
  for (int dir = 0; dir < ndir; ++dir) {
    profile(dir, s, wt);
    const double rd = peak_radius(s, wt, width);
    spread += (rd - radius) * (rd - radius);
  }
  spread = std::sqrt(spread / ndir);
  const sedov_taylor::Blast blast(1.4, 3);
  const double exact = blast.shock_radius(1.0, 1.0, sim->time());
  std::printf("AMR Sedov 3D (%lld^3 root, %d levels): shock radius %.5f, exact %.5f (%+.2f%%); rms spread over %d directions "
              "%.3f finest cells\n",
              (long long)sim->root().domain().length(0), levels, radius, exact, 100 * (radius / exact - 1), ndir,
              spread / finest);
  EXPECT_NEAR(radius / exact, 1.0, 0.01);
  EXPECT_LE(spread, finest);
}

}  // namespace

// 32³ root + 1 level (finest 64³), the deposit as large as sedov3d.toml's at 64³; regrids every
// second step; the shock flagged by its pressure jump.
TEST(AmrSedov, GivenA32CubedRootAndOneLevel_ThenTheShockRadiusIsWithin1PercentAndRoundToAFinestCell) {
  check_amr_sedov({"domain.root_dims=[32, 32, 32]", "problem.sedov.radius_cells=1.5", "mesh.max_patch_size=16",
                   "amr.max_level=1", "amr.regrid_interval=2"},
                  2);
}

// The configuration: sedov3d_amr.toml as it stands (64³ root + 2 levels, finest 256³).
TEST(AmrSedovSlow, GivenA64CubedRootAndTwoLevels_ThenTheShockRadiusIsWithin1PercentAndRoundToAFinestCell) {
  check_amr_sedov({"amr.regrid_interval=2"}, 3);
}

