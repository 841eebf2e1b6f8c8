// Cosmological initial conditions (cosmology/initial_conditions.hpp) and the cosmological_box
// generator: the measured power spectrum against the input P(k) D(a)², δ = −∇·ψ, the field bit for
// bit on any number of ranks, 2LPT against analytic plane-wave solutions, and the generator's mass,
// ids, positions and velocities. Run alone it compares one rank with itself; ctest's
// mpi.initial_conditions runs it under mpirun -n 2 and -n 4, where groups of 2, 3 and 4 ranks each
// make the same field and compare it with the one-rank field made on every rank.
#include <fftw3.h>
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <numbers>
#include <regex>
#include <vector>

#include "strata/core/error.hpp"
#include "strata/cosmology/initial_conditions.hpp"
#include "strata/cosmology/units.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/problems/problem.hpp"

using namespace strata;
using namespace strata::cosmology;

namespace {

const double kPi = std::numbers::pi;

Cosmology lcdm() { return Cosmology(0.3, 0.7, 0.04, 0.7); }

// The whole of one slab field on every rank of comm (slabs are consecutive planes in rank order).
std::vector<double> gather(const std::vector<double>& mine, MPI_Comm comm) {
  int ranks = 0;
  MPI_Comm_size(comm, &ranks);
  const int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(ranks)), displs(static_cast<std::size_t>(ranks), 0);
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r)
    displs[static_cast<std::size_t>(r)] =
        displs[static_cast<std::size_t>(r) - 1] + counts[static_cast<std::size_t>(r) - 1];
  std::vector<double> all(static_cast<std::size_t>(displs.back() + counts.back()));
  MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, comm);
  return all;
}

// The Fourier coefficients c_m = (1/N³) Σ_x f(x) e^{−2πi m·x/N} of a whole N³ field [z][y][x], in
// FFTW's r2c layout [mz][my][mx], mx ∈ [0, N/2].
std::vector<std::complex<double>> spectrum(const std::vector<double>& f, int n) {
  const std::size_t nc = static_cast<std::size_t>(n) * n * (n / 2 + 1);
  std::vector<double> in(f);
  auto* out = fftw_alloc_complex(nc);
  fftw_plan plan = fftw_plan_dft_r2c_3d(n, n, n, in.data(), out, FFTW_ESTIMATE);
  fftw_execute(plan);
  std::vector<std::complex<double>> c(nc);
  const double norm = 1.0 / (double(n) * n * n);
  for (std::size_t i = 0; i < nc; ++i) c[i] = std::complex<double>(out[i][0], out[i][1]) * norm;
  fftw_destroy_plan(plan);
  fftw_free(out);
  return c;
}

std::int64_t signed_m(int m, int n) { return 2 * m < n ? m : m - n; }

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

// (a) The shell-averaged ratio of the measured |δ_m|² to P(k) D(a)²/L³. Each independent mode (one
// per {m, −m} pair) has |δ_m|²/<|δ_m|²> exponentially distributed (mean 1, variance 1), so a shell of
// n pairs over S seeds has a mean ratio 1 ± 1/sqrt(n S): every shell must lie within 4 of its σ.
TEST(InitialConditions, PowerSpectrumMatchesInput) {
  const int n = 64;
  const double box = 200.0, a = 1.0 / 51.0;
  const LinearPower power(lcdm(), 0.96, 0.8);
  const double growth = lcdm().growth_factor(a);
  const int shells = n / 2;  // |m| rounded, 1 .. N/2 − 1 inside the Nyquist sphere
  std::vector<double> sum(static_cast<std::size_t>(shells), 0.0), pairs(static_cast<std::size_t>(shells), 0.0);
  const std::uint64_t seeds[3] = {1, 2, 3};
  for (std::uint64_t seed : seeds) {
    IcOptions o;
    o.n = n;
    o.box_mpc_h = box;
    o.seed = seed;
    o.scale_factor = a;
    const IcField f = gaussian_random_field(power, o, MPI_COMM_WORLD);
    const auto c = spectrum(gather(f.delta, MPI_COMM_WORLD), n);
    for (int iz = 0; iz < n; ++iz)
      for (int iy = 0; iy < n; ++iy)
        for (int ix = 0; ix <= n / 2; ++ix) {
          const std::int64_t mx = ix, my = signed_m(iy, n), mz = signed_m(iz, n);
          // one member per pair: mx > 0, or in the mx = 0 plane the one with (mz, my) "positive"
          if (mx == 0 && !(mz > 0 || (mz == 0 && my > 0))) continue;
          const double m = std::sqrt(double(mx * mx + my * my + mz * mz));
          const auto shell = static_cast<int>(std::lround(m));
          if (shell < 1 || shell >= shells || 2 * mx == n || 2 * std::abs(my) == n || 2 * std::abs(mz) == n) continue;
          const double expected = power(2.0 * kPi * m / box) * growth * growth / (box * box * box);
          const std::size_t at = (static_cast<std::size_t>(iz) * n + iy) * (n / 2 + 1) + ix;
          sum[static_cast<std::size_t>(shell)] += std::norm(c[at]) / expected;
          pairs[static_cast<std::size_t>(shell)] += 1.0;
        }
  }
  double worst_sigma = 0.0, worst_ratio = 1.0;
  for (int s = 1; s < shells; ++s) {
    const auto u = static_cast<std::size_t>(s);
    ASSERT_GT(pairs[u], 0.0);
    const double ratio = sum[u] / pairs[u];
    const double sigma = 1.0 / std::sqrt(pairs[u]);
    EXPECT_LT(std::abs(ratio - 1.0), 4.0 * sigma) << "shell |m| = " << s << " of " << pairs[u] << " pairs";
    if (std::abs(ratio - 1.0) / sigma > worst_sigma) {
      worst_sigma = std::abs(ratio - 1.0) / sigma;
      worst_ratio = ratio;
    }
  }
  if (world_rank() == 0)
    std::printf("[ P(k) ] 64^3, 3 seeds: worst shell ratio %.4f (%.2f sigma)\n", worst_ratio, worst_sigma);
}

