// The cosmology module: Friedmann background (age, its inverse, growth factor and rate) against
// closed forms and classical fits, the code units, the Eisenstein & Hu (1998) transfer functions
// and the σ8 normalisation of the linear power spectrum.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "strata/core/error.hpp"
#include "strata/cosmology/friedmann.hpp"
#include "strata/cosmology/transfer.hpp"
#include "strata/cosmology/units.hpp"
#include "strata/cosmology/zeldovich.hpp"

using strata::cosmology::Cosmology;
using strata::cosmology::EisensteinHu;
using strata::cosmology::LinearPower;
using strata::cosmology::TransferModel;
using strata::cosmology::ZeldovichPancake;

namespace {

const double kPi = std::acos(-1.0);

// Carroll, Press & Turner (1992, ARA&A 30, 499) eq. (29): D(a)/a in units where D → a early.
double cpt92(double om, double ol) {
  return 2.5 * om / (std::pow(om, 4.0 / 7.0) - ol + (1.0 + om / 2.0) * (1.0 + ol / 70.0));
}

// σ(R) by composite Simpson in ln k over [1e-7, 1e3] h/Mpc: a quadrature independent of the
// module's adaptive Gauss–Legendre one.
double sigma_simpson(const LinearPower& p, double r) {
  const double lo = std::log(1e-7), hi = std::log(1e3);
  const int n = 400000;
  const double h = (hi - lo) / n;
  double sum = 0;
  for (int i = 0; i <= n; ++i) {
    const double k = std::exp(lo + i * h);
    const double w = strata::cosmology::top_hat_window(k * r);
    const double f = k * k * k * p(k) * w * w;
    sum += f * (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0));
  }
  return std::sqrt(sum * h / 3.0 / (2.0 * kPi * kPi));
}

}  // namespace

TEST(Cosmology, EinsteinDeSitterAgeAndGrowthAreExact) {
  const Cosmology eds(1.0, 0.0, 0.0, 0.5);
  for (const double a : {1e-4, 0.01, 0.3, 1.0, 2.5}) {
    EXPECT_NEAR(eds.age(a) / (2.0 / 3.0 * std::pow(a, 1.5)), 1.0, 1e-10) << "a " << a;
    EXPECT_NEAR(eds.growth_factor(a) / a, 1.0, 1e-10) << "a " << a;
    EXPECT_NEAR(eds.growth_factor_early(a) / a, 1.0, 1e-10) << "a " << a;
    EXPECT_NEAR(eds.growth_rate(a), 1.0, 1e-10) << "a " << a;
    EXPECT_NEAR(eds.E(a), std::pow(a, -1.5), 1e-14 * std::pow(a, -1.5));
  }
  EXPECT_NEAR(eds.scale_factor(2.0 / 3.0), 1.0, 1e-12);
}

TEST(Cosmology, ScaleFactorInvertsTheAge) {
  const std::vector<Cosmology> models = {Cosmology(1.0, 0.0, 0.0, 0.5), Cosmology(0.3, 0.7, 0.04, 0.7),
                                         Cosmology(0.268, 0.732, 0.0441, 0.704), Cosmology(0.3, 0.0, 0.0, 0.7),
                                         Cosmology(0.4, 0.8, 0.05, 0.7)};
  for (const auto& c : models)
    for (const double a : {1e-3, 1.0 / 51.0, 0.1, 0.5, 1.0, 3.0}) {
      const double t = c.age(a);
      EXPECT_NEAR(c.scale_factor(t) / a, 1.0, 1e-12) << "Ω_m " << c.omega_m() << ", a " << a;
    }
}

