// Conservation to round-off on a periodic domain: total mass, momentum and energy of the 3D
// blast over 50 cycles, for each solver combination the run can select.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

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

namespace {
// Cold gas falling onto two particles in a periodic box (two_body.toml made periodic, with gas): the
// first-order flux correction acts at patch edges from the first cycles on.
std::vector<std::string> cold_gas_on_particles(int patch) {
  return {"domain.boundary.x=[\"periodic\", \"periodic\"]", "domain.boundary.y=[\"periodic\", \"periodic\"]",
          "domain.boundary.z=[\"periodic\", \"periodic\"]", "gravity.boundary=\"periodic\"", "hydro.enabled=true",
          "gravity.gas=true", "problem.two_body.gas_density=0.05", "problem.two_body.gas_pressure=0.001",
          "problem.two_body.mass_ratio=0.5", "time.max_cycles=40", "mesh.max_patch_size=" + std::to_string(patch)};
}

long long guard_count(const Simulation& sim, const std::string& name) {
  for (const GuardReport& g : sim.guards())
    if (g.name == name) return g.count;
  ADD_FAILURE() << "no guard named " << name;
  return -1;
}

// Every field of every root cell (this rank's patches: the test runs on one), in root index order.
std::vector<double> root_cells(const Simulation& sim) {
  const Level& level = sim.hierarchy().level(0);
  const Box domain = level.domain();
  const int nf = sim.hierarchy().num_fields();
  std::vector<double> out(static_cast<std::size_t>(domain.cells() * nf), NAN);
  for (int p : level.local_patches()) {
    const FieldSet& u = level.data(p);
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      const Index at = (i - domain.lo[0]) + domain.length(0) * ((j - domain.lo[1]) + domain.length(1) * (k - domain.lo[2]));
      for (int f = 0; f < nf; ++f) out[static_cast<std::size_t>(at * nf + f)] = u(f, i, j, k);
    });
  }
  return out;
}

double relative_mass_change(const std::string& file, const std::vector<std::string>& sets, const Simulation& sim) {
  std::vector<std::string> fresh_sets = sets;
  fresh_sets.push_back("output.dir=\"" + test::temp_output("mass0") + "\"");
  const Simulation fresh(load_parameters(test::problem_path(file), fresh_sets), Comm::world());
  const double a = fresh.totals().mass;
  return std::fabs(sim.totals().mass - a) / a;
}
}  // namespace

// The flux correction decides per face from the cells on both sides, so the two patches that share a
// face take the same flux. Before, each patch decided from its own interior cells: this run lost
// 5.4e-6 of its mass (patches of 16) and 4.0e-6 with a refined level. Measured now: 0 (limit 1e-13,
// the round-off of the totals).
TEST(Conservation, GivenColdGasOnParticlesInAPeriodicBox_WhenTheFluxCorrectionActsAtPatchEdges_ThenMassIsConserved) {
  const std::string file = "problems/gravity/two_body.toml";
  std::vector<double> reference;
  for (int patch : {16, 8, 4}) {
    const auto sets = cold_gas_on_particles(patch);
    auto sim = test::run_problem(file, sets, "cold_gas_" + std::to_string(patch));
    const long long faces = guard_count(*sim, "flux_correction");
    const double mass = relative_mass_change(file, sets, *sim);
    std::printf("patches of %d: flux correction on %lld faces, mass change %.3e\n", patch, faces, mass);
    EXPECT_GT(faces, 0) << "the correction must act for this test to mean anything";
    EXPECT_LE(mass, 1e-13);
    // The decision is the same whatever the tiling: every cell holds the same bits.
    const std::vector<double> cells = root_cells(*sim);
    if (patch == 16) {
      reference = cells;
      continue;
    }
    ASSERT_EQ(cells.size(), reference.size());
    std::size_t differ = 0;
    for (std::size_t n = 0; n < cells.size(); ++n) differ += cells[n] != reference[n] ? 1 : 0;
    EXPECT_EQ(differ, 0u) << "patches of " << patch << " against 16";
  }
}

TEST(Conservation, GivenColdGasOnParticlesWithARefinedLevel_WhenTheFluxCorrectionActs_ThenCompositeMassIsConserved) {
  const std::string file = "problems/gravity/two_body.toml";
  auto sets = cold_gas_on_particles(8);
  sets.push_back("amr.max_level=1");
  sets.push_back("amr.criteria.region.boxes=[0.25, 0.25, 0.25, 0.75, 0.75, 0.75]");
  auto sim = test::run_problem(file, sets, "cold_gas_amr");
  ASSERT_EQ(sim->num_levels(), 2);
  const long long faces = guard_count(*sim, "flux_correction");
  const double mass = relative_mass_change(file, sets, *sim);
  std::printf("with a refined level: flux correction on %lld faces, %lld dropped reflux corrections, mass change %.3e\n", faces,
              guard_count(*sim, "reflux_reverts"), mass);
  EXPECT_GT(faces, 0);
  EXPECT_EQ(guard_count(*sim, "reflux_reverts"), 0);
  EXPECT_LE(mass, 1e-13);
}