// Fixed amplitudes: every kept mode has |δ_m|² = P(k) D(a)²/L³ exactly (to round-off), with the
// phase of the random field. Inverted phases: δ and the first-order displacement change sign, the
// second-order displacement (quadratic in δ) does not.
TEST(InitialConditions, FixedAmplitudesAndInvertedPhases) {
  const int n = 32;
  const double box = 100.0, a = 1.0 / 51.0;
  const LinearPower power(lcdm(), 1.0, 0.9);
  const double growth = lcdm().growth_factor(a);
  IcOptions o;
  o.n = n;
  o.box_mpc_h = box;
  o.scale_factor = a;
  o.lpt_order = 2;
  const IcField random = gaussian_random_field(power, o, MPI_COMM_WORLD);
  o.fixed_amplitude = true;
  const IcField fixed = gaussian_random_field(power, o, MPI_COMM_WORLD);
  o.inverted = true;
  const IcField inverted = gaussian_random_field(power, o, MPI_COMM_WORLD);
  const auto c_random = spectrum(gather(random.delta, MPI_COMM_WORLD), n);
  const auto c_fixed = spectrum(gather(fixed.delta, MPI_COMM_WORLD), n);
  double worst_amplitude = 0.0, worst_phase = 0.0;
  int modes = 0;
  for (int iz = 0; iz < n; ++iz)
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix <= n / 2; ++ix) {
        const std::int64_t mx = ix, my = signed_m(iy, n), mz = signed_m(iz, n);
        if ((mx == 0 && my == 0 && mz == 0) || 2 * mx == n || 2 * std::abs(my) == n || 2 * std::abs(mz) == n) continue;
        const double m = std::sqrt(double(mx * mx + my * my + mz * mz));
        const double expected = power(2.0 * kPi * m / box) * growth * growth / (box * box * box);
        const std::size_t at = (static_cast<std::size_t>(iz) * n + iy) * (n / 2 + 1) + ix;
        worst_amplitude = std::max(worst_amplitude, std::abs(std::norm(c_fixed[at]) / expected - 1.0));
        worst_phase = std::max(worst_phase, std::abs(std::arg(c_fixed[at] / c_random[at])));
        ++modes;
      }
  double worst_delta = 0.0, worst_psi1 = 0.0, worst_psi2 = 0.0, scale = 0.0;
  for (std::size_t c = 0; c < fixed.size(); ++c) {
    scale = std::max(scale, std::abs(fixed.delta[c]));
    worst_delta = std::max(worst_delta, std::abs(fixed.delta[c] + inverted.delta[c]));
    for (std::size_t d = 0; d < 3; ++d) {
      worst_psi1 = std::max(worst_psi1, std::abs(fixed.psi1[d][c] + inverted.psi1[d][c]));
      worst_psi2 = std::max(worst_psi2, std::abs(fixed.psi2[d][c] - inverted.psi2[d][c]));
    }
  }
  if (world_rank() == 0)
    std::printf("[ fixed/inverted ] %d modes: |delta|^2/P - 1 <= %.1e, phase change <= %.1e; inversion %.1e %.1e %.1e\n",
                modes, worst_amplitude, worst_phase, worst_delta, worst_psi1, worst_psi2);
  EXPECT_LE(worst_amplitude, 1e-10);
  EXPECT_LE(worst_phase, 1e-10);
  EXPECT_LE(worst_delta, 1e-14 * scale);
  EXPECT_LE(worst_psi1, 1e-14);
  EXPECT_LE(worst_psi2, 1e-16);
}