// Flat ΛCDM: H0 t = (2/(3 sqrt(Ω_Λ))) asinh(sqrt(Ω_Λ/Ω_m) a^(3/2)).
TEST(Cosmology, FlatLambdaCdmAgeMatchesTheClosedForm) {
  for (const double om : {0.05, 0.268, 0.3, 0.9}) {
    const double ol = 1.0 - om;
    const Cosmology c(om, ol, 0.0, 0.7);
    for (const double a : {1e-3, 0.02, 0.1, 0.5, 1.0, 2.0}) {
      const double exact = 2.0 / (3.0 * std::sqrt(ol)) * std::asinh(std::sqrt(ol / om) * std::pow(a, 1.5));
      EXPECT_NEAR(c.age(a) / exact, 1.0, 1e-9) << "Ω_m " << om << ", a " << a;
    }
  }
  // The age today for Ω_m = 0.3, h = 0.7: 13.47 Gyr.
  const Cosmology c(0.3, 0.7, 0.04, 0.7);
  const double gyr = 1e9 * 365.25 * 86400.0;
  EXPECT_NEAR(c.age(1.0) / c.hubble0_cgs() / gyr, 13.47, 0.01);
}

// Open, Λ = 0: H0 t0 = 1/(1−Ω) − Ω/(2(1−Ω)^(3/2)) arccosh(2/Ω − 1), and the growing mode
// D ∝ 1 + 3/x + 3 sqrt(1+x)/x^(3/2) ln(sqrt(1+x) − sqrt(x)), x = (1/Ω − 1) a (Groth & Peebles 1975).
TEST(Cosmology, OpenUniverseAgeAndGrowthMatchTheClosedForms) {
  const double om = 0.3;
  const Cosmology c(om, 0.0, 0.0, 0.7);
  const double t0 = 1.0 / (1.0 - om) - om / (2.0 * std::pow(1.0 - om, 1.5)) * std::acosh(2.0 / om - 1.0);
  EXPECT_NEAR(c.age(1.0) / t0, 1.0, 1e-10);
  const auto d = [om](double a) {
    const double x = (1.0 / om - 1.0) * a;
    return 1.0 + 3.0 / x + 3.0 * std::sqrt(1.0 + x) / std::pow(x, 1.5) * std::log(std::sqrt(1.0 + x) - std::sqrt(x));
  };
  for (const double a : {0.1, 0.5, 2.0}) EXPECT_NEAR(c.growth_factor(a) / (d(a) / d(1.0)), 1.0, 1e-9) << "a " << a;
}

TEST(Cosmology, LambdaCdmGrowthFactorMatchesCarrollPressTurner) {
  for (const auto& [om, ol] :
       std::vector<std::pair<double, double>>{{0.3, 0.7}, {0.268, 0.732}, {0.5, 0.5}, {0.3, 0.0}}) {
    const Cosmology c(om, ol, 0.0, 0.7);
    EXPECT_NEAR(c.growth_factor_early(1.0) / cpt92(om, ol), 1.0, 0.01) << "Ω_m " << om << ", Ω_Λ " << ol;
    const double a = 0.5;  // at a < 1 with the Ω's of that epoch
    EXPECT_NEAR(c.growth_factor_early(a) / (a * cpt92(c.omega_m_at(a), c.omega_lambda_at(a))), 1.0, 0.01);
  }
  // D → a early and D(1) = 1.
  const Cosmology c(0.3, 0.7, 0.04, 0.7);
  EXPECT_NEAR(c.growth_factor_early(1e-4) / 1e-4, 1.0, 1e-8);
  EXPECT_DOUBLE_EQ(c.growth_factor(1.0), 1.0);
}

TEST(Cosmology, GrowthRateIsTheLogDerivativeAndNearOmegaToThe055) {
  for (const auto& [om, ol] :
       std::vector<std::pair<double, double>>{{0.3, 0.7}, {0.268, 0.732}, {0.3, 0.0}, {0.4, 0.8}}) {
    const Cosmology c(om, ol, 0.0, 0.7);
    for (const double a : {0.05, 0.25, 0.5, 1.0, 2.0}) {
      const double h = 1e-4;
      const double numeric =
          (std::log(c.growth_factor(a * std::exp(h))) - std::log(c.growth_factor(a * std::exp(-h)))) / (2 * h);
      EXPECT_NEAR(c.growth_rate(a), numeric, 1e-7) << "Ω_m " << om << ", Ω_Λ " << ol << ", a " << a;
      if (ol == 1.0 - om && a <= 1.0) {
        EXPECT_NEAR(c.growth_rate(a) / std::pow(c.omega_m_at(a), 0.55), 1.0, 0.01) << "a " << a;
      }
    }
  }
}

