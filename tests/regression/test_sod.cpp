// Sod's shock tube against the exact Riemann solution (Toro 2009, ch. 4): the L1 density error
// falls with resolution at a measured rate, PPM's error is at its measured value (+3%) and at or
// below the peers' published errors.
#include <gtest/gtest.h>

#include <cmath>

#include "run_problem.hpp"

using namespace strata;

namespace {
const hydro::Prim kLeft{1.0, 0.0, 0.0, 0.0, 1.0};
const hydro::Prim kRight{0.125, 0.0, 0.0, 0.0, 0.1};
// Limits are the measured value plus this margin: the runs are deterministic (-ffp-contract=off),
// the margin absorbs changes of compiler or platform; a worse method or solver exceeds it.
constexpr double kMargin = 0.03;

double sod_l1(int n, const std::string& recon, const std::string& riemann, double stop = 0.2) {
  auto sim = test::run_problem("problems/hydro/sod.toml",
                               {"domain.root_dims=[" + std::to_string(n) + ", 1, 1]",
                                "hydro.reconstruction=\"" + recon + "\"", "hydro.riemann=\"" + riemann + "\"",
                                "time.stop_time=" + std::to_string(stop)},
                               "sod_" + std::to_string(n));
  return test::shock_tube_l1_density(*sim, kLeft, kRight, 1.4, 0.5);
}
}  // namespace

TEST(Sod, GivenPcmHll_WhenResolutionGrowsFrom128To1024_ThenL1FallsAtTheMeasuredRate) {
  std::vector<double> errors;
  for (int n : {128, 256, 512, 1024}) errors.push_back(sod_l1(n, "pcm", "hll"));
  for (std::size_t i = 1; i < errors.size(); ++i) EXPECT_LT(errors[i], errors[i - 1]);
  const double rate = std::log2(errors.front() / errors.back()) / 3.0;
  std::printf("Sod PCM+HLL L1(density): N=128 %.4e, 256 %.4e, 512 %.4e, 1024 %.4e; rate %.3f\n", errors[0], errors[1],
              errors[2], errors[3], rate);
  // First-order Godunov on a problem with discontinuities: the contact limits the rate (~N^-1/2)
  // while shock and rarefaction converge at about first order. Limits: measured values ± kMargin.
  EXPECT_GT(rate, 0.6600 * (1 - kMargin));
  EXPECT_LT(errors[0], 1.4233e-2 * (1 + kMargin));
  EXPECT_LT(errors[3], 3.6094e-3 * (1 + kMargin));
}

TEST(Sod, GivenPpmHllc_ThenL1IsAtItsMeasuredValueAndBelowAthenaPlusPlus) {
  // Athena++ PPM+HLLC, t = 0.2, cell centres: 4.15e-3, 2.17e-3, 1.21e-3 at N = 128, 256, 512.
  const double athena[3] = {4.15e-3, 2.17e-3, 1.21e-3};
  // Strata's measured L1 (docs/accuracy.md); the limit is the measured value + kMargin. With the
  // flattening's ramp ω2 = 2 (the default); CW84's ω2 = 10 gives 2.8846e-3, 1.3354e-3, 7.3172e-4.
  const double measured[3] = {2.6437e-3, 1.2932e-3, 6.8164e-4};
  const int n[3] = {128, 256, 512};
  for (int i = 0; i < 3; ++i) {
    const double e = sod_l1(n[i], "ppm", "hllc");
    std::printf("Sod PPM+HLLC N=%d: L1(density) %.4e (measured %.4e, limit %.4e; Athena++ %.2e)\n", n[i], e, measured[i],
                measured[i] * (1 + kMargin), athena[i]);
    EXPECT_LE(e, measured[i] * (1 + kMargin)) << "N = " << n[i];
    EXPECT_LE(e, athena[i]);
  }
}

TEST(Sod, GivenPpmTwoShockAtN100_WhenRunToT025_ThenL1IsAtItsMeasuredValueAndBelowEnzo) {
  // ENZO's PPM (two-shock solver) L1(density) on Sod at N = 100, t = 0.25: 2.8e-3; Strata measured 2.0011e-3
  // (2.1974e-3 with CW84's flattening ramp, hydro.ppm_flattening_omega2 = 10).
  const double measured = 2.0011e-3;
  const double e = sod_l1(100, "ppm", "two_shock", 0.25);
  std::printf("Sod PPM+two-shock N=100 t=0.25: L1(density) %.4e (measured %.4e, limit %.4e; ENZO 2.8e-3)\n", e, measured,
              measured * (1 + kMargin));
  EXPECT_LE(e, measured * (1 + kMargin));
  EXPECT_LE(e, 2.8e-3);
}