// The Gaussians of the hash have mean 0 and variance 1 (1e5 draws: 4σ = 0.013 and 0.018).
TEST(InitialConditions, ModeGaussiansAreUnitNormal) {
  double s1 = 0, s2 = 0, cross = 0;
  const int count = 100000;
  for (int i = 0; i < count; ++i) {
    const auto g = mode_gaussians(7, i % 97, (i / 97) % 101, i / 9797);
    s1 += g[0] + g[1];
    s2 += g[0] * g[0] + g[1] * g[1];
    cross += g[0] * g[1];
  }
  EXPECT_NEAR(s1 / (2 * count), 0.0, 4.0 / std::sqrt(2.0 * count));
  EXPECT_NEAR(s2 / (2 * count), 1.0, 4.0 * std::sqrt(2.0) / std::sqrt(2.0 * count));
  EXPECT_NEAR(cross / count, 0.0, 4.0 / std::sqrt(double(count)));
}

// (b) −∇·ψ1 (spectral) = δ to round-off, mode by mode; (the 2LPT field is divergence-consistent too:
// −∇·ψ2 = −(D2/D1²) S is checked in the plane-wave test).
TEST(InitialConditions, DisplacementDivergenceIsDelta) {
  const int n = 32;
  IcOptions o;
  o.n = n;
  o.box_mpc_h = 100.0;
  o.seed = 42;
  o.scale_factor = 0.02;
  const IcField f = gaussian_random_field(LinearPower(lcdm(), 1.0, 0.9), o, MPI_COMM_WORLD);
  const auto d = spectrum(gather(f.delta, MPI_COMM_WORLD), n);
  std::array<std::vector<std::complex<double>>, 3> p;
  for (int c = 0; c < 3; ++c)
    p[static_cast<std::size_t>(c)] = spectrum(gather(f.psi1[static_cast<std::size_t>(c)], MPI_COMM_WORLD), n);
  double worst = 0, scale = 0;
  for (int iz = 0; iz < n; ++iz)
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix <= n / 2; ++ix) {
        const std::size_t at = (static_cast<std::size_t>(iz) * n + iy) * (n / 2 + 1) + ix;
        const double m[3] = {double(signed_m(ix, n)), double(signed_m(iy, n)), double(signed_m(iz, n))};
        std::complex<double> div = 0;
        for (int c = 0; c < 3; ++c) div += std::complex<double>(0, 2 * kPi * m[c]) * p[static_cast<std::size_t>(c)][at];
        worst = std::max(worst, std::abs(-div - d[at]));
        scale = std::max(scale, std::abs(d[at]));
      }
  EXPECT_GT(scale, 0.0);
  EXPECT_LT(worst, 1e-12 * scale);
  // The mean of δ is zero (the m = 0 mode) and the field is not trivially small.
  EXPECT_LT(std::abs(d[0]), 1e-15);
  if (world_rank() == 0) std::printf("[ div ] max |-div psi - delta|_k / max |delta_k| = %.2e\n", worst / scale);
}

