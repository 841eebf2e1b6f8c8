// Unit tests of the interface fluxes of the HLL, HLLC, two-shock and exact Riemann solvers (strata/hydro/riemann/).
// Consistency, mirror symmetry, isolated contacts and shocks (Toro 2009 §10.4), Toro's tests 1–5, and cost per flux.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "strata/hydro/riemann/exact.hpp"
#include "strata/hydro/riemann/hll.hpp"
#include "strata/hydro/riemann/hllc.hpp"
#include "strata/hydro/riemann/two_shock.hpp"

namespace {

using strata::hydro::euler_flux;
using strata::hydro::Flux;
using strata::hydro::Prim;
using strata::hydro::RiemannExact;
using strata::hydro::RiemannHLL;
using strata::hydro::RiemannHLLC;
using strata::hydro::RiemannTwoShock;
using strata::hydro::sound_speed;
using strata::hydro::total_energy;

constexpr double kGamma = 1.4;

Prim state(double density, double velocity, double pressure, double t1 = 0.0, double t2 = 0.0) {
  return {density, velocity, t1, t2, pressure};
}
Prim reflected(const Prim& w) { return {w.density, -w.velocity, w.velocity_t1, w.velocity_t2, w.pressure}; }
std::array<double, 5> as_array(const Flux& f) { return {f.mass, f.momentum, f.momentum_t1, f.momentum_t2, f.energy}; }

// Natural size of each flux component for a pair of states, so differences can be measured in
// units of round-off: ρ s, ρ s² + p, ρ s (|v_t| + s) and (E + p) s with s the largest |u| + c.
std::array<double, 5> flux_scale(const Prim& a, const Prim& b) {
  auto speed = [](const Prim& w) { return std::fabs(w.velocity) + sound_speed(kGamma, w.density, w.pressure); };
  const double s = std::max(speed(a), speed(b));
  const double rho = std::max(a.density, b.density);
  const double p = std::max(a.pressure, b.pressure);
  const double vt = std::max({std::fabs(a.velocity_t1), std::fabs(a.velocity_t2), std::fabs(b.velocity_t1),
                              std::fabs(b.velocity_t2)});
  const double energy = std::max(total_energy(kGamma, a), total_energy(kGamma, b));
  return {rho * s, rho * s * s + p, rho * s * (vt + s), rho * s * (vt + s), (energy + p) * s};
}
// max_i |f_i − g_i| / scale_i
double scaled_difference(const Flux& f, const Flux& g, const std::array<double, 5>& scale) {
  const auto a = as_array(f), b = as_array(g);
  double worst = 0.0;
  for (std::size_t i = 0; i < 5; ++i) worst = std::max(worst, std::fabs(a[i] - b[i]) / scale[i]);
  return worst;
}
bool finite(const Flux& f) {
  for (double x : as_array(f))
    if (!std::isfinite(x)) return false;
  return true;
}

struct NamedPair {
  const char* name;
  Prim left, right;
};
// Toro's five tests of chapters 6 and 10 (/work/shared/PROBLEMS.md), with the near-vacuum test 2
// pushed towards and past the vacuum-generation limit Δu = 4c/(γ − 1) ≈ 7.48.
const std::vector<NamedPair>& toro_tests() {
  static const std::vector<NamedPair> tests = {
      {"Sod", state(1.0, 0.0, 1.0), state(0.125, 0.0, 0.1)},
      {"Toro 1", state(1.0, 0.75, 1.0), state(0.125, 0.0, 0.1)},
      {"Toro 2", state(1.0, -2.0, 0.4), state(1.0, 2.0, 0.4)},
      {"Toro 3", state(1.0, 0.0, 1000.0), state(1.0, 0.0, 0.01)},
      {"Toro 4", state(5.99924, 19.5975, 460.894), state(5.99242, -6.19633, 46.0950)},
      {"Toro 5", state(1.0, -19.59745, 1000.0), state(1.0, -19.59745, 0.01)},
      {"Toro 2, u = ±3.7", state(1.0, -3.7, 0.4), state(1.0, 3.7, 0.4)},
      {"Toro 2, u = ±5 (vacuum)", state(1.0, -5.0, 0.4), state(1.0, 5.0, 0.4)},
      {"Toro 2, 1e-8 density ratio", state(1.0, -2.0, 0.4), state(1e-8, 2.0, 0.4e-8)},
  };
  return tests;
}

// Random pairs over several decades of density and pressure, sub- and supersonic, with shear.
std::vector<NamedPair> random_pairs(int count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto draw = [&]() {
    const double density = std::pow(10.0, -3.0 + 6.0 * unit(rng));
    const double pressure = std::pow(10.0, -3.0 + 6.0 * unit(rng));
    const double c = sound_speed(kGamma, density, pressure);
    return state(density, c * (-4.0 + 8.0 * unit(rng)), pressure, c * (-1.0 + 2.0 * unit(rng)),
                 c * (-1.0 + 2.0 * unit(rng)));
  };
  std::vector<NamedPair> pairs;
  for (int i = 0; i < count; ++i) {
    const Prim a = draw();
    const Prim b = draw();
    pairs.push_back({"random", a, b});
  }
  return pairs;
}

// A right-facing shock of Mach number `mach` running into the state `ahead` (on its right), seen
// from a frame in which the shock moves at `shock_speed`: Rankine–Hugoniot (Toro §3.1.3, eqs.
// 3.46–3.51) in the shock frame, then a Galilean shift. Returns {behind (left), ahead (right)}.
std::array<Prim, 2> right_facing_shock(double mach, const Prim& ahead_at_rest, double shock_speed) {
  const double c = sound_speed(kGamma, ahead_at_rest.density, ahead_at_rest.pressure);
  const double m2 = mach * mach;
  const double density_ratio = (kGamma + 1.0) * m2 / ((kGamma - 1.0) * m2 + 2.0);
  const double pressure_ratio = (2.0 * kGamma * m2 - (kGamma - 1.0)) / (kGamma + 1.0);
  // Shock frame: the gas ahead enters at −M c, leaves at −M c / (density ratio).
  const double u_ahead = -mach * c, u_behind = u_ahead / density_ratio;
  const Prim ahead{ahead_at_rest.density, u_ahead + shock_speed, ahead_at_rest.velocity_t1, ahead_at_rest.velocity_t2,
                   ahead_at_rest.pressure};
  const Prim behind{ahead_at_rest.density * density_ratio, u_behind + shock_speed, ahead_at_rest.velocity_t1,
                    ahead_at_rest.velocity_t2, ahead_at_rest.pressure * pressure_ratio};
  return {behind, ahead};
}

template <class Solver>
class RiemannSolvers : public ::testing::Test {};
using AllSolvers = ::testing::Types<RiemannHLL, RiemannHLLC, RiemannTwoShock, RiemannExact>;
struct SolverNames {
  template <class T>
  static std::string GetName(int) {
    if (std::is_same_v<T, RiemannHLL>) return "HLL";
    if (std::is_same_v<T, RiemannHLLC>) return "HLLC";
    if (std::is_same_v<T, RiemannTwoShock>) return "TwoShock";
    return "Exact";
  }
};
TYPED_TEST_SUITE(RiemannSolvers, AllSolvers, SolverNames);

// Differences measured in units of the flux scale: at most 1.6e-16 (under 1 ε) for F(w, w),
// 1.1e-16 for isolated shocks and 2.2e-16 for mirrored pairs; 8ε leaves room for other
// compilers' rounding without hiding a formula error, which shows as O(1).
constexpr double kRoundOff = 8.0 * 2.220446049250313e-16;

TYPED_TEST(RiemannSolvers, GivenEqualStates_WhenTheFluxIsComputed_ThenItIsTheEulerFluxToRoundOff) {
  std::vector<Prim> states = {state(1.0, 0.0, 1.0),           state(1.0, 0.3, 1.0, 0.2, -0.7),
                              state(1.0, -0.3, 1.0, -0.5, 0.1), state(0.125, 5.0, 0.1, 1.0, 2.0),
                              state(0.125, -5.0, 0.1, 1.0, 2.0), state(1e-4, 30.0, 1e-6),
                              state(1e4, -0.01, 1e5, 3.0, 0.0),   state(5.99924, 19.5975, 460.894)};
  for (const NamedPair& p : random_pairs(200, 11)) states.push_back(p.left);
  double worst = 0.0;
  for (const Prim& w : states) {
    const Flux f = TypeParam::flux(w, w, kGamma);
    const double d = scaled_difference(f, euler_flux(kGamma, w), flux_scale(w, w));
    worst = std::max(worst, d);
    EXPECT_LE(d, kRoundOff) << "state (" << w.density << ", " << w.velocity << ", " << w.pressure << ")";
  }
  std::printf("[ measured ] F(w, w) vs euler_flux(w): max %.2g (units of the flux scale)\n", worst);
}

TYPED_TEST(RiemannSolvers, GivenMirroredStates_WhenTheFluxIsComputed_ThenTheFluxIsReflected) {
  // x -> −x swaps the sides and reverses the normal velocity; the fluxes of ρ, ρv_t and E change
  // sign, that of the normal momentum does not.
  std::vector<NamedPair> pairs = toro_tests();
  for (const NamedPair& p : random_pairs(2000, 12)) pairs.push_back(p);
  double worst = 0.0;
  for (const NamedPair& p : pairs) {
    const Flux f = TypeParam::flux(p.left, p.right, kGamma);
    const Flux m = TypeParam::flux(reflected(p.right), reflected(p.left), kGamma);
    const Flux expected{-f.mass, f.momentum, -f.momentum_t1, -f.momentum_t2, -f.energy};
    const double d = scaled_difference(m, expected, flux_scale(p.left, p.right));
    worst = std::max(worst, d);
    EXPECT_LE(d, kRoundOff) << p.name;
  }
  std::printf("[ measured ] mirror symmetry: max %.2g (units of the flux scale)\n", worst);
}

TYPED_TEST(RiemannSolvers, GivenToroTests1To5AndNearVacuum_WhenTheFluxIsComputed_ThenItIsFinite) {
  for (const NamedPair& p : toro_tests()) {
    EXPECT_TRUE(finite(TypeParam::flux(p.left, p.right, kGamma))) << p.name;
    EXPECT_TRUE(finite(TypeParam::flux(reflected(p.right), reflected(p.left), kGamma))) << p.name;
  }
  for (const NamedPair& p : random_pairs(20000, 13)) EXPECT_TRUE(finite(TypeParam::flux(p.left, p.right, kGamma)));
}

TYPED_TEST(RiemannSolvers, GivenAShockSupersonicThroughTheInterface_WhenTheFluxIsComputed_ThenItIsTheUpwindFlux) {
  // The whole fan moves right (u − c > 0 on both sides): every solver takes F_L, left-going ones F_R.
  for (const double mach : {1.5, 3.0, 10.0}) {
    const auto [behind, ahead] = right_facing_shock(mach, state(1.0, 0.0, 1.0, 0.3, -0.2), 20.0 * mach);
    ASSERT_GT(ahead.velocity - sound_speed(kGamma, ahead.density, ahead.pressure), 0.0);
    ASSERT_GT(behind.velocity - sound_speed(kGamma, behind.density, behind.pressure), 0.0);
    const auto scale = flux_scale(behind, ahead);
    EXPECT_LE(scaled_difference(TypeParam::flux(behind, ahead, kGamma), euler_flux(kGamma, behind), scale),
              kRoundOff);
    EXPECT_LE(scaled_difference(TypeParam::flux(reflected(ahead), reflected(behind), kGamma),
                                euler_flux(kGamma, reflected(behind)), scale),
              kRoundOff);
  }
}

// --- Isolated contacts and shocks: HLLC, two-shock and exact resolve them, HLL does not. ---

template <class Solver>
class ContactResolvingSolvers : public ::testing::Test {};
using ContactSolvers = ::testing::Types<RiemannHLLC, RiemannTwoShock, RiemannExact>;
TYPED_TEST_SUITE(ContactResolvingSolvers, ContactSolvers, SolverNames);

TYPED_TEST(ContactResolvingSolvers, GivenAStationaryContact_WhenTheFluxIsComputed_ThenNoMassCrossesIt) {
  // Equal pressure, zero normal velocity, a density jump and a shear in the transverse velocity.
  for (const double ratio : {8.0, 1e3, 1e-6}) {
    const Prim left = state(1.0, 0.0, 0.7, 0.5, -1.0), right = state(ratio, 0.0, 0.7, -2.0, 0.25);
    const Flux f = TypeParam::flux(left, right, kGamma);
    EXPECT_EQ(f.mass, 0.0);
    EXPECT_EQ(f.momentum_t1, 0.0);
    EXPECT_EQ(f.momentum_t2, 0.0);
    EXPECT_EQ(f.energy, 0.0);
    EXPECT_NEAR(f.momentum, 0.7, 0.7 * kRoundOff);
  }
}

TYPED_TEST(ContactResolvingSolvers, GivenAMovingContact_WhenTheFluxIsComputed_ThenItIsTheUpwindSideFlux) {
  for (const double u : {0.4, -0.4, 3.0, -3.0}) {
    const Prim left = state(1.0, u, 0.7, 0.5, -1.0), right = state(20.0, u, 0.7, -2.0, 0.25);
    const Prim& upwind = u > 0.0 ? left : right;
    EXPECT_LE(scaled_difference(TypeParam::flux(left, right, kGamma), euler_flux(kGamma, upwind),
                                flux_scale(left, right)),
              kRoundOff)
        << "u = " << u;
  }
}

TYPED_TEST(ContactResolvingSolvers, GivenAnIsolatedShock_WhenTheFluxIsComputed_ThenItIsTheUpwindFlux) {
  // A Rankine–Hugoniot pair at rest, moving slowly either way, and moving faster than the fluid
  // behind it, so that the contact-side choice, not the outer speeds, decides; in mirror image too.
  double worst = 0.0;
  for (const double mach : {1.2, 2.0, 5.0, 20.0}) {
    for (const double shock_speed : {0.0, 0.3, -0.3, 2.5, -2.5}) {
      const auto [behind, ahead] = right_facing_shock(mach, state(1.0, 0.0, 1.0, 0.3, -0.2), shock_speed);
      const Prim& upwind = shock_speed >= 0.0 ? behind : ahead;
      const auto scale = flux_scale(behind, ahead);
      const double d = scaled_difference(TypeParam::flux(behind, ahead, kGamma), euler_flux(kGamma, upwind), scale);
      const Flux g = euler_flux(kGamma, reflected(upwind));
      const double dm = scaled_difference(TypeParam::flux(reflected(ahead), reflected(behind), kGamma), g, scale);
      worst = std::max({worst, d, dm});
      EXPECT_LE(d, 64 * kRoundOff) << "M = " << mach << ", shock speed " << shock_speed;
      EXPECT_LE(dm, 64 * kRoundOff) << "mirrored, M = " << mach << ", shock speed " << shock_speed;
    }
  }
  std::printf("[ measured ] isolated shock vs upwind flux: max %.2g (units of the flux scale)\n", worst);
}

TEST(RiemannHLL, GivenAStationaryContactOrShock_WhenTheFluxIsComputed_ThenItIsDiffused) {
  // HLL averages the contact away: mass flux S_L S_R (ρ_R − ρ_L)/(S_R − S_L) (Toro eq. 10.21).
  const Prim left = state(1.0, 0.0, 0.7), right = state(8.0, 0.0, 0.7);
  EXPECT_GT(std::fabs(RiemannHLL::flux(left, right, kGamma).mass), 0.1);
  // With Davis's speeds the outer waves are not the shock speed, so a stationary shock leaks too.
  const auto [behind, ahead] = right_facing_shock(3.0, state(1.0, 0.0, 1.0), 0.0);
  const double d = scaled_difference(RiemannHLL::flux(behind, ahead, kGamma), euler_flux(kGamma, ahead),
                                     flux_scale(behind, ahead));
  EXPECT_GT(d, 0.01);
}

// --- Closeness to the exact Godunov flux. ---

// max over the non-zero components of |F − F_exact| / |F_exact|
double relative_to_exact(const Flux& f, const Prim& left, const Prim& right) {
  const auto a = as_array(f), b = as_array(RiemannExact::flux(left, right, kGamma));
  double worst = 0.0;
  for (std::size_t i = 0; i < 5; ++i)
    if (b[i] != 0.0) worst = std::max(worst, std::fabs(a[i] - b[i]) / std::fabs(b[i]));
  return worst;
}

TEST(RiemannAccuracy, GivenSodAndToro3_WhenHLLCAndTwoShockFluxesAreComputed_ThenTheyAreCloseToTheGodunovFlux) {
  // At a discontinuity the approximate fans differ from the exact one at first order, so "close" is
  // tens of per cent for HLLC, whose S* (0.678 on Sod against u* = 0.927) sets the momentum flux,
  // and a few per cent for two-shock, whose Hugoniot stands in for the left rarefaction (ρ*_L 0.447
  // against 0.426 on Sod). Measured max relative component errors (mass, momentum, energy):
  // HLLC 0.2685 on Sod, 0.1390 on Toro 3; two-shock 0.0497 on Sod, 0.0151 on Toro 3 (HLL: 0.309 and
  // 1, its mass flux on Toro 3 being 0). The thresholds sit 2-5% above those.
  const Prim sod_left = state(1.0, 0.0, 1.0), sod_right = state(0.125, 0.0, 0.1);
  const Prim t3_left = state(1.0, 0.0, 1000.0), t3_right = state(1.0, 0.0, 0.01);
  const double hllc_sod = relative_to_exact(RiemannHLLC::flux(sod_left, sod_right, kGamma), sod_left, sod_right);
  const double hllc_t3 = relative_to_exact(RiemannHLLC::flux(t3_left, t3_right, kGamma), t3_left, t3_right);
  const double two_sod =
      relative_to_exact(RiemannTwoShock::flux(sod_left, sod_right, kGamma), sod_left, sod_right);
  const double two_t3 = relative_to_exact(RiemannTwoShock::flux(t3_left, t3_right, kGamma), t3_left, t3_right);
  const double hll_sod = relative_to_exact(RiemannHLL::flux(sod_left, sod_right, kGamma), sod_left, sod_right);
  const double hll_t3 = relative_to_exact(RiemannHLL::flux(t3_left, t3_right, kGamma), t3_left, t3_right);
  std::printf("[ measured ] relative error vs Godunov: Sod HLLC %.3g two-shock %.3g (HLL %.3g); "
              "Toro 3 HLLC %.3g two-shock %.3g (HLL %.3g)\n",
              hllc_sod, two_sod, hll_sod, hllc_t3, two_t3, hll_t3);
  EXPECT_LE(hllc_sod, 0.275);
  EXPECT_LE(hllc_t3, 0.145);
  EXPECT_LE(two_sod, 0.052);
  EXPECT_LE(two_t3, 0.0158);
}

TEST(RiemannTwoShock, GivenToroTests_WhenFiveNewtonStepsAreTaken_ThenPStarIsTheConvergedTwoShockValue) {
  // Measured: relative distance of p* after the start and 5 Newton steps from p* after 40 steps:
  // ≤ 2.4e-16 on Sod, Toro 1 and 4, 1.7e-15 on Toro 3 and 5 (p_L/p_R = 1e5); the near-vacuum
  // cases sit on the floor. Over random pairs (ρ, p in [1e-3, 1e3], |u| ≤ 4c) the worst is 6.8e-10.
  using strata::hydro::two_shock_detail::star;
  for (const NamedPair& p : toro_tests()) {
    const auto s5 = star<RiemannTwoShock::iterations>(p.left, p.right, kGamma);
    const double p40 = star<40>(p.left, p.right, kGamma).pressure;
    const double d = std::fabs(s5.pressure - p40) / p40;
    EXPECT_LE(d, 16 * 2.220446049250313e-16) << p.name;
    std::printf("[ measured ] two-shock %-28s p*(5) = %.10g  p*(40) = %.10g  relative %.2g  |u*_R - u*_L| = %.2g\n",
                p.name, s5.pressure, p40, d, std::fabs(s5.velocity_right - s5.velocity_left));
  }
  double worst = 0.0;
  for (const NamedPair& p : random_pairs(20000, 14)) {
    const double p5 = star<RiemannTwoShock::iterations>(p.left, p.right, kGamma).pressure;
    const double p40 = star<40>(p.left, p.right, kGamma).pressure;
    worst = std::max(worst, std::fabs(p5 - p40) / p40);
  }
  std::printf("[ measured ] two-shock p*(5) vs p*(40), random pairs: max relative %.2g\n", worst);
  EXPECT_LE(worst, 1e-9);
}

TEST(RiemannTwoShock, GivenStatesNoPairOfShocksCanStop_ThenTheFluxIsHllcsAndElsewhereTheTwoShockOne) {
  // The four Toro 2 cases separate faster than two shocks can stop them: the Hugoniots have no
  // root, p* is the floor, and the flux is HLLC's, bit for bit. Sod and Toro 1, 3, 4, 5 have a root:
  // the two-shock flux of the sampled state, not HLLC's.
  using strata::hydro::two_shock_detail::sample;
  using strata::hydro::two_shock_detail::star;
  for (const NamedPair& p : toro_tests()) {
    const bool near_vacuum = std::string(p.name).rfind("Toro 2", 0) == 0;
    const auto s = star<RiemannTwoShock::iterations>(p.left, p.right, kGamma);
    EXPECT_EQ(s.no_root, near_vacuum) << p.name;
    const auto two_shock = as_array(RiemannTwoShock::flux(p.left, p.right, kGamma));
    const auto hllc = as_array(RiemannHLLC::flux(p.left, p.right, kGamma));
    const auto sampled = as_array(euler_flux(kGamma, sample(p.left, p.right, kGamma, s)));
    EXPECT_EQ(two_shock, near_vacuum ? hllc : sampled) << p.name;
    if (!near_vacuum) {
      EXPECT_NE(two_shock, hllc) << p.name;
    }
  }
}

// --- The choice of HLLC wave speeds (hllc.hpp). ---

TEST(RiemannHLLCSpeeds, GivenNearVacuumPairs_WhenStarStatesAreFormed_ThenEinfeldtSpeedsKeepThemPhysical) {
  // Pairs like those near the centre of Toro's test 2 (densities and pressures down to 1e-6,
  // unequal, moving apart or together). The star states U*_K of eq. 10.39 must have ρ > 0 and
  // ρe > 0 for the scheme to stay positive. Measured over 1e6 pairs: Einfeldt speeds 0 failures,
  // pressure-based (PVRS + q_K, Toro §10.5.2) 24%, and the adaptive PVRS/TRRS/TSRS p* 11%.
  using namespace strata::hydro::hllc_detail;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto star_states_physical = [](const Prim& l, const Prim& r, WaveSpeeds s) {
    const double ml = l.density * (s.left - l.velocity), mr = r.density * (s.right - r.velocity);
    const double s_star = (r.pressure - l.pressure + l.velocity * ml - r.velocity * mr) / (ml - mr);
    bool ok = true;
    for (const auto& [w, speed] : {std::pair{l, s.left}, std::pair{r, s.right}}) {
      const double ratio = (speed - w.velocity) / (speed - s_star);
      const double rho = ratio * w.density;
      const double energy = ratio * (total_energy(kGamma, w) +
                                     (s_star - w.velocity) * (w.density * s_star + w.pressure / (speed - w.velocity)));
      const double internal = energy - 0.5 * rho * (s_star * s_star + w.velocity_t1 * w.velocity_t1 +
                                                    w.velocity_t2 * w.velocity_t2);
      ok = ok && rho > 0.0 && internal > 0.0;
    }
    return ok;
  };
  const int count = 200000;
  int einfeldt_bad = 0, pvrs_bad = 0;
  for (int i = 0; i < count; ++i) {
    const Prim l = state(std::pow(10.0, -6.0 * unit(rng)), 1.0 - 4.0 * unit(rng), std::pow(10.0, -6.0 * unit(rng)));
    const Prim r = state(std::pow(10.0, -6.0 * unit(rng)), 4.0 * unit(rng) - 1.0, std::pow(10.0, -6.0 * unit(rng)));
    const double cl = sound_speed(kGamma, l.density, l.pressure), cr = sound_speed(kGamma, r.density, r.pressure);
    einfeldt_bad += !star_states_physical(l, r, einfeldt_speeds(l, r, cl, cr, kGamma));
    pvrs_bad += !star_states_physical(l, r, pvrs_speeds(l, r, cl, cr, kGamma));
  }
  std::printf("[ measured ] non-physical HLLC star states, %d near-vacuum pairs: Einfeldt %d, PVRS %d\n", count,
              einfeldt_bad, pvrs_bad);
  EXPECT_EQ(einfeldt_bad, 0);
  EXPECT_GT(pvrs_bad, count / 10);  // the reason for the choice still holds
}

// --- Cost: nanoseconds per flux in a sweep-like loop (reported, not asserted), and the fluxes timed. ---

// The interface loop of the sweep (src/hydro/sweep_impl.hpp): separate arrays per variable.
template <class Solver>
__attribute__((noinline)) void flux_loop(const std::vector<double>* left, const std::vector<double>* right,
                                         std::vector<double>* out, int n) {
  const double *l0 = left[0].data(), *l1 = left[1].data(), *l2 = left[2].data(), *l3 = left[3].data(),
               *l4 = left[4].data();
  const double *r0 = right[0].data(), *r1 = right[1].data(), *r2 = right[2].data(), *r3 = right[3].data(),
               *r4 = right[4].data();
  double *f0 = out[0].data(), *f1 = out[1].data(), *f2 = out[2].data(), *f3 = out[3].data(), *f4 = out[4].data();
  for (int m = 0; m < n; ++m) {
    const Prim l{l0[m], l1[m], l2[m], l3[m], l4[m]};
    const Prim r{r0[m], r1[m], r2[m], r3[m], r4[m]};
    const Flux f = Solver::flux(l, r, kGamma);
    f0[m] = f.mass;
    f1[m] = f.momentum;
    f2[m] = f.momentum_t1;
    f3[m] = f.momentum_t2;
    f4[m] = f.energy;
  }
}

template <class Solver>
double nanoseconds_per_flux(const std::vector<double>* left, const std::vector<double>* right, int n, double& sum) {
  std::vector<double> out[5];
  for (auto& o : out) o.assign(static_cast<std::size_t>(n), 0.0);
  flux_loop<Solver>(left, right, out, n);  // warm up
  double best = 1e300;
  for (int trial = 0; trial < 5; ++trial) {
    const int repeats = 20;
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < repeats; ++k) flux_loop<Solver>(left, right, out, n);
    const auto stop = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::nano>(stop - start).count() / (repeats * double(n)));
  }
  for (const auto& o : out)
    for (double x : o) sum += x;
  return best;
}

