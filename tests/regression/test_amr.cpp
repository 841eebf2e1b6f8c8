// Adaptive mesh refinement against exact answers: conservation of the composite solution to
// round-off through sub-cycling, refluxing and regridding; AMR Sod against the exact Riemann
// solution and the uniform grid at the finest resolution.
#include <gtest/gtest.h>

#include <cmath>

#include "run_problem.hpp"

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
                                         "amr.criteria.slope.threshold=[0.6, 0.3]"};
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
  std::printf("3 levels, 100 root steps: relative change of mass %.3e, momentum %.3e, energy %.3e, dye %.3e\n", mass,
              momentum, energy, dye);
  EXPECT_LE(mass, 1e-13);
  EXPECT_LE(momentum, 1e-13);
  EXPECT_LE(energy, 1e-13);
  EXPECT_LE(dye, 1e-13);
}

TEST(AmrSod, GivenA64CellRootAndThreeLevels_ThenL1IsWithin1Point3TimesTheUniformFinestGrid) {
  auto amr = test::run_problem("problems/hydro/sod_amr.toml", {}, "amr_sod");
  ASSERT_EQ(amr->num_levels(), 4);
  const double l1_amr = test::shock_tube_l1_density(*amr, kLeft, kRight, 1.4, 0.5);
  auto uniform = test::run_problem("problems/hydro/sod.toml", {"domain.root_dims=[512, 1, 1]"}, "amr_sod_uniform");
  const double l1_uniform = test::shock_tube_l1_density(*uniform, kLeft, kRight, 1.4, 0.5);
  const double cost_amr = amr->timers().calls("hydro_sweeps"), cost_uniform = uniform->timers().calls("hydro_sweeps");
  std::printf("Sod L1(density): AMR 64 + 3 levels %.4e, uniform 512 %.4e (ratio %.3f)\n", l1_amr, l1_uniform,
              l1_amr / l1_uniform);
  (void)cost_amr;
  (void)cost_uniform;
  EXPECT_LE(l1_amr, 1.3 * l1_uniform);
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

TEST(AmrPulse, GivenAPulseAdvectedThroughCoarseFineBoundaries_ThenL1IsWithin1Point2TimesTheUniformFinestGrid) {
  auto amr = test::run_problem("problems/hydro/pulse2d_amr.toml", {}, "amr_pulse");
  ASSERT_EQ(amr->num_levels(), 3);
  auto uniform = test::run_problem("problems/hydro/pulse2d_amr.toml", {"domain.root_dims=[128, 128, 1]", "amr.max_level=0"},
                                   "amr_pulse_uniform");
  const PulseError a = pulse_error(*amr), u = pulse_error(*uniform);
  std::printf("pulse after one crossing: L1(density) AMR %.4e, uniform 128^2 %.4e (ratio %.3f); largest error beyond "
              "r = 0.3: AMR %.3e, uniform %.3e\n",
              a.l1, u.l1, a.l1 / u.l1, a.far_max, u.far_max);
  EXPECT_LE(a.l1, 1.2 * u.l1);
  // No spurious waves from the coarse-fine boundaries: far from the pulse the gas stays at rest
  // in its background state to within a small fraction of the pulse amplitude (1).
  EXPECT_LE(a.far_max, 1e-3);
}