// (c) The same bits on 1, 2, 3 and 4 ranks (groups of the world communicator), 2LPT included, on
// a grid not divisible by 3 or 4 (uneven slabs).
TEST(InitialConditions, BitIdenticalOnAnyRankCount) {
  // n = 3 on 4 ranks leaves ranks without planes.
  for (const std::int64_t n : {std::int64_t{30}, std::int64_t{3}}) {
    IcOptions o;
    o.n = n;
    o.box_mpc_h = 64.0;
    o.seed = 2026;
    o.scale_factor = 0.05;
    o.lpt_order = 2;
    const LinearPower power(lcdm(), 0.96, 0.8);
    const IcField reference = gaussian_random_field(power, o, MPI_COMM_SELF);
    auto fields = [](const IcField& f) {
      std::vector<const std::vector<double>*> v{&f.delta};
      for (int d = 0; d < 3; ++d) v.push_back(&f.psi1[static_cast<std::size_t>(d)]);
      for (int d = 0; d < 3; ++d) v.push_back(&f.psi2[static_cast<std::size_t>(d)]);
      return v;
    };
    int world = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &world);
    int compared = 0;
    for (int group = 1; group <= 4; ++group) {
      if (group > world) break;
      MPI_Comm comm;
      MPI_Comm_split(MPI_COMM_WORLD, world_rank() / group, world_rank(), &comm);
      const IcField f = gaussian_random_field(power, o, comm);
      const auto mine = fields(f), ref = fields(reference);
      for (std::size_t q = 0; q < mine.size(); ++q) {
        const std::vector<double> all = gather(*mine[q], comm);
        ASSERT_EQ(all.size(), ref[q]->size());
        EXPECT_EQ(std::memcmp(all.data(), ref[q]->data(), all.size() * sizeof(double)), 0)
            << "field " << q << " on a group of " << group << " ranks";
      }
      EXPECT_EQ(f.velocity_factor1, reference.velocity_factor1);
      EXPECT_EQ(f.velocity_factor2, reference.velocity_factor2);
      ++compared;
      MPI_Comm_free(&comm);
    }
    if (world_rank() == 0)
      std::printf("[ ranks ] %lld^3 2LPT field bit-identical on groups of 1..%d ranks\n", static_cast<long long>(n),
                  compared);
  }
}

// sphere_cut zeroes every mode with |m| >= N/2 and keeps the others (the default keeps the cube).
TEST(InitialConditions, SphereCut) {
  const int n = 16;
  for (bool sphere : {false, true}) {
    IcOptions o;
    o.n = n;
    o.seed = 5;
    o.scale_factor = 0.5;
    o.sphere_cut = sphere;
    const IcField f = gaussian_random_field(LinearPower(lcdm(), 1.0, 0.8), o, MPI_COMM_WORLD);
    const auto c = spectrum(gather(f.delta, MPI_COMM_WORLD), n);
    double outside = 0, inside = 1e300, largest = 0;
    for (int iz = 0; iz < n; ++iz)
      for (int iy = 0; iy < n; ++iy)
        for (int ix = 0; ix <= n / 2; ++ix) {
          const std::int64_t m[3] = {ix, signed_m(iy, n), signed_m(iz, n)};
          if (2 * m[0] == n || 2 * std::abs(m[1]) == n || 2 * std::abs(m[2]) == n || (ix == 0 && iy == 0 && iz == 0))
            continue;  // zero in both (checked through the P(k) and divergence tests)
          const double a = std::abs(c[(static_cast<std::size_t>(iz) * n + iy) * (n / 2 + 1) + ix]);
          if (4 * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) >= n * n)
            outside = std::max(outside, a);
          else
            inside = std::min(inside, a);
          largest = std::max(largest, a);
        }
    EXPECT_GT(inside, 0.0);
    if (sphere) {
      EXPECT_LT(outside, 1e-13 * largest);
    } else {
      EXPECT_GT(outside, 0.0);
    }
  }
}

