// Order of accuracy of PLM and PPM on the 1D linear sound wave (Stone et al. 2008 §8.1; one period,
// HLLC, CFL 0.8): L1(density) against the initial state at N = 64, 128 and 256. Both the order of
// each doubling and the absolute error at N = 64 are held at their measured values (+ kMargin).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "run_problem.hpp"

using namespace strata;

namespace {

// Deterministic runs (-ffp-contract=off): the margin absorbs changes of compiler or platform.
constexpr double kMargin = 0.03;

struct Measured {
  const char* recon;
  double l1_64;                // L1 at N = 64
  double order_lo, order_hi;   // log2 of the error ratio, 64 -> 128 and 128 -> 256
};

std::vector<double> wave_errors(const std::string& recon) {
  std::vector<double> e;
  for (int n : {64, 128, 256})
    e.push_back(test::periodic_return_l1("problems/hydro/linear_wave1d.toml",
                                         {"domain.root_dims=[" + std::to_string(n) + ", 1, 1]",
                                          "hydro.reconstruction=\"" + recon + "\"", "hydro.riemann=\"hllc\"",
                                          "mesh.blocking_factor=1"},
                                         "order"));
  return e;
}

}  // namespace

class Order : public ::testing::TestWithParam<Measured> {};

TEST_P(Order, GivenTheSoundWaveAtThreeResolutions_ThenTheOrderAndTheErrorAtN64AreTheMeasuredOnes) {
  const Measured m = GetParam();
  const std::vector<double> e = wave_errors(m.recon);
  const double lo = std::log2(e[0] / e[1]), hi = std::log2(e[1] / e[2]);
  std::printf("1D sound wave %s+hllc: L1 %.4e (64), %.4e (128), %.4e (256); order %.4f (64-128), %.4f (128-256)\n",
              m.recon, e[0], e[1], e[2], lo, hi);
  EXPECT_LE(e[0], m.l1_64 * (1 + kMargin)) << "measured " << m.l1_64;
  EXPECT_GE(lo, m.order_lo * (1 - kMargin)) << "measured " << m.order_lo;
  EXPECT_GE(hi, m.order_hi * (1 - kMargin)) << "measured " << m.order_hi;
  // Second order at least, whatever the measurement: a first-order method fails here too.
  EXPECT_GE(std::log2(e[0] / e[2]) / 2.0, 1.9);
}

INSTANTIATE_TEST_SUITE_P(Methods, Order,
                         ::testing::Values(Measured{"plm", 1.2929e-09, 2.1581, 2.0611},
                                           Measured{"ppm", 8.3441e-10, 2.3902, 2.3375}),
                         [](const auto& info) { return std::string(info.param.recon); });