// box32 shortened (16^3 root from z = 10 to 8, two refined levels from the start, as
// mpi.cosmology_restart): gas, dark matter, gravity on every level, dual energy. Before the per-face
// decision the composite gas mass drifted (4.4e-11 over box32 to z = 0); measured now 0 (limit 1e-13).
TEST(Conservation, GivenAShortenedCosmologicalAmrBox_ThenTheCompositeGasMassIsConservedToRoundOff) {
  const std::string file = "problems/cosmology/box32.toml";
  const std::vector<std::string> sets = {
      "domain.root_dims=[16, 16, 16]", "mesh.max_patch_size=8", "cosmology.initial_redshift=10.0",
      "amr.criteria.overdensity.gas=[2.0, 0.4]", "amr.criteria.overdensity.particles=[2.0, 0.4]",
      "time.stop_redshift=8.0", "output.redshifts=[]"};
  auto sim = test::run_problem(file, sets, "box32_mass");
  ASSERT_EQ(sim->num_levels(), 3);
  const double mass = relative_mass_change(file, sets, *sim);
  std::printf("box32 (16^3, z = 10 -> 8): %lld cycles, flux correction on %lld faces, mass change %.3e\n", sim->cycle(),
              guard_count(*sim, "flux_correction"), mass);
  EXPECT_LE(mass, 1e-13);
  EXPECT_EQ(guard_count(*sim, "floors"), 0);
  EXPECT_EQ(guard_count(*sim, "reflux_reverts"), 0);
}

// A blast of pressure ratio 1e8 in a periodic box with two levels, without dual energy: in its
// first cycles the coarse cells beside the fine level receive the shock through their coarse
// fluxes while the fine fluxes say it has not arrived, and the split sweeps move gas on through
// their other faces, so the full reflux would leave them with negative pressure. Each takes the
// admissible part of its correction and the fine cells behind its faces the rest. Before, the
// corrections were dropped: 27 refused in 13 cycles, +2.2e-5 of the mass, +8.2e-5 of the energy.
// Flags grown by 1 cell (the file's 2 since the 1-cell nesting zone of issue 18 keep the
// coarse-fine boundary far enough ahead of the shock that no cell needs the limit: 0 limited).
// Measured: 17 cells limited, none dropped, mass and energy change 0 (limits 1e-13). (With the
// 3-cell nesting zone and the file's buffer: 31 limited.)
TEST(Conservation, GivenAnExtremeBlastAcrossTheCoarseFineBoundary_WhenRefluxingWouldLeaveNegativePressure_ThenNothingIsLost) {
  const std::string file = "problems/hydro/blast3d_amr.toml";
  const std::vector<std::string> sets = {"domain.root_dims=[16, 16, 16]", "problem.blast.blast_pressure=1e4",
                                         "problem.blast.pressure=1e-4", "hydro.dual_energy=false",
                                         "amr.flag_buffer=1", "time.stop_time=0.006"};
  auto sim = test::run_problem(file, sets, "blast_reflux_limited");
  ASSERT_EQ(sim->num_levels(), 3);
  const long long limited = guard_count(*sim, "reflux_moves");
  const double mass = relative_mass_change(file, sets, *sim);
  std::vector<std::string> fresh_sets = sets;
  fresh_sets.push_back("output.dir=\"" + test::temp_output("blast_reflux0") + "\"");
  const Simulation fresh(load_parameters(test::problem_path(file), fresh_sets), Comm::world());
  const double energy = std::fabs(sim->totals().energy - fresh.totals().energy) / fresh.totals().energy;
  std::printf("extreme blast, %lld cycles: %lld coarse cells took part of their correction, %lld corrections dropped, "
              "mass change %.3e, energy change %.3e\n", sim->cycle(), limited, guard_count(*sim, "reflux_reverts"), mass,
              energy);
  EXPECT_GT(limited, 0) << "the limiter must act for this test to mean anything";
  EXPECT_EQ(guard_count(*sim, "reflux_reverts"), 0);
  EXPECT_LE(mass, 1e-13);
  EXPECT_LE(energy, 1e-13);
}

// Slow label: the whole runs of the two cosmological AMR files that fit a test, z = 50 -> 0 (gas,
// dark matter, gravity on every level, dual energy), on one rank. Measured (2 ranks, the command
// line's `conservation:` line) and here (1 rank): 0 for both (before the per-face flux correction:
// amr_cosmology 2.0e-6, box32 3.5e-10). box64 (47 min) is measured the same way in
// docs/cosmology-runs.md.
TEST(Conservation, SlowGivenTheWholeCosmologicalAmrRuns_ThenTheCompositeGasMassIsConservedToRoundOff) {
  // The levels at z = 0 (measured: amr_cosmology 6, box32 3, its max_level + 1).
  const std::vector<std::pair<std::string, int>> runs = {{"problems/cosmology/amr_cosmology.toml", 6},
                                                         {"problems/cosmology/box32.toml", 3}};
  for (const auto& [file, levels] : runs) {
    const std::vector<std::string> sets = {"output.redshifts=[]"};
    auto sim = test::run_problem(file, sets, "whole_mass");
    const double mass = relative_mass_change(file, sets, *sim);
    std::printf("%s to z = 0: %lld cycles, %d levels, flux correction on %lld faces, %lld coarse cells limited by the "
                "reflux guard, %lld dropped corrections, mass change %.3e\n", file.c_str(), sim->cycle(),
                sim->num_levels(), guard_count(*sim, "flux_correction"), guard_count(*sim, "reflux_moves"),
                guard_count(*sim, "reflux_reverts"), mass);
    EXPECT_EQ(sim->num_levels(), levels);
    EXPECT_LE(mass, 1e-13);
    EXPECT_EQ(guard_count(*sim, "reflux_reverts"), 0);
    EXPECT_EQ(guard_count(*sim, "floors"), 0);
  }
}