// (d) 2LPT. δ = A cos(2π x) alone: S = 0, so ψ2 = 0. δ = A cos(k1 x) + B cos(k2 y) (k1 = 2π,
// k2 = 4π): φ1 = −A cos(k1x)/k1² − B cos(k2y)/k2², φ1,xx φ1,yy = AB cos(k1x) cos(k2y) = S (the only
// non-zero term), φ2 = −S/(k1² + k2²), and ψ2 = (D2/D1²) ∇φ2 with D2/D1² = −(3/7) Ω_m(a)^(−1/143):
//   ψ2x = −c AB k1 sin(k1x) cos(k2y)/K²,  ψ2y = −c AB k2 cos(k1x) sin(k2y)/K²,  c = (3/7) Ω_m^(−1/143).
// At the peak (0, 0), −∇·ψ2 = c AB > 0: second order speeds up the collapse of an overdensity.
TEST(InitialConditions, SecondOrderPlaneWaves) {
  const int n = 16;
  const Cosmology model = lcdm();
  IcOptions o;
  o.n = n;
  o.scale_factor = 0.1;
  o.lpt_order = 2;
  o.hubble0 = 1.3;
  const double A = 0.3, B = 0.2;
  auto run = [&](bool second) {
    return lpt_fields(
        model, o,
        [&](std::int64_t mx, std::int64_t my, std::int64_t mz) {
          if (mx == 1 && my == 0 && mz == 0) return std::complex<double>(A / 2, 0);
          if (second && mx == 0 && my == 2 && mz == 0) return std::complex<double>(B / 2, 0);
          return std::complex<double>(0, 0);
        },
        MPI_COMM_WORLD);
  };
  const double c = 3.0 / 7.0 * std::pow(model.omega_m_at(o.scale_factor), -1.0 / 143.0);
  const double k1 = 2 * kPi, k2 = 4 * kPi, K2 = k1 * k1 + k2 * k2;
  {
    const IcField f = run(false);
    double worst1 = 0, worst2 = 0;
    for (std::int64_t kk = 0; kk < f.z_count; ++kk)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const auto at = static_cast<std::size_t>((kk * n + j) * n + i);
          const double x = double(i) / n;
          worst1 = std::max(worst1, std::abs(f.psi1[0][at] + A * std::sin(k1 * x) / k1));
          worst1 = std::max({worst1, std::abs(f.psi1[1][at]), std::abs(f.psi1[2][at])});
          worst1 = std::max(worst1, std::abs(f.delta[at] - A * std::cos(k1 * x)));
          for (int d = 0; d < 3; ++d) worst2 = std::max(worst2, std::abs(f.psi2[static_cast<std::size_t>(d)][at]));
        }
    EXPECT_LT(worst1, 1e-15);
    EXPECT_LT(worst2, 1e-17);
  }
  const IcField f = run(true);
  double worst = 0;
  for (std::int64_t kk = 0; kk < f.z_count; ++kk)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const auto at = static_cast<std::size_t>((kk * n + j) * n + i);
        const double x = double(i) / n, y = double(j) / n;
        const double px = -c * A * B * k1 * std::sin(k1 * x) * std::cos(k2 * y) / K2;
        const double py = -c * A * B * k2 * std::cos(k1 * x) * std::sin(k2 * y) / K2;
        worst = std::max({worst, std::abs(f.psi2[0][at] - px), std::abs(f.psi2[1][at] - py), std::abs(f.psi2[2][at])});
      }
  const double scale = c * A * B * k2 / K2;
  EXPECT_LT(worst, 1e-13 * scale);
  // −∇·ψ2 at the peak = c A B (the analytic fields' divergence: c AB (k1² + k2²)/K² cos cos).
  EXPECT_GT(c * A * B * (k1 * k1 + k2 * k2) / K2, 0.0);
  // Velocity factors: v = a H f ψ, f1 = growth_rate, f2 = 2 Ω_m^(6/11).
  const double a = o.scale_factor, aHe = o.hubble0 * a * model.E(a);
  EXPECT_DOUBLE_EQ(f.velocity_factor1, aHe * model.growth_rate(a));
  EXPECT_DOUBLE_EQ(f.velocity_factor2, aHe * 2.0 * std::pow(model.omega_m_at(a), 6.0 / 11.0));
  if (world_rank() == 0) std::printf("[ 2LPT ] two waves: max |psi2 - analytic| / scale = %.2e\n", worst / scale);
}

