// Every reconstruction x Riemann solver on Sod and Toro's tests 1-5 (Toro 2009, table 4.1) at
// N = 200: positive, finite, and L1(density) against the exact solution at or below the
// threshold recorded from measured values in shock_tube_l1.csv (also in docs/accuracy.md). With
// STRATA_RECORD_THRESHOLDS set it rewrites the file instead, and ctest reports the test not run.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

#include "not_run.hpp"
#include "run_problem.hpp"
#include "strata/core/error.hpp"

using namespace strata;

namespace {

struct Method {
  std::string name;  // e.g. "plm-mc-char+hllc"
  std::vector<std::string> sets;
};

std::vector<Method> all_methods() {
  std::vector<Method> m;
  std::vector<std::pair<std::string, std::vector<std::string>>> recon = {{"pcm", {"hydro.reconstruction=\"pcm\""}},
                                                                         {"ppm", {"hydro.reconstruction=\"ppm\""}}};
  for (const char* lim : {"minmod", "van_leer", "mc"})
    for (bool ch : {false, true})
      recon.push_back({std::string("plm-") + lim + (ch ? "-char" : "-prim"),
                       {"hydro.reconstruction=\"plm\"", std::string("hydro.limiter=\"") + lim + "\"",
                        std::string("hydro.characteristic=") + (ch ? "true" : "false")}});
  for (const auto& [rname, rsets] : recon)
    for (const char* solver : {"hll", "hllc", "exact", "two_shock"}) {
      Method x{rname + "+" + solver, rsets};
      x.sets.push_back(std::string("hydro.riemann=\"") + solver + "\"");
      m.push_back(x);
    }
  return m;
}

const char* kProblems[] = {"sod", "toro1", "toro2", "toro3", "toro4", "toro5"};

std::map<std::string, double> read_thresholds() {
  std::map<std::string, double> t;
  std::ifstream f(test::problem_path("tests/regression/shock_tube_l1.csv"));
  std::string line;
  std::getline(f, line);  // header: problem,method,measured,threshold
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string problem, method, measured, threshold;
    std::getline(ss, problem, ',');
    std::getline(ss, method, ',');
    std::getline(ss, measured, ',');
    std::getline(ss, threshold, ',');
    if (!threshold.empty()) t[problem + "/" + method] = std::stod(threshold);
  }
  return t;
}

hydro::Prim state_of(const std::vector<double>& s) { return {s[0], s[1], 0.0, 0.0, s[2]}; }

}  // namespace

TEST(ShockTubes, GivenEveryMethod_WhenRunOnSodAndToro1To5AtN200_ThenPositiveAndWithinTheRecordedL1) {
  const auto thresholds = read_thresholds();
  const bool record = std::getenv("STRATA_RECORD_THRESHOLDS") != nullptr;
  std::ofstream out;
  if (record) {
    out.open(test::problem_path("tests/regression/shock_tube_l1.csv"));
    out << "problem,method,measured,threshold\n";
  }
  for (const char* problem : kProblems) {
    const std::string file = std::string("problems/hydro/") + problem + ".toml";
    const Params base = load_parameters(test::problem_path(file), {"output.dir=\"" + test::temp_output("st") + "\""});
    const auto left = base.get_real_list("problem.shock_tube.left");
    const auto right = base.get_real_list("problem.shock_tube.right");
    const double x0 = base.get_real("problem.shock_tube.interface");
    const double gamma = base.get_real("hydro.gamma");
    for (const Method& m : all_methods()) {
      std::vector<std::string> sets = m.sets;
      sets.push_back("domain.root_dims=[200, 1, 1]");
      double l1 = NAN;
      try {
        auto sim = test::run_problem(file, sets, "st");
        l1 = test::shock_tube_l1_density(*sim, state_of(left), state_of(right), gamma, x0);
      } catch (const RuntimeFailure& e) {
        ADD_FAILURE() << problem << " " << m.name << ": " << e.what();
        continue;
      }
      const std::string key = std::string(problem) + "/" + m.name;
      if (record) {
        // 2% above the measured value: the runs are deterministic, the margin only absorbs
        // changes of compiler or platform.
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.3e", l1 * 1.02);
        out << problem << "," << m.name << "," << l1 << "," << buf << "\n";
        continue;
      }
      auto it = thresholds.find(key);
      ASSERT_NE(it, thresholds.end()) << "no threshold recorded for " << key << " (measured " << l1 << ")";
      EXPECT_LE(l1, it->second) << key;
    }
  }
  // Recording checks nothing: the program then reports "not run", and the next run checks.
  if (record) test::note_not_run("thresholds recorded in shock_tube_l1.csv (STRATA_RECORD_THRESHOLDS), not checked");
}

