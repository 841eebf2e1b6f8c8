// Galilean invariance, measured (issue 20 §4): Sod and the Kelvin–Helmholtz problem of kh2d.toml
// with a uniform boost along x of 1, 5 and 20 sound speeds, against the unboosted run in the
// moving frame. The same set-ups as tools/galilean.py (docs/accuracy.md has its table); the limits
// are the values measured at the commit that added this file plus 3%.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "run_problem.hpp"

using namespace strata;

namespace {

constexpr double kMargin = 1.03;  // limit = measured × 1.03
const hydro::Prim kLeft{1.0, 0.0, 0.0, 0.0, 1.0};
const hydro::Prim kRight{0.125, 0.0, 0.0, 0.0, 0.1};

std::string real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Density of the root level as one array indexed [j * nx + i] (serial test).
std::vector<double> root_density(const Simulation& sim, Index nx, Index ny) {
  std::vector<double> rho(static_cast<std::size_t>(nx * ny), 0.0);
  const Level& level = sim.root();
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      rho[static_cast<std::size_t>(j * nx + i)] = level.data(p)(hydro::kDensity, i, j, k);
    });
  return rho;
}

// Sod at N = 256 cells per unit length, PPM + HLLC, t = 0.2, with both states moving at U = s / (t N)
// (s = round(M c_L t N), c_L = √1.4): the pattern moves by exactly s cells; the tube is [0, 1 + s/N]
// rounded up to the blocking factor. Returns L1(density) against the unboosted run's cells (ref) and
// against the exact solution, over the unboosted run's window.
struct SodResult {
  double l1_unboosted, l1_exact;
  std::vector<double> window;
};
SodResult boosted_sod(double mach, const std::vector<double>* ref) {
  const int n = 256;
  const double t = 0.2;
  const int s = static_cast<int>(std::lround(mach * std::sqrt(1.4) * t * n));
  const double u = s / (t * n);
  const int total = (n + s + 3) / 4 * 4;
  auto sim = test::run_problem("problems/hydro/sod.toml",
                               {"domain.root_dims=[" + std::to_string(total) + ",1,1]",
                                "domain.hi=[" + real(double(total) / n) + ",1.0,1.0]",
                                "problem.shock_tube.left=[1.0," + real(u) + ",1.0]",
                                "problem.shock_tube.right=[0.125," + real(u) + ",0.1]"},
                               "galilean_sod");
  const auto rho = root_density(*sim, total, 1);
  const hydro::StarState star = hydro::exact_star(kLeft, kRight, 1.4);
  SodResult r{0, 0, std::vector<double>(rho.begin() + s, rho.begin() + s + n)};
  for (int i = 0; i < n; ++i) {
    const double x = (i + 0.5) / n;
    r.l1_exact += std::fabs(r.window[i] - hydro::exact_sample(kLeft, kRight, 1.4, star, (x - 0.5) / t).density) / n;
    if (ref) r.l1_unboosted += std::fabs(r.window[i] - (*ref)[i]) / n;
  }
  return r;
}

// Kelvin–Helmholtz (kh2d.toml) at 64², both streams boosted by U = q / (0.25 N) (q even, closest to
// M c × 0.25 N, c = √(γ p / ρ_outer)). The mode amplitude of McNally, Lyra & Passy (2012, eq. 10–13)
// at t = 0, 0.25, …, 1.5 (the run lands on these times), and the density at t = 1.5 shifted back.
struct KhResult {
  std::vector<double> modes;
  std::vector<double> density;  // at t = 1.5, moved back by U t
};
KhResult boosted_kh(double mach) {
  const int n = 64;
  const double c = std::sqrt(5.0 / 3.0 * 2.5);
  const long q = 2 * std::lround(mach * c * 0.25 * n / 2.0);
  const double u = q / (0.25 * n);
  std::string times = "output.times=[";
  for (int k = 0; k <= 6; ++k) times += real(0.25 * k) + (k < 6 ? "," : "]");
  Params params = load_parameters(
      test::problem_path("problems/hydro/kh2d.toml"),
      {"domain.root_dims=[" + std::to_string(n) + "," + std::to_string(n) + ",1]",
       "problem.kelvin_helmholtz.velocity=[" + real(0.5 + u) + "," + real(-0.5 + u) + "]", times,
       "output.dir=\"" + test::temp_output("galilean_kh") + "\"", "output.progress_interval=0"});
  Simulation sim(params, Comm::world());
  const double pi = std::acos(-1.0);
  auto mode = [&] {
    double s = 0, co = 0, d = 0;
    const Level& level = sim.root();
    for (int p : level.local_patches())
      for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
        const FieldSet& f = level.data(p);
        const double x = (i + 0.5) / n, y = (j + 0.5) / n;
        const double vy = f(hydro::kMomentumY, i, j, k) / f(hydro::kDensity, i, j, k);
        const double w = y < 0.5 ? std::exp(-4 * pi * std::fabs(y - 0.25)) : std::exp(-4 * pi * std::fabs(0.75 - y));
        s += vy * std::sin(4 * pi * x) * w;
        co += vy * std::cos(4 * pi * x) * w;
        d += w;
      });
    return 2.0 * std::hypot(s / d, co / d);
  };
  KhResult r;
  r.modes.push_back(mode());
  for (int k = 1; k <= 6; ++k) {
    while (sim.time() < 0.25 * k) sim.step();
    r.modes.push_back(mode());
  }
  const auto rho = root_density(sim, n, n);
  const long shift = std::lround(u * 1.5 * n);
  r.density.resize(rho.size());
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) r.density[j * n + i] = rho[j * n + static_cast<int>((i + shift) % n)];
  return r;
}

}  // namespace