// The sign and factor of 2LPT, independently of the formula above: at the peak q = 0 of
// δ1 = A cos(k1 x) + B cos(k2 y) in Einstein–de Sitter, the Lagrangian density 1/det(I + ∂ψ/∂q)
// with ψ = ψ1 + ψ2 must agree to second order with Eulerian perturbation theory, whose F2 kernel
// gives δ2 = (5/7) δ1² + ∂_iδ1 ∂_i∇⁻²δ1 + (2/7)(∂_i∂_j∇⁻²δ1)² = A² + B² + (10/7) AB at the peak.
// (Zel'dovich alone gives AB instead of (10/7) AB: ψ2 supplies (3/7) AB, i.e. D2 = −(3/7) D1².)
TEST(InitialConditions, SecondOrderMatchesEulerianPerturbationTheory) {
  const int n = 16;
  const Cosmology eds(1.0, 0.0, 0.0, 0.7);
  IcOptions o;
  o.n = n;
  o.scale_factor = 0.02;
  o.lpt_order = 2;
  const double A = 1e-4, B = 1.5e-4;
  const IcField f = lpt_fields(
      eds, o,
      [&](std::int64_t mx, std::int64_t my, std::int64_t mz) {
        if (mx == 1 && my == 0 && mz == 0) return std::complex<double>(A / 2, 0);
        if (mx == 0 && my == 2 && mz == 0) return std::complex<double>(B / 2, 0);
        return std::complex<double>(0, 0);
      },
      MPI_COMM_WORLD);
  // ∂ψ_d/∂q_e at q = 0, spectrally: Σ_m i k_e c_m (half spectrum, conjugate pairs counted twice).
  auto jacobian = [&](bool second) {
    std::array<std::array<double, 3>, 3> j{};
    for (int d = 0; d < 3; ++d) {
      std::vector<double> field(f.size());
      for (std::size_t c = 0; c < f.size(); ++c)
        field[c] = f.psi1[static_cast<std::size_t>(d)][c] + (second ? f.psi2[static_cast<std::size_t>(d)][c] : 0.0);
      const auto c = spectrum(gather(field, MPI_COMM_WORLD), n);
      for (int iz = 0; iz < n; ++iz)
        for (int iy = 0; iy < n; ++iy)
          for (int ix = 0; ix <= n / 2; ++ix) {
            const double w = (ix == 0 || 2 * ix == n) ? 1.0 : 2.0;
            const double m[3] = {double(ix), double(signed_m(iy, n)), double(signed_m(iz, n))};
            const auto v = c[(static_cast<std::size_t>(iz) * n + iy) * (n / 2 + 1) + ix];
            for (int e = 0; e < 3; ++e)
              j[static_cast<std::size_t>(d)][static_cast<std::size_t>(e)] +=
                  w * (std::complex<double>(0, 2 * kPi * m[e]) * v).real();
          }
    }
    for (int d = 0; d < 3; ++d) j[static_cast<std::size_t>(d)][static_cast<std::size_t>(d)] += 1.0;
    const double det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1]) -
                       j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0]) +
                       j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
    return 1.0 / det - 1.0;
  };
  const double eulerian = (A + B) + A * A + B * B + (10.0 / 7.0) * A * B;
  const double third = 2.0 * std::pow(A + B, 3);  // bound of the O(δ³) terms (3LPT and the expansion of 1/det)
  const double lpt2 = jacobian(true), lpt1 = jacobian(false);
  EXPECT_NEAR(lpt2, eulerian, third);
  // Zel'dovich misses (3/7) AB = 6.4e-9, far above the third-order terms (~1.6e-11).
  EXPECT_NEAR(lpt1, eulerian - (3.0 / 7.0) * A * B, third);
  EXPECT_GT(std::abs(lpt1 - eulerian), 10.0 * third);
  // Einstein–de Sitter: f1 = 1, f2 = 2.
  EXPECT_NEAR(f.velocity_factor2 / f.velocity_factor1, 2.0, 1e-12);
  if (world_rank() == 0)
    std::printf("[ 2LPT ] EdS peak density: 2LPT - Eulerian PT = %.2e, Zel'dovich - Eulerian = %.2e (3/7 AB = %.2e)\n",
                lpt2 - eulerian, lpt1 - eulerian, 3.0 / 7.0 * A * B);
}

TEST(InitialConditions, RejectsBadOptions) {
  IcOptions o;
  o.n = 1;
  EXPECT_THROW(lpt_fields(
                   lcdm(), o, [](auto, auto, auto) { return std::complex<double>(); }, MPI_COMM_WORLD),
               InputError);
  o.n = 8;
  o.lpt_order = 3;
  EXPECT_THROW(lpt_fields(
                   lcdm(), o, [](auto, auto, auto) { return std::complex<double>(); }, MPI_COMM_WORLD),
               InputError);
}

// (e) The generator on a 16³ root of 8³ patches.
class CosmologicalBoxSetup : public ::testing::Test {
 protected:
  static constexpr int kN = 16;
  Params params(bool gas) {
    const std::string text = std::string(R"(
[problem]
name = "cosmological_box"
[problem.cosmological_box]
seed = 99
sigma8 = 0.9
lpt_order = 2
[domain]
root_dims = [16, 16, 16]
[gravity]
enabled = true
gas = )") + (gas ? "true" : "false") +
                             R"(
[particles]
enabled = true
[cosmology]
enabled = true
box_size = 50.0
initial_redshift = 50.0
)";
    return Params::parse(text, "test.toml", build_schema());
  }
};