TEST(Cosmology, CodeUnitsFollowFromTheBox) {
  const Cosmology c(0.268, 0.732, 0.0441, 0.704);
  const auto u = strata::cosmology::code_units(c, 32.0);
  EXPECT_NEAR(strata::cosmology::critical_density_cgs(1.0) / 1.87847e-29, 1.0, 1e-4);
  EXPECT_NEAR(u.length, 32.0 / 0.704 * 3.0856775814913673e24, 1e10);
  EXPECT_NEAR(4.0 * kPi * strata::cosmology::kGravityCgs * u.density * u.time * u.time, 1.0, 1e-14);
  EXPECT_NEAR(u.hubble0, std::sqrt(2.0 / (3.0 * 0.268)), 1e-14);
  // ENZO's units at z_i = 0: TimeUnits = 2.52e17/sqrt(Ω_m)/h s, VelocityUnits = 1.225e7 L sqrt(Ω_m) cm/s.
  EXPECT_NEAR(u.time / (2.52e17 / std::sqrt(0.268) / 0.704), 1.0, 2e-3);
  EXPECT_NEAR(u.velocity / (1.225e7 * 32.0 * std::sqrt(0.268)), 1.0, 2e-3);
  EXPECT_NEAR(u.mass, u.density * std::pow(u.length, 3), 1e-12 * u.mass);
  const double e = u.internal_energy(1e4, 5.0 / 3.0, 0.6);
  EXPECT_NEAR(u.temperature(e, 5.0 / 3.0, 0.6), 1e4, 1e-8);
}

TEST(EisensteinHu, NoWiggleLimits) {
  const Cosmology cdm(0.3, 0.7, 0.0, 0.7);
  const EisensteinHu eh(cdm, 2.7255);
  // 1 − T ≈ C0 q² / L0 ∝ k² at small k (1.04e-4 at k = 1e-4 h/Mpc).
  EXPECT_NEAR(eh.no_wiggle(1e-6), 1.0, 1e-7);
  EXPECT_NEAR(eh.no_wiggle(1e-4), 1.0, 2e-4);
  EXPECT_NEAR((1.0 - eh.no_wiggle(1e-5)) / (1.0 - eh.no_wiggle(1e-6)), 100.0,
              0.5);  // 99.73: C0 and L0 still vary with q
  double previous = 1.0;
  for (double k = 1e-5; k < 1e4; k *= 1.5) {
    const double t = eh.no_wiggle(k);
    EXPECT_LT(t, previous) << "k " << k;
    previous = t;
  }
  // At large k, T → ln(2e + 1.8q) / (14.2 q²) with q = k θ² / (Ω_m h) for no baryons: ∝ ln k / k².
  const double theta = 2.7255 / 2.7;
  for (const double k : {1e3, 1e4, 1e5}) {
    const double q = k * theta * theta / (0.3 * 0.7);
    EXPECT_NEAR(eh.no_wiggle(k) * 14.2 * q * q / std::log(2.0 * std::exp(1.0) + 1.8 * q), 1.0, 2e-4) << "k " << k;
  }
  // With baryons T still → 1, and the suppression lowers it below the CDM form at large k.
  const Cosmology baryons(0.3, 0.7, 0.05, 0.7);
  const EisensteinHu ehb(baryons);
  EXPECT_NEAR(ehb.no_wiggle(1e-5), 1.0, 1e-5);
  EXPECT_LT(ehb.no_wiggle(10.0), eh.no_wiggle(10.0));
}

TEST(EisensteinHu, FullFormAgreesWithTheNoWiggleForm) {
  for (const auto& c :
       {Cosmology(0.3, 0.7, 0.04, 0.7), Cosmology(0.268, 0.732, 0.0441, 0.704), Cosmology(0.3, 0.7, 0.0, 0.7)}) {
    const EisensteinHu eh(c);
    EXPECT_NEAR(eh.full(1e-5), 1.0, 1e-4);
    // The fitted sound horizon (eq. 26) is within 2% of the one of eq. (6).
    if (c.omega_b() > 0) {
      EXPECT_NEAR(eh.sound_horizon_fit() / eh.sound_horizon(), 1.0, 0.02);
    }
    double worst = 0;
    for (double k = 1e-4; k < 10.0; k *= 1.1) worst = std::max(worst, std::abs(eh.full(k) / eh.no_wiggle(k) - 1.0));
    EXPECT_LT(worst, 0.1) << "Ω_b " << c.omega_b();
  }
}

