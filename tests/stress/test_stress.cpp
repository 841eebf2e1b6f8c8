// Stress suite (label slow): near vacuum, a 10^10 pressure ratio, Noh 3D, colliding strong shocks,
// random Riemann problems from fixed seeds, and CFL numbers from 0.1 to 0.95, for every method.
// Prints a table of which runs stay positive and finite (docs/accuracy.md) and checks every row of
// it at its measured value.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "run_problem.hpp"
#include "strata/core/error.hpp"

using namespace strata;

namespace {

const char* kRecon[] = {"pcm", "plm", "ppm"};
const char* kSolver[] = {"hll", "hllc", "two_shock", "exact"};

// Runs a problem; true when it reaches its end with every cell positive and finite. The failure's
// message (the bad cell and its state) goes to *why when given.
bool survives(const std::string& file, std::vector<std::string> sets, std::string* why = nullptr) {
  try {
    test::run_problem(file, std::move(sets), "stress");
    return true;
  } catch (const RuntimeFailure& e) {
    if (why) *why = e.what();
    return false;
  }
}

std::vector<std::string> method(int r, int s) {
  return {std::string("hydro.reconstruction=\"") + kRecon[r] + "\"", std::string("hydro.riemann=\"") + kSolver[s] + "\""};
}

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::string triplet(double d, double u, double p) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g, %.17g]", d, u, p);
  return buf;
}

}  // namespace

TEST(Stress, EveryMethodOnTheHardCases) {
  const auto sod = "problems/hydro/sod.toml";
  std::ofstream table(test::problem_path("docs/figures/stress.md"));
  table << "| method | Toro 2 | p ratio 1e10 (2D blast) | Noh 3D 32³ | Toro 4 | random (of 300) | largest stable CFL |\n"
        << "| --- | --- | --- | --- | --- | --- | --- |\n";
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 4; ++s) {
      const auto m = method(r, s);
      const bool toro2 = survives("problems/hydro/toro2.toml", m);
      const bool ratio = survives("problems/hydro/blast2d.toml",
                                  with(m, {"domain.root_dims=[64, 64, 1]", "problem.blast.pressure=1e-5",
                                           "problem.blast.blast_pressure=1e5", "time.stop_time=0.002"}));
      const bool noh = survives("problems/hydro/noh3d.toml", with(m, {"domain.root_dims=[32, 32, 32]", "time.stop_time=0.6"}));
      const bool toro4 = survives("problems/hydro/toro4.toml", m);
      // Random piecewise-constant states (fixed seed): densities and pressures log-uniform over
      // six decades, velocities up to ±10 times the larger sound speed scale.
      std::mt19937_64 rng(20261214);
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      int random_ok = 0;
      for (int trial = 0; trial < 300; ++trial) {
        const double dl = std::pow(10.0, -3 + 6 * unit(rng)), dr = std::pow(10.0, -3 + 6 * unit(rng));
        const double pl = std::pow(10.0, -3 + 6 * unit(rng)), pr = std::pow(10.0, -3 + 6 * unit(rng));
        const double scale = std::sqrt(std::max(pl / dl, pr / dr));
        const double ul = scale * (20 * unit(rng) - 10), ur = scale * (20 * unit(rng) - 10);
        const double stop = 0.1 / (scale * 11.0);
        std::string why;
        const std::vector<std::string> case_sets{"problem.shock_tube.left=" + triplet(dl, ul, pl),
                                                 "problem.shock_tube.right=" + triplet(dr, ur, pr),
                                                 "domain.root_dims=[100, 1, 1]", "hydro.gamma=1.4",
                                                 "time.stop_time=" + std::to_string(stop)};
        if (survives(sod, with(m, case_sets), &why)) {
          ++random_ok;
        } else {
          // Each failure with what reproduces it: strata run problems/hydro/sod.toml --set ... (each override).
          std::string line = std::string(kRecon[r]) + "+" + kSolver[s] + " random problem " + std::to_string(trial) + ":";
          for (const auto& c : case_sets) line += " --set '" + c + "'";
          std::printf("%s\n    %s\n", line.c_str(), why.c_str());
        }
      }
      // Largest CFL at which Sod, Toro 3 and the 2D blast all stay positive and finite.
      double best = 0.0;
      for (double cfl : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95}) {
        const std::string c = "time.cfl=" + std::to_string(cfl);
        if (survives(sod, with(m, {c})) && survives("problems/hydro/toro3.toml", with(m, {c})) &&
            survives("problems/hydro/blast2d.toml", with(m, {c, "domain.root_dims=[64, 64, 1]", "time.stop_time=0.05"})))
          best = cfl;
        else
          break;
      }
      auto yes = [](bool b) { return b ? "yes" : "**no**"; };
      char row[256];
      std::snprintf(row, sizeof row, "| %s+%s | %s | %s | %s | %s | %d | %.2f |\n", kRecon[r], kSolver[s], yes(toro2),
                    yes(ratio), yes(noh), yes(toro4), random_ok, best);
      table << row;
      std::fputs(row, stdout);
      std::fflush(stdout);
      // Every row of the measured table (docs/accuracy.md) holds for every method: all four hard
      // cases survive, 300 of the 300 random problems, and the largest CFL tried, 0.95. A method
      // that loses one of them is a regression (the default, PPM + HLLC, included).
      const std::string name = std::string(kRecon[r]) + "+" + kSolver[s];
      EXPECT_TRUE(toro2) << name << ": Toro 2";
      EXPECT_TRUE(ratio) << name << ": 2D blast, p ratio 1e10";
      EXPECT_TRUE(noh) << name << ": Noh 3D 32^3";
      EXPECT_TRUE(toro4) << name << ": Toro 4";
      EXPECT_EQ(random_ok, 300) << name << ": random Riemann problems (measured 300 of 300)";
      EXPECT_GE(best, 0.95) << name << ": largest stable CFL (measured 0.95)";
    }
}