TEST_F(CosmologicalBoxSetup, MassIdsPositionsVelocities) {
  for (bool gas : {true, false}) {
    const Params p = params(gas);
    Geometry g;
    g.root_dims = {kN, kN, kN};
    const Comm comm = Comm::world();
    Hierarchy h(g, 2, {{"density", -1}}, 1, tile_box(g.root_box(), 8, 4), comm);
    const Level& root = h.level(0);
    const Cosmology model = lcdm();
    const CosmologyContext cc{model, code_units(model, 50.0), 50.0, 1.0 / 51.0, 0.6};
    const ProblemContext ctx{p, g, 5.0 / 3.0, &cc};
    auto problem = ProblemRegistry::instance().find("cosmological_box")->create(ctx);
    EXPECT_FALSE(problem->samples_refined_levels());
    EXPECT_TRUE(problem->distributed_particles());
    problem->prepare(root, comm);

    // The reference field, made independently on the same ranks and gathered.
    IcOptions o;
    o.n = kN;
    o.box_mpc_h = 50.0;
    o.seed = 99;
    o.scale_factor = 1.0 / 51.0;
    o.lpt_order = 2;
    o.hubble0 = cc.units.hubble0;
    const IcField f = gaussian_random_field(LinearPower(model, 1.0, 0.9), o, comm.raw());
    std::vector<double> delta = gather(f.delta, comm.raw());
    std::array<std::vector<double>, 3> disp, vel;
    for (int d = 0; d < 3; ++d) {
      std::vector<double> a(f.size()), b(f.size());
      for (std::size_t c = 0; c < f.size(); ++c) {
        a[c] = f.displacement(d, c);
        b[c] = f.velocity(d, c);
      }
      disp[static_cast<std::size_t>(d)] = gather(a, comm.raw());
      vel[static_cast<std::size_t>(d)] = gather(b, comm.raw());
    }

    const double fb = 0.04 / 0.3, dx = 1.0 / kN, dv = dx * dx * dx;
    const double energy = cc.units.internal_energy(2.7255 * 201.0 * std::pow(51.0 / 201.0, 2), 5.0 / 3.0, 0.6);
    std::vector<double> patch_mass(static_cast<std::size_t>(root.num_patches()), 0.0);
    double worst_state = 0;
    for (int q : root.local_patches())
      for_each_cell(root.box(q), [&](Index i, Index j, Index k) {
        const GasState s = problem->state({root.centre(0, i), root.centre(1, j), root.centre(2, k)}, {dx, dx, dx});
        const auto at = static_cast<std::size_t>(i + kN * (j + kN * k));
        const double rho = gas ? fb * (1.0 + delta[at]) : fb;
        worst_state = std::max(worst_state, std::abs(s.density - rho));
        worst_state = std::max(worst_state, std::abs(s.pressure - (2.0 / 3.0) * rho * energy) / (rho * energy));
        for (int d = 0; d < 3; ++d)
          worst_state = std::max(worst_state, std::abs(s.velocity[static_cast<std::size_t>(d)] -
                                                       (gas ? vel[static_cast<std::size_t>(d)][at] : 0.0)));
        patch_mass[static_cast<std::size_t>(q)] += s.density * dv;
      });
    EXPECT_LT(worst_state, 1e-14);
    comm.gather_per_patch(patch_mass, root.owner());
    double gas_mass = 0;
    for (double m : patch_mass) gas_mass += m;

    std::vector<ParticleInit> mine;
    problem->local_particles(mine);
    double particle_mass = 0, worst_position = 0, worst_velocity = 0;
    std::vector<std::int64_t> ids;
    bool inside = true;
    for (const ParticleInit& q : mine) {
      particle_mass += q.mass;
      ids.push_back(q.id);
      const auto at = static_cast<std::size_t>(q.id);
      const Index c[3] = {q.id % kN, (q.id / kN) % kN, q.id / (kN * kN)};
      for (int d = 0; d < 3; ++d) {
        const auto e = static_cast<std::size_t>(d);
        inside = inside && q.position[e] >= 0.0 && q.position[e] < 1.0;
        double shift = q.position[e] - (double(c[d]) + 0.5) * dx;
        shift -= std::round(shift);  // minimum image
        worst_position = std::max(worst_position, std::abs(shift - disp[e][at]));
        worst_velocity = std::max(worst_velocity, std::abs(q.velocity[e] - vel[e][at]));
      }
    }
    EXPECT_TRUE(inside);
    EXPECT_LT(worst_position, 1e-15);
    EXPECT_EQ(worst_velocity, 0.0);
    particle_mass = comm.sum(particle_mass);
    const double total = gas ? gas_mass + particle_mass : particle_mass;
    EXPECT_NEAR(total, 1.0, 1e-13) << "gas " << gas_mass << " particles " << particle_mass;
    if (!gas) {
      EXPECT_NEAR(gas_mass, fb, 1e-13);
    }
    std::vector<std::int64_t> all = comm.all_gather(ids);
    std::sort(all.begin(), all.end());
    ASSERT_EQ(all.size(), std::size_t(kN) * kN * kN);
    for (std::size_t i = 0; i < all.size(); ++i) ASSERT_EQ(all[i], std::int64_t(i));
    // The displacements are not trivially zero: rms ~ a fraction of a cell at z = 50.
    double rms = 0;
    for (double v : disp[0]) rms += v * v;
    rms = std::sqrt(rms / double(disp[0].size()));
    EXPECT_GT(rms, 1e-3 * dx);
    if (world_rank() == 0 && gas)
      std::printf("[ box ] 16^3: gas %.15f + particles %.15f = 1 %+.1e; rms displacement %.3f cells\n", gas_mass,
                  particle_mass, gas_mass + particle_mass - 1.0, rms / dx);
  }
}