// ENZO's PPM (HydroMethod 0, its two-shock solver) on the same six tubes at N = 100, at the output
// times of PROBLEMS.md (Sod at ENZO's t = 0.25). ENZO's Sod figure is 2.8e-3 (docs/accuracy.md);
// for Toro 2, 4 and 5 ENZO's L1 is known through issue 20's ratios Strata/ENZO = 1.10, 1.12, 1.19
// of Strata's figures at the time (4.6847e-3, 0.32968, 2.9262e-2, with CW84's flattening ω2 = 10,
// the default until the softer ramp ω2 = 2); the bound used is the low end of the ratio's
// rounding, S/(r + 0.005). For Toro 1 and 3 ENZO is only known to lie above Strata's 3.2992e-3 and
// 9.1790e-2 of that time.
namespace {
struct EnzoTube {
  const char* problem;
  double stop;        // 0: the problem file's
  double enzo_bound;  // L1 known to be at or below ENZO's; 0: not known
};
const EnzoTube kEnzoTubes[] = {{"sod", 0.25, 2.8e-3},          {"toro1", 0.0, 3.2992e-3},
                               {"toro2", 0.0, 4.6847e-3 / 1.105}, {"toro3", 0.0, 9.1790e-2},
                               {"toro4", 0.0, 0.32968 / 1.125},  {"toro5", 0.0, 2.9262e-2 / 1.195}};

double tube_l1_n100(const EnzoTube& t, const std::vector<std::string>& extra) {
  const std::string file = std::string("problems/hydro/") + t.problem + ".toml";
  const Params base = load_parameters(test::problem_path(file), {"output.dir=\"" + test::temp_output("enzo") + "\""});
  std::vector<std::string> sets = extra;
  sets.push_back("hydro.riemann=\"two_shock\"");
  sets.push_back("domain.root_dims=[100, 1, 1]");
  if (t.stop > 0) sets.push_back("time.stop_time=" + std::to_string(t.stop));
  auto sim = test::run_problem(file, sets, "enzo");
  return test::shock_tube_l1_density(*sim, state_of(base.get_real_list("problem.shock_tube.left")),
                                     state_of(base.get_real_list("problem.shock_tube.right")),
                                     base.get_real("hydro.gamma"), base.get_real("problem.shock_tube.interface"));
}

// Each tube against its measured value × `margin` and, where `below_enzo`, also against ENZO's
// bound with no margin.
void check_against_enzo(const std::vector<std::string>& extra, const double (&measured)[6], const bool (&below_enzo)[6],
                        double margin) {
  const std::string label = extra.empty() ? "" : " (" + extra[0] + ")";
  for (int i = 0; i < 6; ++i) {
    const EnzoTube& t = kEnzoTubes[i];
    const double e = tube_l1_n100(t, extra);
    std::printf("%s N=100 PPM+two-shock%s: L1(density) %.4e (measured %.4e, limit %.4e; ENZO %s%.4e, ratio %.3f)\n",
                t.problem, label.c_str(), e, measured[i], measured[i] * margin,
                i == 1 || i == 3 ? "above " : "", t.enzo_bound, e / t.enzo_bound);
    EXPECT_LE(e, measured[i] * margin) << t.problem;
    if (below_enzo[i]) {
      EXPECT_LE(e, t.enzo_bound) << t.problem << " against ENZO";
    }
  }
}
}  // namespace

TEST(ShockTubes, GivenPpmTwoShockAtN100_ThenEachTubeIsAtItsMeasuredL1AndAtOrBelowEnzo) {
  // The default (flattening's ramp ω2 = 2, the two-shock solver's HLLC flux where its curves have
  // no root): measured + 3%; at or below ENZO on all six (Toro 2 3.81e-3 against 4.24e-3; before
  // the near-vacuum HLLC flux 4.6720e-3; docs/accuracy.md).
  const double measured[6] = {2.0011e-3, 2.7903e-3, 3.8055e-3, 7.9892e-2, 0.26882, 2.2158e-2};
  const bool below[6] = {true, true, true, true, true, true};
  check_against_enzo({}, measured, below, 1.03);
}

TEST(ShockTubes, GivenCw84sFullFlatteningAtN100_ThenEachTubeIsAtItsMeasuredL1AndSodToro2AtOrBelowEnzo) {
  // hydro.ppm_flattening_omega2 = 10 (CW84's value, the setting of sedov3d.toml): every captured
  // shock flattened to first order, above ENZO on Toro 4 and 5 (the previous default). Toro 1 and
  // 3 equal the figures ENZO is only known to lie above, so they are not checked against it.
  const double measured[6] = {2.1974e-3, 3.2992e-3, 3.8055e-3, 9.1790e-2, 0.32968, 2.9262e-2};
  const bool below[6] = {true, false, true, false, false, false};
  check_against_enzo({"hydro.ppm_flattening_omega2=10"}, measured, below, 1.02);
}

TEST(ShockTubes, GivenEnzosSetUpWithoutFlatteningAtN100_ThenEveryTubeIsAtOrBelowEnzo) {
  // ENZO runs these tests with PPMFlatteningParameter = 0 (its default). Toro 2, whose two
  // rarefactions no flattening touches, is 3.8055e-3 as with the default (4.7917e-3 before the
  // two-shock solver's near-vacuum HLLC flux).
  const double measured[6] = {2.0721e-3, 2.8238e-3, 3.8055e-3, 7.2150e-2, 0.23652, 2.3390e-2};
  const bool below[6] = {true, true, true, true, true, true};
  check_against_enzo({"hydro.ppm_flattening=false"}, measured, below, 1.02);
}
