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