TEST_F(CosmologicalBoxSetup, NeedsCosmology) {
  const Params p = params(true);
  Geometry g;
  g.root_dims = {kN, kN, kN};
  const ProblemContext ctx{p, g, 5.0 / 3.0, nullptr};
  EXPECT_THROW(ProblemRegistry::instance().find("cosmological_box")->create(ctx), InputError);
  Geometry flat;
  flat.root_dims = {kN, kN, 1};
  const Cosmology model = lcdm();
  const CosmologyContext cc{model, code_units(model, 50.0), 50.0, 1.0 / 51.0, 0.6};
  const ProblemContext ctx2{p, flat, 5.0 / 3.0, &cc};
  EXPECT_THROW(ProblemRegistry::instance().find("cosmological_box")->create(ctx2), InputError);
}

}  // namespace

namespace {

// The parameter files of problems/cosmology validate and set up the generator (the key
// amr.criteria.overdensity.particles is dropped while the schema does not know it yet).
TEST(CosmologyParameterFiles, ValidateAndSetUp) {
  const std::string dir = std::string(STRATA_SOURCE_DIR) + "/problems/cosmology/";
  const ParamSchema schema = build_schema();
  const bool dm_key = schema.find("amr.criteria.overdensity.particles") != nullptr;
  int files = 0;
  for (const char* name : {"dm_only64.toml", "box32.toml", "box64.toml", "amr_cosmology.toml"}) {
    std::ifstream in(dir + name);
    ASSERT_TRUE(in.good()) << name;
    std::string text, header;
    bool opening = true;
    for (std::string line; std::getline(in, line);) {
      if (opening && line.rfind("#", 0) == 0)
        header += line;
      else
        opening = false;
      if (!dm_key && line.find("overdensity.particles") != std::string::npos) continue;
      text += line + "\n";
    }
    EXPECT_TRUE(std::regex_search(header, std::regex("(19|20)[0-9][0-9]"))) << name << " cites no source";
    const Params p = Params::parse(text, name, schema);
    EXPECT_EQ(p.get_string("problem.name"), "cosmological_box");
    EXPECT_TRUE(p.get_bool("cosmology.enabled") && p.get_bool("gravity.enabled") && p.get_bool("particles.enabled"));
    const auto dims = p.get_int_list("domain.root_dims");
    Geometry g;
    g.root_dims = {dims[0], dims[1], dims[2]};
    const Cosmology model(p.get_real("cosmology.omega_matter"), p.get_real("cosmology.omega_lambda"),
                          p.get_real("cosmology.omega_baryon"), p.get_real("cosmology.hubble"));
    const double box = p.get_real("cosmology.box_size");
    const CosmologyContext cc{model, code_units(model, box), box,
                              1.0 / (1.0 + p.get_real("cosmology.initial_redshift")),
                              p.get_real("cosmology.mean_molecular_weight")};
    const ProblemContext ctx{p, g, p.get_real("hydro.gamma"), &cc};
    EXPECT_NO_THROW(ProblemRegistry::instance().find("cosmological_box")->create(ctx)) << name;
    ++files;
  }
  EXPECT_EQ(files, 4);
}

}  // namespace
