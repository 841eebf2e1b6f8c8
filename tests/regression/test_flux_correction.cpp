// The first-order flux correction of the sweep (docs/accuracy.md, stress suite) acts only where the
// high-order update would leave a cell non-positive: never on the smooth problems (sound waves,
// isentropic vortex) nor on Sod and Toro's tests 1, 3, 4 and 5 with any method, nor on test 2 with
// HLL or HLLC (the default). On test 2 (two rarefactions leaving near vacuum at the centre) with the
// exact and two-shock solvers it replaces 2 to 4 faces at the start: its test is decided per face
// (both sides of a face hold the same data), so it is sufficient but not necessary, and the
// solvers' vacuum-side fluxes there fail it. The count of corrected faces
// is the run's own, read back from the checkpoint state it writes (fallback_faces); a case known
// to need the correction shows the count is alive.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "run_problem.hpp"
#include "strata/io/snapshot.hpp"

using namespace strata;

namespace {

// Faces whose flux the run replaced by first-order HLL fluxes, as its checkpoint records them.
double corrected_faces(Simulation& sim) {
  sim.write_checkpoint();
  const io::SnapshotData data = io::read_snapshot(sim.last_checkpoint());
  return data.info.checkpoint_state.at("fallback_faces");
}

double corrected_faces(const std::string& file, const std::vector<std::string>& sets) {
  auto sim = test::run_problem(file, sets, "fofc");
  return corrected_faces(*sim);
}

// The 32 methods of regression.shock_tubes: PCM, PPM and PLM with each limiter, characteristic or
// primitive, times the four Riemann solvers.
std::vector<std::vector<std::string>> every_method() {
  std::vector<std::vector<std::string>> recon = {{"hydro.reconstruction=\"pcm\""}, {"hydro.reconstruction=\"ppm\""}};
  for (const char* limiter : {"minmod", "van_leer", "mc"})
    for (const char* characteristic : {"false", "true"})
      recon.push_back({"hydro.reconstruction=\"plm\"", std::string("hydro.limiter=\"") + limiter + "\"",
                       std::string("hydro.characteristic=") + characteristic});
  std::vector<std::vector<std::string>> m;
  for (const auto& r : recon)
    for (const char* solver : {"hll", "hllc", "exact", "two_shock"}) {
      m.push_back(r);
      m.back().push_back(std::string("hydro.riemann=\"") + solver + "\"");
    }
  return m;
}

std::string describe(const std::vector<std::string>& sets) {
  std::string s;
  for (const auto& x : sets) s += x + " ";
  return s;
}

}  // namespace

TEST(FluxCorrection, GivenACollisionOfAThinAndADenseFlow_ThenTheCorrectionActsAndIsCounted) {
  // 1e6 in density and pressure, colliding at 20: PPM + two-shock corrects 55 faces by t = 0.005.
  const double faces = corrected_faces("problems/hydro/sod.toml",
                                       {"problem.shock_tube.left=[0.001, -20.0, 0.001]",
                                        "problem.shock_tube.right=[1000.0, 20.0, 1000.0]", "domain.root_dims=[100, 1, 1]",
                                        "time.stop_time=0.005", "hydro.riemann=\"two_shock\""});
  std::printf("collision, ppm+two_shock: %.0f faces corrected\n", faces);
  EXPECT_GT(faces, 0.0);
}

TEST(FluxCorrection, GivenSodAndToro1To5_WhenRunWithEveryMethod_ThenTheCorrectionActsOnlyNearToro2sVacuum) {
  int runs = 0, acted = 0;
  double most = 0.0;
  for (const char* problem : {"sod", "toro1", "toro2", "toro3", "toro4", "toro5"})
    for (auto sets : every_method()) {
      const std::string solver = sets.back();
      const bool near_vacuum = std::string(problem) == "toro2" &&
                               (solver == "hydro.riemann=\"exact\"" || solver == "hydro.riemann=\"two_shock\"");
      sets.push_back("domain.root_dims=[200, 1, 1]");
      const double faces = corrected_faces(std::string("problems/hydro/") + problem + ".toml", sets);
      ++runs;
      if (!near_vacuum) {
        EXPECT_EQ(faces, 0.0) << problem << " " << describe(sets);
        continue;
      }
      // Measured: 2 to 4 faces (PCM 4, PPM 2, PLM 2-3), at the first steps; a count is exact, so the
      // limit is the largest measured one.
      EXPECT_LE(faces, 4.0) << problem << " " << describe(sets);
      acted += faces > 0.0 ? 1 : 0;
      most = std::max(most, faces);
    }
  std::printf("%d shock-tube runs; the correction acted in %d (Toro 2, exact and two-shock), on at most %.0f faces\n", runs,
              acted, most);
}

TEST(FluxCorrection, GivenTheSmoothProblems_ThenTheCorrectionNeverActs) {
  const std::vector<std::pair<std::string, std::string>> smooth = {
      {"problems/hydro/linear_wave1d.toml", "domain.root_dims=[64, 1, 1]"},
      {"problems/hydro/linear_wave2d.toml", "domain.root_dims=[64, 32, 1]"},
      {"problems/hydro/linear_wave3d.toml", "domain.root_dims=[32, 16, 16]"},
      {"problems/hydro/vortex2d.toml", "domain.root_dims=[64, 64, 1]"}};
  for (const auto& [file, dims] : smooth)
    for (const char* recon : {"plm", "ppm"}) {
      const std::vector<std::string> sets = {dims, std::string("hydro.reconstruction=\"") + recon + "\"",
                                             "mesh.blocking_factor=1"};
      EXPECT_EQ(corrected_faces(file, sets), 0.0) << file << " " << recon;
    }
}
