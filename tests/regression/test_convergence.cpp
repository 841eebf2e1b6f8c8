// Convergence order in L1 for smooth flows whose exact solution after the run is the initial
// state: linear sound waves (1D, 2D oblique, 3D oblique; Stone et al. 2008 §8.1) and the
// isentropic vortex (Yee et al. 1999). PLM and PPM must reach order 1.9, PCM about 1, and every
// error must stay at its measured value (+3%).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>

#include "run_problem.hpp"

using namespace strata;

namespace {

struct Case {
  const char* file;
  int base;  // cells along y (x has twice as many for the waves on [0,2]x[0,1]...)
  int dims;
};

std::string dims_for(const Case& c, int n) {
  if (c.dims == 1) return "domain.root_dims=[" + std::to_string(n) + ", 1, 1]";
  if (c.dims == 2) return "domain.root_dims=[" + std::to_string(2 * n) + ", " + std::to_string(n) + ", 1]";
  return "domain.root_dims=[" + std::to_string(2 * n) + ", " + std::to_string(n) + ", " + std::to_string(n) + "]";
}

double order_of(const Case& c, const std::string& recon, int n0, std::vector<double>& errors) {
  for (int n : {n0, 2 * n0}) {
    errors.push_back(test::periodic_return_l1(c.file, {dims_for(c, n), "hydro.reconstruction=\"" + recon + "\"",
                                                       "hydro.riemann=\"hllc\"", "mesh.blocking_factor=1"},
                                              "wave"));
  }
  return std::log2(errors[0] / errors[1]);
}

// The measured L1 at the two resolutions (docs/accuracy.md), by reconstruction (pcm, plm, ppm) and
// dimension: each run must stay within kMargin of them (deterministic runs; the margin absorbs
// changes of compiler or platform), so an error 4x worse fails even at the right order.
constexpr double kMargin = 0.03;
double measured_l1(const std::string& recon, int dims, int finer) {
  static const std::map<std::string, std::array<std::array<double, 2>, 3>> measured = {
      {"pcm", {{{3.808e-08, 1.934e-08}, {7.096e-08, 3.638e-08}, {1.554e-07, 8.079e-08}}}},
      {"plm", {{{1.293e-09, 2.897e-10}, {5.586e-09, 1.424e-09}, {4.524e-08, 1.188e-08}}}},
      {"ppm", {{{8.344e-10, 1.592e-10}, {4.244e-09, 9.801e-10}, {4.387e-08, 1.128e-08}}}}};
  return measured.at(recon)[static_cast<std::size_t>(dims - 1)][static_cast<std::size_t>(finer)];
}

}  // namespace

class WaveConvergence : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(WaveConvergence, GivenASoundWave_WhenResolutionDoubles_ThenTheL1ErrorFallsAtTheMethodsOrder) {
  const auto [recon, dims] = GetParam();
  const Case c = dims == 1 ? Case{"problems/hydro/linear_wave1d.toml", 64, 1}
                 : dims == 2 ? Case{"problems/hydro/linear_wave2d.toml", 32, 2}
                             : Case{"problems/hydro/linear_wave3d.toml", 16, 3};
  std::vector<double> e;
  const double order = order_of(c, recon, c.base, e);
  std::printf("%dD sound wave %s+hllc: L1 %.3e (n=%d), %.3e (n=%d), order %.3f\n", dims, recon.c_str(), e[0], c.base,
              e[1], 2 * c.base, order);
  for (int i = 0; i < 2; ++i)
    EXPECT_LE(e[static_cast<std::size_t>(i)], measured_l1(recon, dims, i) * (1 + kMargin))
        << "n = " << (c.base << i) << ", measured " << measured_l1(recon, dims, i);
  if (recon == "pcm") {
    EXPECT_GT(order, 0.8);
    EXPECT_LT(order, 1.3);
  } else {
    EXPECT_GE(order, 1.9);
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, WaveConvergence,
                         ::testing::Combine(::testing::Values("pcm", "plm", "ppm"), ::testing::Values(1, 2, 3)));

TEST(VortexConvergence, GivenTheIsentropicVortex_WhenResolutionDoubles_ThenPpmConvergesAtSecondOrder) {
  std::vector<double> e;
  for (int n : {32, 64})
    e.push_back(test::periodic_return_l1("problems/hydro/vortex2d.toml",
                                         {"domain.root_dims=[" + std::to_string(n) + ", " + std::to_string(n) + ", 1]",
                                          "hydro.reconstruction=\"ppm\"", "hydro.riemann=\"hllc\""},
                                         "vortex"));
  const double order = std::log2(e[0] / e[1]);
  std::printf("isentropic vortex ppm+hllc: L1 %.3e (32^2), %.3e (64^2), order %.3f\n", e[0], e[1], order);
  EXPECT_GE(order, 1.9);
  EXPECT_LE(e[0], 2.087e-03 * (1 + kMargin));  // measured
  EXPECT_LE(e[1], 3.524e-04 * (1 + kMargin));
}