TEST(Galilean, GivenSodBoostedBy1_5_20SoundSpeeds_ThenTheErrorInTheMovingFrameStaysAtTheMeasuredValues) {
  const SodResult rest = boosted_sod(0.0, nullptr);
  std::printf("Sod N=256 boost 0: L1 vs exact %.4e\n", rest.l1_exact);
  EXPECT_LT(rest.l1_exact, 1.2932e-3 * kMargin);
  // Measured L1(density) against the unboosted run and against the exact solution, per boost, with
  // the flattening's default ramp ω2 = 2 (with CW84's ω2 = 10: unboosted 1.3354e-3; 5.3943e-4 and
  // 1.1093e-3, 1.5041e-3 and 2.6814e-3, 2.7272e-3 and 3.8694e-3).
  const struct { double mach, unboosted, exact; } cases[] = {
      {1.0, 5.4287e-4, 1.0599e-3}, {5.0, 1.5297e-3, 2.6222e-3}, {20.0, 2.7083e-3, 3.8221e-3}};
  for (const auto& c : cases) {
    const SodResult r = boosted_sod(c.mach, &rest.window);
    std::printf("Sod N=256 boost %g c: L1 vs unboosted %.4e, vs exact %.4e\n", c.mach, r.l1_unboosted, r.l1_exact);
    EXPECT_GT(r.l1_unboosted, 0.0);  // a boost does change the answer (the grid is not Galilean invariant)
    EXPECT_LT(r.l1_unboosted, c.unboosted * kMargin) << "boost " << c.mach;
    EXPECT_LT(r.l1_exact, c.exact * kMargin) << "boost " << c.mach;
  }
}

TEST(Galilean, GivenKelvinHelmholtzBoostedBy1_5_20SoundSpeeds_ThenTheModeGrowthStaysAtTheMeasuredValues) {
  const KhResult rest = boosted_kh(0.0);
  std::printf("KH 64^2 boost 0: mode");
  for (double m : rest.modes) std::printf(" %.4e", m);
  std::printf("\n");
  // The unboosted mode grows from the seed (9.98e-3) to t = 1.5: measured 12.111 times.
  const double growth0 = rest.modes.back() / rest.modes.front();
  std::printf("KH 64^2 boost 0: growth to t = 1.5 %.4f\n", growth0);
  EXPECT_GT(growth0, 12.111 / kMargin);
  // Measured: |mode(t = 1.5) / unboosted − 1| and L1(density) at t = 1.5 against the unboosted run in
  // the moving frame (the boosts are 0.980, 5.02 and 20.02 c: U × 0.25 is a whole, even number of cells).
  const struct { double mach, mode_change, l1; } cases[] = {
      {1.0, 2.082e-3, 1.8792e-3}, {5.0, 1.0636e-2, 4.3411e-3}, {20.0, 3.1424e-2, 5.9059e-3}};
  for (const auto& c : cases) {
    const KhResult r = boosted_kh(c.mach);
    double l1 = 0;
    for (std::size_t i = 0; i < r.density.size(); ++i) l1 += std::fabs(r.density[i] - rest.density[i]);
    l1 /= double(r.density.size());
    const double ratio = r.modes.back() / rest.modes.back();
    std::printf("KH 64^2 boost %g c: mode", c.mach);
    for (double m : r.modes) std::printf(" %.4e", m);
    std::printf("; mode(1.5) / unboosted %.6f; L1(density, t=1.5) vs unboosted %.4e\n", ratio, l1);
    EXPECT_LT(std::fabs(ratio - 1.0), c.mode_change * kMargin) << "boost " << c.mach;
    EXPECT_LT(l1, c.l1 * kMargin) << "boost " << c.mach;
  }
}