// The fluxes of one solver over the interfaces, per conserved variable.
template <class Solver>
std::array<std::vector<double>, 5> fluxes_of(const std::vector<double>* left, const std::vector<double>* right, int n) {
  std::vector<double> out[5];
  for (auto& o : out) o.assign(static_cast<std::size_t>(n), 0.0);
  flux_loop<Solver>(left, right, out, n);
  return {out[0], out[1], out[2], out[3], out[4]};
}

// Σ |F − F_exact| over the interfaces m with smooth[m] == want, relative to Σ |F_exact| of the same
// variable: the largest over the five variables.
double largest_difference(const std::array<std::vector<double>, 5>& f, const std::array<std::vector<double>, 5>& exact,
                          const std::vector<bool>& smooth, bool want) {
  double worst = 0.0;
  for (std::size_t q = 0; q < 5; ++q) {
    double scale = 0.0, diff = 0.0;
    for (std::size_t m = 0; m < f[q].size(); ++m)
      if (smooth[m] == want) {
        scale += std::fabs(exact[q][m]);
        diff += std::fabs(f[q][m] - exact[q][m]);
      }
    if (scale > 0) worst = std::max(worst, diff / scale);
  }
  return worst;
}

TEST(RiemannCost, GivenSmoothAndShockedInterfaces_WhenTimed_ThenNanosecondsPerFluxAreReportedAndTheFluxesAreTheMeasuredOnes) {
  // Interfaces like a sweep sees: mostly nearby states (smooth flow), some shocks and contacts.
  const int n = 4096;
  std::vector<double> left[5], right[5];
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int m = 0; m < n; ++m) {
    const bool jump = m % 8 == 0;
    const double rho = 1.0 + 0.5 * unit(rng), p = 1.0 + 0.5 * unit(rng), u = 0.5 - unit(rng);
    const double f = jump ? 4.0 + 4.0 * unit(rng) : 1.0 + 0.05 * (unit(rng) - 0.5);
    const Prim l = state(rho, u, p, 0.1, -0.2);
    const Prim r = state(rho / f, u - (jump ? 1.0 : 0.02) * (unit(rng) - 0.5), p / f, 0.1, 0.3);
    const std::array<double, 5> a{l.density, l.velocity, l.velocity_t1, l.velocity_t2, l.pressure};
    const std::array<double, 5> b{r.density, r.velocity, r.velocity_t1, r.velocity_t2, r.pressure};
    for (std::size_t q = 0; q < 5; ++q) {
      left[q].push_back(a[q]);
      right[q].push_back(b[q]);
    }
  }
  double sum = 0.0;
  const double hll = nanoseconds_per_flux<RiemannHLL>(left, right, n, sum);
  const double hllc = nanoseconds_per_flux<RiemannHLLC>(left, right, n, sum);
  const double two_shock = nanoseconds_per_flux<RiemannTwoShock>(left, right, n, sum);
  const double exact = nanoseconds_per_flux<RiemannExact>(left, right, n, sum);
  std::printf("[ measured ] ns per flux: HLL %.2f, HLLC %.2f, two-shock %.2f, exact %.2f\n", hll, hllc, two_shock,
              exact);
  EXPECT_TRUE(std::isfinite(sum));
  // The timings depend on the machine and are not asserted. What was timed is: the fluxes of each
  // approximate solver over these interfaces differ from the exact solver's by the measured
  // amounts (L1 difference relative to the L1 of F_exact, the largest over the five variables), on
  // the smooth interfaces and on the jumps; the limits are those + 3%.
  std::vector<bool> smooth(static_cast<std::size_t>(n));
  for (int m = 0; m < n; ++m) smooth[static_cast<std::size_t>(m)] = m % 8 != 0;
  const auto f_exact = fluxes_of<RiemannExact>(left, right, n);
  const auto f_hll = fluxes_of<RiemannHLL>(left, right, n), f_hllc = fluxes_of<RiemannHLLC>(left, right, n),
             f_two = fluxes_of<RiemannTwoShock>(left, right, n);
  const double d[3][2] = {{largest_difference(f_hll, f_exact, smooth, true), largest_difference(f_hll, f_exact, smooth, false)},
                          {largest_difference(f_hllc, f_exact, smooth, true), largest_difference(f_hllc, f_exact, smooth, false)},
                          {largest_difference(f_two, f_exact, smooth, true), largest_difference(f_two, f_exact, smooth, false)}};
  std::printf("[ measured ] sum |F - F_exact| / sum |F_exact|, largest variable, smooth / jumps: HLL %.4e / %.4e, HLLC %.4e / %.4e, "
              "two-shock %.4e / %.4e\n", d[0][0], d[0][1], d[1][0], d[1][1], d[2][0], d[2][1]);
  const double measured[3][2] = {{3.7573, 1.1436}, {5.8463e-05, 1.8671e-01}, {2.3127e-08, 4.2044e-02}};
  const char* names[3] = {"HLL", "HLLC", "two-shock"};
  for (int s = 0; s < 3; ++s)
    for (int j = 0; j < 2; ++j) EXPECT_LE(d[s][j], measured[s][j] * 1.03) << names[s] << (j == 0 ? " smooth" : " jumps");
}

}  // namespace
