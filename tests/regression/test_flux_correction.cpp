// The first-order flux correction of the sweep (docs/accuracy.md, stress suite) acts only where the
// high-order update would leave a cell non-positive: never on the smooth problems (sound waves,
// isentropic vortex) nor on Sod and Toro's tests 1-5 with any method. (Toro 2 with the exact and
// two-shock solvers had 2 to 4 faces replaced at the start while the weights of the per-face test
// ignored each cell's own velocity; with the weights held within the bounds that keep a cell's
// no-flux half states admissible, none.) The count of corrected faces is the run's own, read back
// from the checkpoint state it writes (fallback_faces); a case known to need the correction shows
// the count is alive.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "run_problem.hpp"
#include "strata/core/error.hpp"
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
  // 1e6 in density and pressure, colliding at 20: PPM + two-shock corrects 11 faces by t = 0.005
  // (55 before the weights were bounded).
  const double faces = corrected_faces("problems/hydro/sod.toml",
                                       {"problem.shock_tube.left=[0.001, -20.0, 0.001]",
                                        "problem.shock_tube.right=[1000.0, 20.0, 1000.0]", "domain.root_dims=[100, 1, 1]",
                                        "time.stop_time=0.005", "hydro.riemann=\"two_shock\""});
  std::printf("collision, ppm+two_shock: %.0f faces corrected\n", faces);
  EXPECT_GT(faces, 0.0);
}

TEST(FluxCorrection, GivenSodAndToro1To5_WhenRunWithEveryMethod_ThenTheCorrectionNeverActs) {
  int runs = 0;
  double most = 0.0;
  for (const char* problem : {"sod", "toro1", "toro2", "toro3", "toro4", "toro5"})
    for (auto sets : every_method()) {
      sets.push_back("domain.root_dims=[200, 1, 1]");
      const double faces = corrected_faces(std::string("problems/hydro/") + problem + ".toml", sets);
      ++runs;
      EXPECT_EQ(faces, 0.0) << problem << " " << describe(sets);
      most = std::max(most, faces);
    }
  std::printf("%d shock-tube runs; the correction replaced at most %.0f faces in any\n", runs, most);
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

TEST(FluxCorrection, GivenTheRandomRiemannProblemsThatOnceFailed_ThenEveryHighOrderMethodStaysPositive) {
  // Five of the stress suite's 300 random problems (slow.stress_hydro, by index) that left a cell
  // with a negative pressure when the weights of the per-face correction ignored the cell's own
  // velocity: a cell moving at λ|v| = 0.58-0.77 got half its update for the face it moves away from, that
  // face's part could not be made admissible (neither HLL nor a closed face: the closed face's
  // part empties the cell), the face was closed and the cell lost through its other face what
  // nothing replaced. PLM passed 298-299 and PPM 296-298 of the 300 then; every one now.
  struct Case {
    int index;
    const char* left;
    const char* right;
    const char* stop;
  };
  const Case cases[] = {
      {18, "[158.18478282110587, -1.8397240917646274, 33.486524457115529]",
       "[8.037658893818314, -2.9521487294129463, 0.0036162994989647787]", "0.019759"},
      {77, "[203.87152384809585, -45.627382373840703, 0.01536387997506721]",
       "[0.0082219274315636203, 42.117889647101869, 0.18026823313304413]", "0.001941"},
      {271, "[52.541782788594688, 14.915648109854796, 0.0050485314151149938]",
       "[25.673542284535259, -3.7062468048114532, 70.965122074752074]", "0.005468"},
      {287, "[0.0025642392186937149, 711.90031343277451, 52.26994495927169]",
       "[0.016949560146257387, -1347.4359593268643, 0.081298572301680819]", "0.000064"},
      {296, "[771.04148205941635, -4.7820281301077507, 38.228151664283203]",
       "[0.041918134890952564, 0.46516151652204624, 0.014504704771764033]", "0.015454"}};
  for (const Case& c : cases)
    for (const char* recon : {"plm", "ppm"})
      for (const char* solver : {"hll", "hllc", "exact", "two_shock"}) {
        const std::vector<std::string> sets = {std::string("hydro.reconstruction=\"") + recon + "\"",
                                               std::string("hydro.riemann=\"") + solver + "\"",
                                               std::string("problem.shock_tube.left=") + c.left,
                                               std::string("problem.shock_tube.right=") + c.right,
                                               "domain.root_dims=[100, 1, 1]", "hydro.gamma=1.4",
                                               std::string("time.stop_time=") + c.stop};
        bool survived = true;
        std::string why;
        try {
          test::run_problem("problems/hydro/sod.toml", sets, "fofc_random");
        } catch (const RuntimeFailure& e) {
          survived = false;
          why = e.what();
        }
        EXPECT_TRUE(survived) << "random problem " << c.index << " " << describe(sets) << ": " << why;
      }
}
