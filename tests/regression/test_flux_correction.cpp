// The first-order flux correction of the sweep (docs/accuracy.md, stress suite) acts only where the
// high-order update would leave a cell non-positive: never on the smooth problems (sound waves,
// isentropic vortex) nor on Sod and Toro's tests 1-5 with any method. The count of corrected faces
// is the run's own, read back from the checkpoint state it writes (fallback_faces); a case known
// to need the correction shows the count is alive.
#include <gtest/gtest.h>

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
  // 1e6 in density and pressure, colliding at 20: PPM + two-shock corrects 15 faces by t = 0.005.
  const double faces = corrected_faces("problems/hydro/sod.toml",
                                       {"problem.shock_tube.left=[0.001, -20.0, 0.001]",
                                        "problem.shock_tube.right=[1000.0, 20.0, 1000.0]", "domain.root_dims=[100, 1, 1]",
                                        "time.stop_time=0.005", "hydro.riemann=\"two_shock\""});
  std::printf("collision, ppm+two_shock: %.0f faces corrected\n", faces);
  EXPECT_GT(faces, 0.0);
}

TEST(FluxCorrection, GivenSodAndToro1To5_WhenRunWithEveryMethod_ThenTheCorrectionNeverActs) {
  int runs = 0;
  for (const char* problem : {"sod", "toro1", "toro2", "toro3", "toro4", "toro5"})
    for (auto sets : every_method()) {
      sets.push_back("domain.root_dims=[200, 1, 1]");
      EXPECT_EQ(corrected_faces(std::string("problems/hydro/") + problem + ".toml", sets), 0.0)
          << problem << " " << describe(sets);
      ++runs;
    }
  std::printf("%d shock-tube runs, no face corrected\n", runs);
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