TEST(LinearPower, Sigma8NormalisationIsReproduced) {
  const Cosmology c(0.3, 0.7, 0.04, 0.7);
  for (const auto model : {TransferModel::no_wiggle, TransferModel::full}) {
    const LinearPower p(c, 1.0, 0.9, model);
    EXPECT_NEAR(p.sigma(8.0), 0.9, 1e-12);
    EXPECT_NEAR(sigma_simpson(p, 8.0) / 0.9, 1.0, 1e-6);
    EXPECT_GT(p.sigma(4.0), p.sigma(8.0));
    EXPECT_GT(p.sigma(8.0), p.sigma(16.0));
    EXPECT_NEAR(p.at(0.1, 0.5), p(0.1) * std::pow(c.growth_factor(0.5), 2), 1e-12 * p(0.1));
  }
  const Cosmology enzo(0.268, 0.732, 0.0441, 0.704);
  const LinearPower p(enzo, 0.9632, 0.828);
  EXPECT_NEAR(sigma_simpson(p, 8.0) / 0.828, 1.0, 1e-6);
}

// An independent implementation: the benchmark table of the Core Cosmology Library (LSSTDESC/CCL,
// benchmarks/data/model1_pk_eh.txt): the full EH98 P(k) at z = 0 for Ω_c = 0.25, Ω_b = 0.05,
// h = 0.7, σ8 = 0.8, n_s = 0.96, no radiation, T_cmb = 2.725 K; k in h/Mpc, P in (Mpc/h)³.
// Ours agrees to 2.8e-4 (3e-5 away from the acoustic features).
TEST(LinearPower, FullEisensteinHuMatchesTheCclBenchmark) {
  const std::vector<std::pair<double, double>> table = {
      {0.001, 3895.01},      {0.00125893, 4820.41}, {0.00158489, 5944.14}, {0.00199526, 7293.37}, {0.00251189, 8888.94},
      {0.00316228, 10738.6}, {0.00398107, 12828},   {0.00501187, 15110.6}, {0.00630957, 17496.7}, {0.00794328, 19844},
      {0.01, 21948.4},       {0.0125893, 23536.4},  {0.0158489, 24261},    {0.0199526, 23736.2},  {0.0251189, 21710.2},
      {0.0316228, 18450.2},  {0.0398107, 14916.5},  {0.0501187, 12106.2},  {0.0630957, 10236.8},  {0.0794328, 8235.55},
      {0.1, 5448.59},        {0.125893, 4081.54},   {0.158489, 2678.47},   {0.199526, 1884.71},   {0.251189, 1208.38},
      {0.316228, 766.369},   {0.398107, 475.555},   {0.501187, 293.38},    {0.630957, 178.049},   {0.794328, 106.733},
      {1, 63.2412},          {1.25893, 37.0729},    {1.58489, 21.5199},    {1.99526, 12.3786},    {2.51189, 7.06106},
      {3.16228, 3.99686},    {3.98107, 2.24641},    {5.01187, 1.25438},    {6.30957, 0.696262},   {7.94328, 0.384353},
      {10, 0.211105}};
  const LinearPower p(Cosmology(0.3, 0.7, 0.05, 0.7), 0.96, 0.8, TransferModel::full, 2.725);
  for (const auto& [k, pk] : table) EXPECT_NEAR(p(k) / pk, 1.0, 5e-4) << "k " << k;
}

