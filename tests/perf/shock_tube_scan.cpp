// L1(density) of Sod and Toro's tests 1-5 against the exact solution at N = 100 and 200, at the
// output times of PROBLEMS.md (Sod also at ENZO's t = 0.25), with the overrides given on the
// command line added to every run: the study tool behind docs/accuracy.md's ENZO table, not a test.
//   build/tests/perf/perf_shock_tube_scan [section.key=value ...]
// prints (on stderr) one row per N, and the faces the first-order flux correction replaced in each run.
#include <cstdio>
#include <string>
#include <vector>

#include "run_problem.hpp"
#include <mpi.h>

using namespace strata;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  {
  std::vector<std::string> extra;
  for (int i = 1; i < argc; ++i) extra.emplace_back(argv[i]);
  struct Case {
    const char* label;
    const char* problem;
    double stop;  // 0: the problem file's
  };
  const Case cases[] = {{"sod(0.25)", "sod", 0.25}, {"sod(0.2)", "sod", 0.0}, {"toro1", "toro1", 0.0},
                        {"toro2", "toro2", 0.0},     {"toro3", "toro3", 0.0}, {"toro4", "toro4", 0.0},
                        {"toro5", "toro5", 0.0}};
  // The runs print their own reports on stdout; the table goes to stderr at the end.
  std::string table = "N    ";
  char buf[64];
  for (const Case& c : cases) {
    std::snprintf(buf, sizeof buf, " %11s", c.label);
    table += buf;
  }
  table += "   corrected faces\n";
  for (int n : {100, 200}) {
    std::snprintf(buf, sizeof buf, "%-5d", n);
    table += buf;
    std::string faces;
    for (const Case& c : cases) {
      const std::string file = std::string("problems/hydro/") + c.problem + ".toml";
      std::vector<std::string> sets = extra;
      sets.push_back("domain.root_dims=[" + std::to_string(n) + ", 1, 1]");
      if (c.stop > 0) sets.push_back("time.stop_time=" + std::to_string(c.stop));
      const Params base = test::load_test_parameters(file, {"output.dir=\"" + test::temp_output("scan") + "\""});
      const auto l = base.get_real_list("problem.shock_tube.left");
      const auto r = base.get_real_list("problem.shock_tube.right");
      const hydro::Prim left{l[0], l[1], 0, 0, l[2]}, right{r[0], r[1], 0, 0, r[2]};
      auto sim = test::run_problem(file, sets, "scan");
      const double e = test::shock_tube_l1_density(*sim, left, right, base.get_real("hydro.gamma"),
                                                   base.get_real("problem.shock_tube.interface"));
      std::snprintf(buf, sizeof buf, " %11.4e", e);
      table += buf;
      for (const GuardReport& g : sim->guards())
        if (g.name == "flux_correction" && g.count > 0)
          faces += std::string(" ") + c.label + ":" + std::to_string(g.count);
    }
    table += "  " + faces + "\n";
  }
  std::fflush(stdout);
  std::fprintf(stderr, "%s", table.c_str());
  }
  MPI_Finalize();
  return 0;
}
