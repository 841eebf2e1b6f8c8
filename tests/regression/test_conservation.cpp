// Conservation to round-off on a periodic domain: total mass, momentum and energy of the 3D
// blast over 50 cycles, for each solver combination the run can select.
#include <gtest/gtest.h>

#include <cmath>

#include "run_problem.hpp"

using namespace strata;

TEST(Conservation, GivenThePeriodic3DBlast_WhenRunFor50Cycles_ThenMassMomentumEnergyAreConservedToRoundOff) {
  auto sim = test::run_problem("problems/hydro/blast3d.toml", {"time.max_cycles=50", "time.stop_time=10.0"},
                               "conservation");
  ASSERT_EQ(sim->cycle(), 50);
  // The initial state is that of a fresh set-up of the same file.
  Params params = load_parameters(test::problem_path("problems/hydro/blast3d.toml"),
                                  {"output.dir=\"" + test::temp_output("conservation0") + "\""});
  const Simulation fresh(params, Comm::world());
  const Totals a = fresh.totals(), b = sim->totals();
  const double mass = std::fabs(b.mass - a.mass) / a.mass;
  const double energy = std::fabs(b.energy - a.energy) / a.energy;
  // Momentum starts at zero; measure its change against the mass times the largest speed.
  const double scale = a.mass * 1.0;
  double momentum = 0;
  for (int d = 0; d < 3; ++d) momentum = std::max(momentum, std::fabs(b.momentum[d] - a.momentum[d]) / scale);
  std::printf("relative change over 50 cycles: mass %.3e, momentum %.3e, energy %.3e\n", mass, momentum, energy);
  EXPECT_LE(mass, 1e-13);
  EXPECT_LE(energy, 1e-13);
  EXPECT_LE(momentum, 1e-13);
}

namespace {
// Totals now + what left through the open faces, against the totals of a fresh set-up.
std::unique_ptr<Simulation> expect_open_domain_balance(const std::string& file, const std::vector<std::string>& sets,
                                                       const char* what) {
  auto sim = test::run_problem(file, sets, std::string("open_") + what);
  std::vector<std::string> fresh_sets = sets;
  fresh_sets.push_back("output.dir=\"" + test::temp_output(std::string("open0_") + what) + "\"");
  const Simulation fresh(load_parameters(test::problem_path(file), fresh_sets), Comm::world());
  const Totals a = fresh.totals(), b = sim->totals();
  const Outflow out = sim->outflow();
  const double mass = std::fabs(b.mass + out.mass - a.mass) / a.mass;
  const double energy = std::fabs(b.energy + out.energy - a.energy) / a.energy;
  const double momentum = std::fabs(b.momentum[0] + out.momentum[0] - a.momentum[0]) / a.mass;
  std::printf("%s, %lld cycles: mass through the faces %.4f (net inflow), balance of mass %.2e, x-momentum %.2e, "
              "energy %.2e\n", what, sim->cycle(), -out.mass, mass, momentum, energy);
  EXPECT_GT(std::fabs(out.mass), 0.05 * a.mass);  // the flow did cross the faces
  EXPECT_LE(mass, 1e-13);
  EXPECT_LE(energy, 1e-13);
  EXPECT_LE(momentum, 1e-13);
  return sim;
}
}  // namespace

TEST(Conservation, GivenAShockTubeWithInflowThroughAnOutflowFace_ThenTheTotalsPlusTheCountedOutflowAreConserved) {
  // Toro's test 1: the left state moves in at 0.75 through the zero-gradient face.
  expect_open_domain_balance("problems/hydro/toro1.toml", {}, "toro1");
}

TEST(Conservation, GivenARefinedLevelOnTheOpenFace_ThenOnlyTheFinestFluxesThroughEachPieceOfFaceCount) {
  // Sod with a moving left state and a static refined region over the left face: the root's
  // fluxes under the level are superseded by the level's (sub-cycled) fluxes.
  auto sim = expect_open_domain_balance("problems/hydro/sod_amr.toml",
                             {"problem.shock_tube.left=[1.0, 0.75, 1.0]", "amr.max_level=1",
                              "amr.criteria.region.boxes=[0.0, 0.0, 0.0, 0.2, 1.0, 1.0]"},
                             "sod_amr_left_face");
  ASSERT_EQ(sim->num_levels(), 2);
  EXPECT_EQ(sim->hierarchy().level(1).box(0).lo[0], 0);  // the level does cover the left face
}