// PROBLEMS.md's pancake: Ω_m = 1, h = 0.5, 64 Mpc/h, z_c = 1, at z_i = 20.
TEST(Zeldovich, EinsteinDeSitterPancakeMatchesTheProblemsFormulae) {
  const Cosmology eds(1.0, 0.0, 0.0, 0.5);
  const double box = 64.0, zc = 1.0, z = 20.0, k = 2.0 * kPi / box;
  const ZeldovichPancake pancake(eds, box, 1.0 / (1.0 + zc));
  EXPECT_NEAR(pancake.amplitude(1.0 / (1.0 + z)), (1.0 + zc) / (1.0 + z), 1e-14);
  for (double q = -32.0; q <= 32.0; q += 3.7) {
    const auto st = pancake.lagrangian(q, 1.0 / (1.0 + z));
    const double A = (1.0 + zc) / (1.0 + z);
    EXPECT_NEAR(st.x, q - A * std::sin(k * q) / k, 1e-12);
    EXPECT_NEAR(st.density, 1.0 / (1.0 - A * std::cos(k * q)), 1e-13);
    EXPECT_NEAR(st.velocity, -(1.0 + zc) / std::sqrt(1.0 + z) * std::sin(k * q) / k, 1e-12);
  }
  for (const double a : {0.01, 0.3, 1.0}) {
    EXPECT_NEAR(strata::cosmology::zeldovich_velocity_factor(eds, a), 1.0 / std::sqrt(a), 1e-12);
  }
}

// In ΛCDM: ρ/ρ̄ is 1/(dx/dq) and v is a dx/dt along the element's path (t from the age).
TEST(Zeldovich, PancakeDensityAndVelocityAreTheJacobianAndTheTimeDerivative) {
  const Cosmology c(0.268, 0.732, 0.0441, 0.704);
  const double box = 32.0;
  const ZeldovichPancake pancake(c, box, 0.6);
  for (const double a : {0.02, 0.3, 0.55}) {
    const double t = c.age(a), dt = 1e-5 * t;
    const double a_plus = c.scale_factor(t + dt), a_minus = c.scale_factor(t - dt);
    for (double q = -15.0; q <= 15.0; q += 2.9) {
      const auto st = pancake.lagrangian(q, a);
      const double dq = 1e-5;
      const double jac = (pancake.lagrangian(q + dq, a).x - pancake.lagrangian(q - dq, a).x) / (2 * dq);
      EXPECT_NEAR(st.density * jac, 1.0, 1e-8) << "a " << a << ", q " << q;
      const double v = a * (pancake.lagrangian(q, a_plus).x - pancake.lagrangian(q, a_minus).x) / (2 * dt);
      EXPECT_NEAR(st.velocity, v, 1e-7 * (std::abs(v) + 1.0)) << "a " << a << ", q " << q;
      const auto back = pancake.eulerian(st.x, a);
      EXPECT_NEAR(back.q, q, 1e-12) << "a " << a << ", q " << q;
    }
  }
  EXPECT_THROW(pancake.eulerian(1.0, 0.7), strata::RuntimeFailure);
}

TEST(Cosmology, BadParametersAreRefusedInOneLine) {
  EXPECT_THROW(Cosmology(0.0, 0.7, 0.0, 0.7), strata::InputError);
  EXPECT_THROW(Cosmology(0.3, 0.7, 0.4, 0.7), strata::InputError);   // Ω_b > Ω_m
  EXPECT_THROW(Cosmology(0.3, 0.7, 0.04, 0.0), strata::InputError);  // h
  EXPECT_THROW(Cosmology(0.3, 3.0, 0.04, 0.7), strata::InputError);  // no big bang: H² < 0 before a = 1
  EXPECT_THROW(LinearPower(Cosmology(0.3, 0.7, 0.04, 0.7), 1.0, 0.0), strata::InputError);
  EXPECT_THROW(ZeldovichPancake(Cosmology(1.0, 0.0, 0.0, 0.5), 0.0, 0.5), strata::InputError);
  // A closed universe that recollapses (Ω_m = 3, Ω_Λ = 0, turn-around at a = 1.5) has no a(t)
  // beyond its maximum age.
  const Cosmology closed(3.0, 0.0, 0.0, 0.7);
  EXPECT_THROW(closed.scale_factor(10.0), strata::RuntimeFailure);
}
