// Noh (1987) implosion against its exact solution: the post-shock plateau at 16 (2D) and 64 (3D)
// away from the centre and walls (wall heating) and the shock, and its worst single cell, both at
// their measured values (+3%); mirror symmetry to round-off.
#include <gtest/gtest.h>

#include <cmath>

#include "run_problem.hpp"
#include "strata/problems/analytic.hpp"

using namespace strata;

namespace {

struct Shell {
  double mean = 0, worst = 0;  // mean density and largest |ρ/ρ_exact − 1| in the shell
};

// Density over the cells with 0.4 R_s < r < 0.85 R_s (centre at the origin), leaving out the cells
// within 0.15 R_s of the reflecting walls through the centre, where the split scheme's wall heating
// spreads along the axes.
Shell post_shock(const Simulation& sim, int dimension) {
  analytic::NohSolution exact;
  exact.dimension = dimension;
  const double rs = exact.shock_radius(sim.time()), target = exact.post_shock_density();
  const Level& level = sim.root();
  double sum = 0, count = 0, worst = 0;
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      double r2 = 0;
      const Index idx[3] = {i, j, k};
      bool near_wall = false;
      for (int d = 0; d < dimension; ++d) {
        const double x = level.centre(d, idx[d]);
        r2 += x * x;
        near_wall |= std::fabs(x) < 0.15 * rs;
      }
      const double r = std::sqrt(r2);
      if (r < 0.4 * rs || r > 0.85 * rs || near_wall) return;
      const double rho = level.data(p)(hydro::kDensity, i, j, k);
      sum += rho;
      count += 1;
      worst = std::max(worst, std::fabs(rho / target - 1.0));
    });
  const Comm comm = Comm::world();
  return {comm.sum(sum) / comm.sum(count), comm.max(worst)};
}

// Largest relative difference between each cell and its mirror image in every active dimension.
double mirror_asymmetry(const Simulation& sim) {
  const Level& level = sim.root();
  EXPECT_EQ(level.num_patches(), 1) << "the check reads one patch";
  const FieldSet& u = level.data(0);
  const Box& b = level.box(0);
  double worst = 0;
  for (int d = 0; d < 3; ++d) {
    if (!sim.geometry().active(d)) continue;
    for_each_cell(b, [&](Index i, Index j, Index k) {
      IntVect m{i, j, k};
      m[d] = b.lo[d] + b.hi[d] - m[d];
      for (int f = 0; f < u.num_fields(); ++f) {
        const double sign = f == hydro::momentum(d) ? -1.0 : 1.0;
        const double a = u(f, i, j, k), c = sign * u(f, m[0], m[1], m[2]);
        worst = std::max(worst, std::fabs(a - c) / std::max(std::fabs(a) + std::fabs(c), 1e-300));
      }
    });
  }
  return worst;
}

}  // namespace

// The measured plateau deficit and worst single cell (docs/accuracy.md); each is a limit with
// kMargin on top: the runs are deterministic (-ffp-contract=off), the margin absorbs changes of
// compiler or platform.
constexpr double kMargin = 0.03;

void check_plateau(const Shell& s, double exact, double deficit, double worst) {
  const double got = 1.0 - s.mean / exact;
  std::printf("  plateau deficit %.4f%% (measured %.4f%%, limit %.4f%%), worst cell %.4f%% (measured %.4f%%, limit %.4f%%)\n",
              100 * got, 100 * deficit, 100 * deficit * (1 + kMargin), 100 * s.worst, 100 * worst,
              100 * worst * (1 + kMargin));
  EXPECT_LE(std::fabs(got), deficit * (1 + kMargin));
  EXPECT_LE(s.worst, worst * (1 + kMargin));
}

TEST(Noh, Given2DQuadrant_WhenRunToT06_ThenThePostShockPlateauAndItsWorstCellAreAtTheMeasuredValues) {
  auto sim = test::run_problem("problems/hydro/noh2d.toml", {}, "noh2d");
  const Shell s = post_shock(*sim, 2);
  std::printf("Noh 2D 128^2 t=0.6: post-shock mean density %.4f (exact 16), worst cell %.3f%%\n", s.mean,
              100 * s.worst);
  // measured 15.8193 (deficit 1.1291%) and 4.0837% with the flattening's default ramp ω2 = 2; with
  // CW84's ω2 = 10, 15.6808 and 5.5688%
  check_plateau(s, 16.0, 0.011291, 0.040837);
}

TEST(Noh, Given3DOctant_WhenRunToT2_ThenThePostShockPlateauAndItsWorstCellAreAtTheMeasuredValues) {
  auto sim = test::run_problem("problems/hydro/noh3d.toml", {}, "noh3d");
  const Shell s = post_shock(*sim, 3);
  std::printf("Noh 3D 64^3 t=2: post-shock mean density %.4f (exact 64), worst cell %.3f%%\n", s.mean, 100 * s.worst);
  // measured 63.3765 and 9.5985% with ENZO's set-up (no PPM flattening, noh3d.toml); with CW84's
  // flattening 62.4326 and 7.1315% (6.8887% before the flux correction was decided per face)
  check_plateau(s, 64.0, 1.0 - 63.3765 / 64.0, 0.095985);
}

TEST(Noh, GivenAFullBoxCentredOnTheOrigin_ThenMirrorSymmetryHoldsToRoundOff) {
  for (const char* file : {"problems/hydro/noh2d.toml", "problems/hydro/noh3d.toml"}) {
    const bool three = std::string(file).find("3d") != std::string::npos;
    std::vector<std::string> sets = {"domain.lo=[-1.0, -1.0, " + std::string(three ? "-1.0" : "0.0") + "]",
                                     "domain.boundary.x=[\"inflow\", \"inflow\"]",
                                     "domain.boundary.y=[\"inflow\", \"inflow\"]", "time.stop_time=0.3",
                                     "mesh.max_patch_size=64"};
    if (three) {
      sets.push_back("domain.boundary.z=[\"inflow\", \"inflow\"]");
      sets.push_back("domain.root_dims=[32, 32, 32]");
    } else {
      sets.push_back("domain.root_dims=[64, 64, 1]");
    }
    auto sim = test::run_problem(file, sets, "noh_mirror");
    const double a = mirror_asymmetry(*sim);
    std::printf("%s full box: largest mirror asymmetry %.3e\n", three ? "Noh 3D" : "Noh 2D", a);
    // The solvers are mirror-symmetric to an ulp per operation (not bitwise), so asymmetry grows
    // from 1e-16 over the run's few hundred steps; measured 5.1e-12 (2D) and 1.3e-11 (3D).
    EXPECT_LT(a, 2e-11);
  }
}
