// The Poisson solvers of the gravity layer against analytic potentials: the root FFT solver
// (periodic: a Fourier mode in 1D/2D/3D, isolated: a uniform sphere), the level multigrid solver
// (a Gaussian with analytic Dirichlet ghosts, convergence per iteration, sibling coupling) and the
// finite-difference accelerations.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <vector>

#include "strata/gravity/accel.hpp"
#include "strata/gravity/poisson_fft.hpp"
#include "strata/gravity/poisson_mg.hpp"
#include "strata/mesh/hierarchy.hpp"

using namespace strata;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kRhs = 0;
constexpr int kPhi = 1;

// The measured figures, printed once (rank 0) whatever the rank count.
template <class... Args>
void report(const char* format, Args... args) {
  if (Comm::world().root()) std::printf(format, args...);
}

std::vector<FieldInfo> poisson_fields() { return {{"rhs", -1}, {"phi", -1}}; }

Geometry make_geometry(int dim, Index n, Boundary boundary, double lo = 0.0, double hi = 1.0) {
  Geometry g;
  g.root_dims = {n, dim >= 2 ? n : 1, dim >= 3 ? n : 1};
  for (int d = 0; d < 3; ++d) {
    g.lo[static_cast<std::size_t>(d)] = lo;
    g.hi[static_cast<std::size_t>(d)] = hi;
    g.boundary[static_cast<std::size_t>(d)] = {boundary, boundary};
  }
  return g;
}

std::unique_ptr<Hierarchy> make_hierarchy(const Geometry& g, Index max_patch, Index ghosts = 1,
                                          const Comm& comm = Comm::world()) {
  return std::make_unique<Hierarchy>(g, 2, poisson_fields(), ghosts, tile_box(g.root_box(), max_patch, 4), comm);
}

std::vector<const FieldSet*> const_sets(Level& level) {
  std::vector<const FieldSet*> v;
  for (int p : level.local_patches()) v.push_back(&level.data(p));
  return v;
}
std::vector<FieldSet*> sets(Level& level) {
  std::vector<FieldSet*> v;
  for (int p : level.local_patches()) v.push_back(&level.data(p));
  return v;
}

std::array<double, 3> centre(const Level& level, Index i, Index j, Index k) {
  return {level.centre(0, i), level.centre(1, j), level.centre(2, k)};
}

// Set field `f` on every local patch of `level` (interior, or interior and ghosts) from value(x).
void set_field(Level& level, int f, const std::function<double(const std::array<double, 3>&)>& value,
               bool ghosts = false) {
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    for_each_cell(ghosts ? u.grown() : u.interior(),
                  [&](Index i, Index j, Index k) { u(f, i, j, k) = value(centre(level, i, j, k)); });
  }
}

// max over the level of |a(cell) − b(cell)| and of |b(cell)| (all ranks).
struct MaxPair {
  double diff = 0.0, ref = 0.0;
  double relative() const { return diff / ref; }
};
MaxPair max_difference(
    const Level& level, const std::function<double(const FieldSet&, Index, Index, Index)>& a,
    const std::function<double(const std::array<double, 3>&, const FieldSet&, Index, Index, Index)>& b) {
  MaxPair m;
  for (int p : level.local_patches()) {
    const FieldSet& u = level.data(p);
    for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
      const double ref = b(centre(level, i, j, k), u, i, j, k);
      m.diff = std::max(m.diff, std::abs(a(u, i, j, k) - ref));
      m.ref = std::max(m.ref, std::abs(ref));
    });
  }
  m.diff = level.comm().max(m.diff);
  m.ref = level.comm().max(m.ref);
  return m;
}

// The (2d+1)-point Laplacian of field kPhi at a cell (ghosts filled).
double laplacian(const Level& level, const FieldSet& u, Index i, Index j, Index k) {
  double s = 0.0;
  const Index c[3] = {i, j, k};
  for (int d = 0; d < 3; ++d) {
    if (!level.geometry().active(d)) continue;
    Index lo[3] = {c[0], c[1], c[2]}, hi[3] = {c[0], c[1], c[2]};
    --lo[d];
    ++hi[d];
    s += (u(kPhi, hi[0], hi[1], hi[2]) - 2.0 * u(kPhi, i, j, k) + u(kPhi, lo[0], lo[1], lo[2])) /
         (level.dx(d) * level.dx(d));
  }
  return s;
}

// ---- periodic FFT ------------------------------------------------------------------------------

struct ModeErrors {
  double residual = 0.0;  // max |L_h φ − f| / max |f|
  double error = 0.0;     // max |φ − φ_exact| / max |φ_exact|
};

// φ_exact = Π_d trig(2π m_d x_d): sin(2πx) sin(4πy) cos(2πz) over the active dimensions.
ModeErrors periodic_mode(int dim, Index n) {
  auto h = make_hierarchy(make_geometry(dim, n, Boundary::Periodic), 8);
  Level& root = h->level(0);
  const double k[3] = {2 * kPi, 4 * kPi, 2 * kPi};
  double k2 = 0.0;
  for (int d = 0; d < dim; ++d) k2 += k[d] * k[d];
  auto exact = [&](const std::array<double, 3>& x) {
    double v = std::sin(k[0] * x[0]);
    if (dim >= 2) v *= std::sin(k[1] * x[1]);
    if (dim >= 3) v *= std::cos(k[2] * x[2]);
    return v;
  };
  set_field(root, kRhs, [&](const std::array<double, 3>& x) { return -k2 * exact(x); });
  PoissonFFT fft(root, PoissonFFT::Boundaries::Periodic);
  fft.solve(const_sets(root), kRhs, sets(root), kPhi);
  root.fill_ghosts();
  ModeErrors e;
  e.residual = max_difference(
                   root, [&](const FieldSet& u, Index i, Index j, Index kk) { return laplacian(root, u, i, j, kk); },
                   [&](const std::array<double, 3>&, const FieldSet& u, Index i, Index j, Index kk) {
                     return u(kRhs, i, j, kk);
                   })
                   .relative();
  e.error = max_difference(
                root, [&](const FieldSet& u, Index i, Index j, Index kk) { return u(kPhi, i, j, kk); },
                [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) { return exact(x); })
                .relative();
  return e;
}

class PeriodicFFT : public ::testing::TestWithParam<int> {};

TEST_P(PeriodicFFT, GivenAFourierMode_WhenSolved_ThenTheFiniteDifferenceEquationHoldsAndTheErrorIsSecondOrder) {
  const int dim = GetParam();
  const ModeErrors coarse = periodic_mode(dim, 16);
  const ModeErrors fine = periodic_mode(dim, 32);
  const double order = std::log2(coarse.error / fine.error);
  report("periodic %dD: residual %.2e %.2e, error N=16 %.4e N=32 %.4e, order %.3f\n", dim, coarse.residual,
         fine.residual, coarse.error, fine.error, order);
  EXPECT_LE(coarse.residual, 1e-12);
  EXPECT_LE(fine.residual, 1e-12);
  EXPECT_NEAR(order, 2.0, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Dimensions, PeriodicFFT, ::testing::Values(1, 2, 3));

TEST(PeriodicFFT, GivenAMeanInTheSource_WhenSolved_ThenTheMeanIsIgnoredAndThePotentialHasZeroMean) {
  auto h = make_hierarchy(make_geometry(2, 16, Boundary::Periodic), 8);
  Level& root = h->level(0);
  set_field(root, kRhs, [](const std::array<double, 3>& x) { return 3.0 + std::cos(2 * kPi * x[0]); });
  PoissonFFT fft(root, PoissonFFT::Boundaries::Periodic);
  fft.solve(const_sets(root), kRhs, sets(root), kPhi);
  double sum = 0.0, err = 0.0;
  for (int p : root.local_patches())
    for_each_cell(root.box(p), [&](Index i, Index j, Index k) {
      const FieldSet& u = root.data(p);
      sum += u(kPhi, i, j, k);
      const double dx = root.dx(0), lambda = -(2.0 - 2.0 * std::cos(2 * kPi * dx)) / (dx * dx);
      err = std::max(err, std::abs(u(kPhi, i, j, k) - std::cos(2 * kPi * root.centre(0, i)) / lambda));
    });
  EXPECT_LE(std::abs(root.comm().sum(sum)), 1e-12);
  EXPECT_LE(root.comm().max(err), 1e-14);
}

// The deconvolved Green's function: a product of modes m = (1, 2, 3) on a 16³ grid (k Δx up to
// 1.2) comes back as −f/(|k|² W(k)), W = Π sinc(k_d Δx/2)^p, to round-off: spectral, where the
// discrete Laplacian's answer differs by (kΔx)²/12.
double deconvolved_mode_error(int window_power) {
  const Index n = 16;
  auto h = make_hierarchy(make_geometry(3, n, Boundary::Periodic), 8);
  Level& root = h->level(0);
  const double k[3] = {2 * kPi, 4 * kPi, 6 * kPi};
  const double dx = root.dx(0);
  double w = 1.0;
  for (double kd : k) w *= std::pow(std::sin(0.5 * kd * dx) / (0.5 * kd * dx), window_power);
  const double k2 = k[0] * k[0] + k[1] * k[1] + k[2] * k[2];
  auto mode = [&](const std::array<double, 3>& x) {
    return std::cos(k[0] * x[0]) * std::sin(k[1] * x[1]) * std::cos(k[2] * x[2]);
  };
  set_field(root, kRhs, mode);
  PoissonFFT fft(root, PoissonFFT::Boundaries::Periodic, PoissonFFT::Green::Deconvolved, window_power);
  fft.solve(const_sets(root), kRhs, sets(root), kPhi);
  return max_difference(
             root, [&](const FieldSet& u, Index i, Index j, Index kk) { return u(kPhi, i, j, kk); },
             [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) { return -mode(x) / (k2 * w); })
      .relative();
}

TEST(PeriodicFFT, GivenTheDeconvolvedGreensFunction_WhenAModeIsSolved_ThenItIsMinusFOverKSquaredTimesTheWindow) {
  const double spectral = deconvolved_mode_error(0);
  const double tsc = deconvolved_mode_error(6);
  report("deconvolved Green's function: relative error %.2e (no window), %.2e (TSC window squared)\n", spectral, tsc);
  EXPECT_LE(spectral, 1e-13);
  EXPECT_LE(tsc, 1e-13);
  auto periodic = make_hierarchy(make_geometry(3, 8, Boundary::Outflow), 8);
  EXPECT_THROW(PoissonFFT(periodic->level(0), PoissonFFT::Boundaries::Isolated, PoissonFFT::Green::Deconvolved, 6),
               std::invalid_argument);
}

// The continuous Green's function (ENZO's root choice): a single Fourier mode ρ = A cos(k·x + ψ)
// on a periodic 16³ grid, f = 4πG ρ (G = 1), comes back as φ = −4πG A cos(k·x + ψ)/|k|² at every
// cell to round-off, for any mode: low, mixed-sign, Nyquist-adjacent (m_d = ±7) and the Nyquist
// itself (m = 8, which the phase ψ makes non-zero at the cell centres). The discrete Green's
// function gives the 7-point operator's answer 4πG A cos(k·x + ψ)/λ(k) for the same modes, which
// differs from the continuous one by up to a factor 1/sinc² (2.47 at the Nyquist along an axis).
struct GreenModeErrors {
  double continuous = 0.0;  // max |φ − φ_continuous| / max |φ_continuous|, Green::Continuous
  double discrete = 0.0;    // max |φ − φ_7-point| / max |φ_7-point|, Green::DiscreteLaplacian
  double apart = 0.0;       // max |φ_7-point − φ_continuous| / max |φ_continuous| (the answers differ)
};

GreenModeErrors single_mode(const std::array<int, 3>& m) {
  const Index n = 16;
  auto h = make_hierarchy(make_geometry(3, n, Boundary::Periodic), 8);
  Level& root = h->level(0);
  const double amplitude = 2.5, phase = 0.3, four_pi_g = 4.0 * kPi;
  const double dx = root.dx(0);
  double k2 = 0.0, lambda = 0.0;
  std::array<double, 3> k{};
  for (std::size_t d = 0; d < 3; ++d) {
    k[d] = 2.0 * kPi * m[d];
    k2 += k[d] * k[d];
    lambda -= (2.0 - 2.0 * std::cos(k[d] * dx)) / (dx * dx);
  }
  auto wave = [&](const std::array<double, 3>& x) { return std::cos(k[0] * x[0] + k[1] * x[1] + k[2] * x[2] + phase); };
  auto phi_of = [&](PoissonFFT::Green green) {
    set_field(root, kRhs, [&](const std::array<double, 3>& x) { return four_pi_g * amplitude * wave(x); });
    PoissonFFT fft(root, PoissonFFT::Boundaries::Periodic, green);
    fft.solve(const_sets(root), kRhs, sets(root), kPhi);
  };
  auto error_against = [&](double factor) {
    return max_difference(
               root, [&](const FieldSet& u, Index i, Index j, Index kk) { return u(kPhi, i, j, kk); },
               [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) { return factor * wave(x); })
        .relative();
  };
  const double continuous = -four_pi_g * amplitude / k2, discrete = four_pi_g * amplitude / lambda;
  GreenModeErrors e;
  phi_of(PoissonFFT::Green::Continuous);
  e.continuous = error_against(continuous);
  phi_of(PoissonFFT::Green::DiscreteLaplacian);
  e.discrete = error_against(discrete);
  e.apart = std::abs(discrete - continuous) / std::abs(continuous);
  return e;
}

TEST(PeriodicFFT, GivenTheContinuousGreensFunction_WhenASingleModeIsSolved_ThenItIsMinusFOverKSquaredAtEveryCell) {
  const std::array<std::array<int, 3>, 6> modes = {
      {{1, 0, 0}, {1, 2, 3}, {3, -7, 5}, {7, 7, 7}, {-7, 0, 7}, {8, 0, 0}}};
  for (const auto& m : modes) {
    const GreenModeErrors e = single_mode(m);
    report("continuous Green's function, mode (%d, %d, %d): relative error %.2e; discrete against the 7-point answer "
           "%.2e; the two answers %.3f apart\n",
           m[0], m[1], m[2], e.continuous, e.discrete, e.apart);
    // Round-off: measured up to 1.6e-13 (the Nyquist mode, whose largest cell value is |sin ψ| = 0.30
    // of the amplitude while k·x reaches 50 rad in the reference's cosine); limit 1e-12, 6× that.
    EXPECT_LE(e.continuous, 1e-12) << "mode " << m[0] << " " << m[1] << " " << m[2];
    EXPECT_LE(e.discrete, 1e-12) << "mode " << m[0] << " " << m[1] << " " << m[2];
    // Even the lowest mode's answers differ by (kΔx)²/12 = 0.013: far above round-off, so the two
    // checks above tell the Green's functions apart.
    EXPECT_GE(e.apart, 0.01) << "mode " << m[0] << " " << m[1] << " " << m[2];
  }
  auto open = make_hierarchy(make_geometry(3, 8, Boundary::Outflow), 8);
  EXPECT_THROW(PoissonFFT(open->level(0), PoissonFFT::Boundaries::Isolated, PoissonFFT::Green::Continuous),
               std::invalid_argument);
}

TEST(PoissonFFTSetup, GivenBoundariesThatDoNotMatch_WhenConstructed_ThenItThrows) {
  auto periodic = make_hierarchy(make_geometry(3, 8, Boundary::Periodic), 8);
  EXPECT_THROW(PoissonFFT(periodic->level(0), PoissonFFT::Boundaries::Isolated), std::invalid_argument);
  auto open = make_hierarchy(make_geometry(3, 8, Boundary::Outflow), 8);
  EXPECT_THROW(PoissonFFT(open->level(0), PoissonFFT::Boundaries::Periodic), std::invalid_argument);
}

// ---- isolated FFT ------------------------------------------------------------------------------

// A uniform sphere of mass M = 1 and radius R at the centre of [−1, 1]³ (G = 1, f = 4πρ), its
// density the volume fraction of each cell (sub-sampled in the cells the surface cuts).
struct SphereErrors {
  double max_error = 0.0;  // max |φ − φ_exact| / |φ_exact(0)|
  double l1_error = 0.0;   // mean |φ − φ_exact| / |φ_exact(0)|
};

double sphere_potential(double r, double R) { return r < R ? -(3.0 * R * R - r * r) / (2.0 * R * R * R) : -1.0 / r; }

SphereErrors isolated_sphere(Index n) {
  auto h = make_hierarchy(make_geometry(3, n, Boundary::Outflow, -1.0, 1.0), 16);
  Level& root = h->level(0);
  const double R = 0.5, rho = 1.0 / (4.0 / 3.0 * kPi * R * R * R), dx = root.dx(0);
  // Sub-samples per cell side ∝ 1/Δx: the volume-fraction error (∝ Δx/sub) stays second order.
  const int sub = static_cast<int>(n / 4);
  set_field(root, kRhs, [&](const std::array<double, 3>& x) {
    const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    const double half_diagonal = 0.5 * std::sqrt(3.0) * dx;
    if (r + half_diagonal <= R) return 4.0 * kPi * rho;
    if (r - half_diagonal >= R) return 0.0;
    int inside = 0;
    for (int a = 0; a < sub; ++a)
      for (int b = 0; b < sub; ++b)
        for (int c = 0; c < sub; ++c) {
          const double px = x[0] + ((a + 0.5) / sub - 0.5) * dx, py = x[1] + ((b + 0.5) / sub - 0.5) * dx,
                       pz = x[2] + ((c + 0.5) / sub - 0.5) * dx;
          inside += (px * px + py * py + pz * pz < R * R) ? 1 : 0;
        }
    return 4.0 * kPi * rho * double(inside) / double(sub * sub * sub);
  });
  PoissonFFT fft(root, PoissonFFT::Boundaries::Isolated);
  fft.solve(const_sets(root), kRhs, sets(root), kPhi);
  SphereErrors e;
  double sum = 0.0;
  for (int p : root.local_patches()) {
    const FieldSet& u = root.data(p);
    for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
      const auto x = centre(root, i, j, k);
      const double err =
          std::abs(u(kPhi, i, j, k) - sphere_potential(std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), R));
      e.max_error = std::max(e.max_error, err);
      sum += err;
    });
  }
  const double scale = std::abs(sphere_potential(0.0, R));
  e.max_error = root.comm().max(e.max_error) / scale;
  e.l1_error = root.comm().sum(sum) / double(root.cells()) / scale;
  return e;
}

TEST(IsolatedFFT, GivenAUniformSphere_WhenSolved_ThenThePotentialConvergesToTheAnalyticOne) {
  // The density jump at the surface, sampled as volume fractions with each cell's mass at its
  // centre, leaves a near-constant offset inside the sphere that converges more slowly than
  // second order in the maximum norm (measured ≈ 1.5); the mean error is better than second order.
  // The smooth Gaussian below isolates the solver's own order.
  const SphereErrors coarse = isolated_sphere(32);
  const SphereErrors fine = isolated_sphere(64);
  const double order_max = std::log2(coarse.max_error / fine.max_error);
  const double order_l1 = std::log2(coarse.l1_error / fine.l1_error);
  report("isolated sphere: max error 32^3 %.4e 64^3 %.4e (order %.3f); L1 %.4e %.4e (order %.3f)\n", coarse.max_error,
         fine.max_error, order_max, coarse.l1_error, fine.l1_error, order_l1);
  EXPECT_LE(fine.max_error, 1e-3);
  EXPECT_GE(order_l1, 1.8);
  EXPECT_GE(order_max, 1.4);
}

// The Gaussian of the multigrid tests in free space: smooth, so the maximum error is second order.
TEST(IsolatedFFT, GivenAGaussianInFreeSpace_WhenSolved_ThenTheMaximumErrorIsSecondOrder) {
  double errors[2];
  for (int r = 0; r < 2; ++r) {
    const Index n = r == 0 ? 32 : 64;
    auto h = make_hierarchy(make_geometry(3, n, Boundary::Outflow), 16);
    Level& root = h->level(0);
    const double sigma = 0.1;
    auto rr = [](const std::array<double, 3>& x) {
      return std::sqrt((x[0] - 0.5) * (x[0] - 0.5) + (x[1] - 0.5) * (x[1] - 0.5) + (x[2] - 0.5) * (x[2] - 0.5));
    };
    set_field(root, kRhs, [&](const std::array<double, 3>& x) {
      const double s = rr(x) / sigma;
      return 4.0 * kPi * std::exp(-0.5 * s * s) / std::pow(2.0 * kPi * sigma * sigma, 1.5);
    });
    PoissonFFT fft(root, PoissonFFT::Boundaries::Isolated);
    fft.solve(const_sets(root), kRhs, sets(root), kPhi);
    errors[r] = max_difference(
                    root, [](const FieldSet& u, Index i, Index j, Index k) { return u(kPhi, i, j, k); },
                    [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) {
                      return -std::erf(rr(x) / (std::sqrt(2.0) * sigma)) / rr(x);
                    })
                    .relative();
  }
  const double order = std::log2(errors[0] / errors[1]);
  report("isolated Gaussian: max error 32^3 %.4e 64^3 %.4e (order %.3f)\n", errors[0], errors[1], order);
  EXPECT_NEAR(order, 2.0, 0.15);
}

// A 2D Gaussian f = A exp(−r²/2σ²) in free space (the log kernel): φ = (Aσ²/2)(ln r² + E1(r²/2σ²)),
// the convolution with ln(r)/(2π) including its constant (no offset: the monopole term is exact).
TEST(IsolatedFFT, GivenA2DGaussianInFreeSpace_WhenSolvedWithTheLogKernel_ThenTheErrorIsSecondOrder) {
  double errors[2];
  const double sigma = 0.1, amplitude = 1.0;
  for (int r = 0; r < 2; ++r) {
    const Index n = r == 0 ? 64 : 128;
    auto h = make_hierarchy(make_geometry(2, n, Boundary::Outflow), 32);
    Level& root = h->level(0);
    auto r2 = [](const std::array<double, 3>& x) { return (x[0] - 0.5) * (x[0] - 0.5) + (x[1] - 0.5) * (x[1] - 0.5); };
    set_field(root, kRhs,
              [&](const std::array<double, 3>& x) { return amplitude * std::exp(-0.5 * r2(x) / (sigma * sigma)); });
    PoissonFFT fft(root, PoissonFFT::Boundaries::Isolated);
    fft.solve(const_sets(root), kRhs, sets(root), kPhi);
    errors[r] = max_difference(
                    root, [](const FieldSet& u, Index i, Index j, Index k) { return u(kPhi, i, j, k); },
                    [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) {
                      const double u = 0.5 * r2(x) / (sigma * sigma);
                      return 0.5 * amplitude * sigma * sigma * (std::log(r2(x)) - std::expint(-u));
                    })
                    .relative();
  }
  const double order = std::log2(errors[0] / errors[1]);
  report("isolated 2D Gaussian: max error 64^2 %.4e 128^2 %.4e (order %.3f)\n", errors[0], errors[1], order);
  EXPECT_NEAR(order, 2.0, 0.15);
}

// ---- multigrid ---------------------------------------------------------------------------------

// A Gaussian of mass 1 and width σ at the centre of the periodic unit box; the free-space potential
// φ = −erf(r / (√2 σ)) / r (G = 1).
struct Gaussian {
  double sigma = 0.1;
  std::array<double, 3> c{0.5, 0.5, 0.5};
  double r(const std::array<double, 3>& x) const {
    return std::sqrt((x[0] - c[0]) * (x[0] - c[0]) + (x[1] - c[1]) * (x[1] - c[1]) + (x[2] - c[2]) * (x[2] - c[2]));
  }
  double rhs(const std::array<double, 3>& x) const {
    const double s = r(x) / sigma;
    return 4.0 * kPi * std::exp(-0.5 * s * s) / std::pow(2.0 * kPi * sigma * sigma, 1.5);
  }
  double phi(const std::array<double, 3>& x) const {
    const double rr = r(x);
    if (rr < 1e-12) return -std::sqrt(2.0 / kPi) / sigma;
    return -std::erf(rr / (std::sqrt(2.0) * sigma)) / rr;
  }
};

// Level 1 of a periodic root of n³ cells (ratio 2) on `boxes`; rhs from the Gaussian, φ zero inside
// and the analytic potential in the ghost cells (the Dirichlet values).
struct MGSetup {
  std::unique_ptr<Hierarchy> h;
  Level* level = nullptr;
};
MGSetup gaussian_level(Index n, const std::vector<Box>& boxes, const Gaussian& gauss,
                       const Comm& comm = Comm::world()) {
  MGSetup s;
  s.h = make_hierarchy(make_geometry(3, n, Boundary::Periodic), 16, 1, comm);
  s.h->set_level(1, s.h->make_level(1, boxes));
  s.level = &s.h->level(1);
  set_field(
      *s.level, kPhi, [&](const std::array<double, 3>& x) { return gauss.phi(x); }, true);
  set_field(*s.level, kPhi, [](const std::array<double, 3>&) { return 0.0; });
  set_field(*s.level, kRhs, [&](const std::array<double, 3>& x) { return gauss.rhs(x); });
  return s;
}

// The fine box covering [1/4, 3/4]³ on level 1 of an n³ root.
Box centre_box(Index n) { return {IntVect::uniform(n / 2), IntVect::uniform(3 * n / 2 - 1)}; }

double gaussian_error(Level& level, const Gaussian& gauss) {
  return max_difference(
             level, [](const FieldSet& u, Index i, Index j, Index k) { return u(kPhi, i, j, k); },
             [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) { return gauss.phi(x); })
      .relative();
}

TEST(LevelMultigrid, GivenAGaussianWithAnalyticDirichletGhosts_WhenSolved_ThenTheErrorConvergesAtSecondOrder) {
  const Gaussian gauss;
  double errors[3];
  const Index roots[3] = {8, 16, 32};
  for (int r = 0; r < 3; ++r) {
    MGSetup s = gaussian_level(roots[r], {centre_box(roots[r])}, gauss);
    PoissonMGOptions options;
    options.tolerance = 1e-12;
    PoissonMG mg(*s.level, options);
    const PoissonMGResult result = mg.solve(const_sets(*s.level), kRhs, sets(*s.level), kPhi);
    EXPECT_TRUE(result.converged) << result.relative_residual;
    errors[r] = gaussian_error(*s.level, gauss);
    report("multigrid Gaussian: %lld^3 level cells, %d PCG iterations, residual %.2e, max error %.4e\n",
           static_cast<long long>(roots[r]), result.iterations, result.relative_residual, errors[r]);
  }
  const double order_a = std::log2(errors[0] / errors[1]), order_b = std::log2(errors[1] / errors[2]);
  report("multigrid Gaussian: orders %.3f %.3f\n", order_a, order_b);
  EXPECT_NEAR(order_b, 2.0, 0.15);
}

TEST(LevelMultigrid, GivenPFMGAlone_WhenIteratedOneCycleAtATime_ThenEachCycleReducesTheResidualSeveralFold) {
  const Gaussian gauss;
  double previous = 1.0;
  for (int it = 1; it <= 5; ++it) {
    MGSetup s = gaussian_level(16, {centre_box(16)}, gauss);
    PoissonMGOptions options;
    options.solver = PoissonMGOptions::Solver::Pfmg;
    options.tolerance = 0.0;
    options.max_iterations = it;
    PoissonMG mg(*s.level, options);
    const PoissonMGResult result = mg.solve(const_sets(*s.level), kRhs, sets(*s.level), kPhi);
    const double factor = result.relative_residual / previous;
    report("PFMG cycle %d: relative residual %.3e (reduction %.3f)\n", it, result.relative_residual, factor);
    EXPECT_EQ(result.iterations, it);
    EXPECT_LT(factor, 0.35);
    previous = result.relative_residual;
  }
}

TEST(LevelMultigrid, GivenTwoTouchingPatches_WhenSolved_ThenTheyMatchOnePatchWithTheSameUnion) {
  const Gaussian gauss{0.1, {0.47, 0.52, 0.5}};
  const Index n = 16;
  const Box whole = centre_box(n);
  Box left = whole, right = whole;
  left.hi[0] = 15;
  right.lo[0] = 16;
  Box lower_right = right, upper_right = right;  // three patches, the cut not through the centre
  lower_right.hi[1] = 19;
  upper_right.lo[1] = 20;
  PoissonMGOptions options;
  options.tolerance = 1e-13;
  MGSetup one = gaussian_level(n, {whole}, gauss);
  MGSetup three = gaussian_level(n, {left, lower_right, upper_right}, gauss);
  PoissonMG mg_one(*one.level, options), mg_three(*three.level, options);
  const PoissonMGResult r1 = mg_one.solve(const_sets(*one.level), kRhs, sets(*one.level), kPhi);
  const PoissonMGResult r3 = mg_three.solve(const_sets(*three.level), kRhs, sets(*three.level), kPhi);
  EXPECT_TRUE(r1.converged && r3.converged);
  // Both hold the same cells; compare on the owner of each cell of the single patch.
  std::vector<double> a(static_cast<std::size_t>(whole.cells()), 0.0), b(a.size(), 0.0);
  auto gather = [&](Level& level, std::vector<double>& out) {
    for (int p : level.local_patches())
      for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
        out[static_cast<std::size_t>((i - whole.lo[0]) + 16 * ((j - whole.lo[1]) + 16 * (k - whole.lo[2])))] =
            level.data(p)(kPhi, i, j, k);
      });
    level.comm().sum(out);
  };
  gather(*one.level, a);
  gather(*three.level, b);
  double diff = 0.0, ref = 0.0;
  for (std::size_t c = 0; c < a.size(); ++c) {
    diff = std::max(diff, std::abs(a[c] - b[c]));
    ref = std::max(ref, std::abs(a[c]));
  }
  report("one patch vs three: max relative difference %.2e (iterations %d, %d)\n", diff / ref, r1.iterations,
         r3.iterations);
  EXPECT_LE(diff / ref, 1e-10);
}

// A level spanning the whole periodic x extent, in two patches: it couples to itself across the
// periodic face (hypre's grid periodicity), so the ghosts beyond the x faces must not be read —
// they hold garbage here. φ = sin(2πx) exp(−((y−½)² + (z−½)²)/w), periodic in x, analytic ghosts
// on the y and z faces.
TEST(LevelMultigrid, GivenALevelAcrossAPeriodicFace_WhenSolved_ThenItCouplesToItsImageAndConvergesAtSecondOrder) {
  const double w = 0.05, k = 2 * kPi;
  auto exact = [&](const std::array<double, 3>& x) {
    const double q = ((x[1] - 0.5) * (x[1] - 0.5) + (x[2] - 0.5) * (x[2] - 0.5));
    return std::sin(k * x[0]) * std::exp(-q / w);
  };
  auto laplacian_exact = [&](const std::array<double, 3>& x) {
    const double q = ((x[1] - 0.5) * (x[1] - 0.5) + (x[2] - 0.5) * (x[2] - 0.5));
    // ∇² of e^{−q/w} in (y, z): (4q/w² − 4/w) e^{−q/w}.
    return std::sin(k * x[0]) * std::exp(-q / w) * (-k * k + 4.0 * q / (w * w) - 4.0 / w);
  };
  double errors[2];
  for (int r = 0; r < 2; ++r) {
    const Index n = r == 0 ? 8 : 16;  // root cells; the level has 2n cells along x
    auto h = make_hierarchy(make_geometry(3, n, Boundary::Periodic), 16);
    const Index lo = n / 2, hi = 3 * n / 2 - 1;
    h->set_level(1, h->make_level(1, {Box{{0, lo, lo}, {n - 1, hi, hi}}, Box{{n, lo, lo}, {2 * n - 1, hi, hi}}}));
    Level& level = h->level(1);
    set_field(level, kPhi, exact, true);
    set_field(level, kPhi, [](const std::array<double, 3>&) { return 0.0; });
    set_field(level, kRhs, laplacian_exact);
    for (int p : level.local_patches()) {  // garbage beyond the periodic x faces
      FieldSet& u = level.data(p);
      for_each_cell(u.grown(), [&](Index i, Index j, Index kk) {
        if (i < 0 || i >= 2 * n) u(kPhi, i, j, kk) = 1e3;
      });
    }
    PoissonMGOptions options;
    options.tolerance = 1e-12;
    PoissonMG mg(level, options);
    const PoissonMGResult result = mg.solve(const_sets(level), kRhs, sets(level), kPhi);
    EXPECT_TRUE(result.converged) << result.relative_residual;
    errors[r] = max_difference(
                    level, [](const FieldSet& u, Index i, Index j, Index kk) { return u(kPhi, i, j, kk); },
                    [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) { return exact(x); })
                    .relative();
  }
  const double order = std::log2(errors[0] / errors[1]);
  report("multigrid across a periodic face: max error %.4e %.4e (order %.3f)\n", errors[0], errors[1], order);
  EXPECT_LE(errors[1], 0.05);
  EXPECT_NEAR(order, 2.0, 0.2);
}

// The 3-point (1D) and 5-point (2D) stencils: a product of sines on a level over the central half
// of a periodic root, analytic Dirichlet ghosts.
class LowerDimensionMultigrid : public ::testing::TestWithParam<int> {};

TEST_P(LowerDimensionMultigrid, GivenAProductOfSinesWithAnalyticGhosts_WhenSolved_ThenTheErrorIsSecondOrder) {
  const int dim = GetParam();
  const double k = 2 * kPi;
  auto exact = [&](const std::array<double, 3>& x) {
    double v = 1.0;
    for (int d = 0; d < dim; ++d) v *= std::sin(k * x[static_cast<std::size_t>(d)] + 0.3 * (d + 1));
    return v;
  };
  double errors[2];
  int iterations[2];
  for (int r = 0; r < 2; ++r) {
    const Index n = r == 0 ? 16 : 32;
    auto h = make_hierarchy(make_geometry(dim, n, Boundary::Periodic), 16);
    Box box = centre_box(n);
    for (int d = dim; d < 3; ++d) box.lo[d] = box.hi[d] = 0;
    h->set_level(1, h->make_level(1, {box}));
    Level& level = h->level(1);
    set_field(level, kPhi, exact, true);
    set_field(level, kPhi, [](const std::array<double, 3>&) { return 0.0; });
    set_field(level, kRhs, [&](const std::array<double, 3>& x) { return -double(dim) * k * k * exact(x); });
    PoissonMGOptions options;
    options.tolerance = 1e-12;
    PoissonMG mg(level, options);
    const PoissonMGResult result = mg.solve(const_sets(level), kRhs, sets(level), kPhi);
    EXPECT_TRUE(result.converged) << result.relative_residual;
    iterations[r] = result.iterations;
    errors[r] = max_difference(
                    level, [](const FieldSet& u, Index i, Index j, Index kk) { return u(kPhi, i, j, kk); },
                    [&](const std::array<double, 3>& x, const FieldSet&, Index, Index, Index) { return exact(x); })
                    .relative();
  }
  const double order = std::log2(errors[0] / errors[1]);
  report("multigrid %dD: max error %.4e %.4e (order %.3f), iterations %d %d\n", dim, errors[0], errors[1], order,
         iterations[0], iterations[1]);
  EXPECT_NEAR(order, 2.0, 0.15);
}

INSTANTIATE_TEST_SUITE_P(Dimensions, LowerDimensionMultigrid, ::testing::Values(1, 2));

// The workflow of a root step: FFT on a periodic root, the parent potential interpolated into the
// ghost cells of a refined level by the hierarchy's coarse–fine fill, then the level solve. The
// level's potential must converge at second order to the periodic solution at the level's
// resolution (an FFT solve of a root as fine as the level).
double two_level_error(Index n) {
  const Geometry g = make_geometry(3, n, Boundary::Periodic);
  const Gaussian gauss;
  auto source = [&](const std::array<double, 3>& x) { return gauss.rhs(x) - 4.0 * kPi; };  // mean density 1
  auto h = make_hierarchy(g, 16);
  Level& root = h->level(0);
  set_field(root, kRhs, source);
  PoissonFFT fft(root, PoissonFFT::Boundaries::Periodic);
  fft.solve(const_sets(root), kRhs, sets(root), kPhi);
  h->set_level(1, h->make_level(1, {centre_box(n)}));
  Level& level = h->level(1);
  set_field(level, kRhs, source);
  h->fill_ghosts(1, 1.0);  // φ's Dirichlet ghosts from the parent (the rhs ghosts are not used)
  PoissonMGOptions options;
  options.tolerance = 1e-12;
  PoissonMG mg(level, options);
  EXPECT_TRUE(mg.solve(const_sets(level), kRhs, sets(level), kPhi).converged);

  auto fine = make_hierarchy(make_geometry(3, 2 * n, Boundary::Periodic), 16);
  Level& reference = fine->level(0);
  set_field(reference, kRhs, source);
  PoissonFFT fine_fft(reference, PoissonFFT::Boundaries::Periodic);
  fine_fft.solve(const_sets(reference), kRhs, sets(reference), kPhi);
  // Compare on the level's cells (the fine root's index space is the level's): gather both.
  const Box box = centre_box(n);
  std::vector<double> a(static_cast<std::size_t>(box.cells()), 0.0), b(a.size(), 0.0);
  auto slot = [&](Index i, Index j, Index k) {
    return static_cast<std::size_t>((i - box.lo[0]) +
                                    box.length(0) * ((j - box.lo[1]) + box.length(1) * (k - box.lo[2])));
  };
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) { a[slot(i, j, k)] = level.data(p)(kPhi, i, j, k); });
  for (int p : reference.local_patches())
    for_each_cell(intersect(reference.box(p), box),
                  [&](Index i, Index j, Index k) { b[slot(i, j, k)] = reference.data(p)(kPhi, i, j, k); });
  level.comm().sum(a);
  level.comm().sum(b);
  double diff = 0.0, ref = 0.0;
  for (std::size_t c = 0; c < a.size(); ++c) {
    diff = std::max(diff, std::abs(a[c] - b[c]));
    ref = std::max(ref, std::abs(b[c]));
  }
  return diff / ref;
}

TEST(TwoLevels, GivenAPeriodicRootAndARefinedLevel_WhenSolvedWithParentGhosts_ThenTheLevelConvergesToTheFineSolution) {
  // Measured: 8.80e-3, 3.21e-3, 1.02e-3, 2.90e-4 for roots of 8³ … 64³ (orders 1.45, 1.65, 1.82):
  // the σ = 0.1 Gaussian is resolved by only a few coarse cells at first. The two finest here.
  const double coarse = two_level_error(32), fine = two_level_error(64);
  const double order = std::log2(coarse / fine);
  report("root FFT + level multigrid vs fine FFT: max relative difference %.4e %.4e (order %.3f)\n", coarse, fine,
         order);
  EXPECT_LE(fine, 1e-3);
  EXPECT_GE(order, 1.75);
}

// ---- accelerations -----------------------------------------------------------------------------

double acceleration_error(Index n, GradientOrder order) {
  // φ = sin(2πx) cos(2πy) sin(2πz) on one patch with analytic ghosts: g = −∇φ.
  const Box box{{0, 0, 0}, {n - 1, n - 1, n - 1}};
  const double dx = 1.0 / double(n), k = 2 * kPi;
  FieldSet phi(box, IntVect::uniform(2), 1), g(box, IntVect{0, 0, 0}, 3);
  auto x_of = [&](Index i) { return (double(i) + 0.5) * dx; };
  for_each_cell(phi.grown(), [&](Index i, Index j, Index kk) {
    phi(0, i, j, kk) = std::sin(k * x_of(i)) * std::cos(k * x_of(j)) * std::sin(k * x_of(kk));
  });
  compute_acceleration(phi, 0, g, 0, {dx, dx, dx}, {true, true, true}, order);
  double err = 0.0;
  for_each_cell(box, [&](Index i, Index j, Index kk) {
    const double x = x_of(i), y = x_of(j), z = x_of(kk);
    const double exact[3] = {-k * std::cos(k * x) * std::cos(k * y) * std::sin(k * z),
                             k * std::sin(k * x) * std::sin(k * y) * std::sin(k * z),
                             -k * std::sin(k * x) * std::cos(k * y) * std::cos(k * z)};
    for (int d = 0; d < 3; ++d) err = std::max(err, std::abs(g(d, i, j, kk) - exact[d]) / k);
  });
  return err;
}

TEST(Acceleration, GivenASmoothPotential_WhenDifferenced_ThenTheSecondAndFourthOrderStencilsConvergeAtTheirOrders) {
  const double o2 =
      std::log2(acceleration_error(32, GradientOrder::Second) / acceleration_error(64, GradientOrder::Second));
  const double o4 =
      std::log2(acceleration_error(32, GradientOrder::Fourth) / acceleration_error(64, GradientOrder::Fourth));
  report("acceleration orders: %.3f (second), %.3f (fourth)\n", o2, o4);
  EXPECT_NEAR(o2, 2.0, 0.05);
  EXPECT_NEAR(o4, 4.0, 0.1);
}

TEST(Acceleration, GivenUnusedDimensions_WhenDifferenced_ThenOnlyActiveComponentsAreNonZero) {
  const Box box{{0, 0, 0}, {7, 7, 0}};
  FieldSet phi(box, IntVect{1, 1, 0}, 1), g(box, IntVect{0, 0, 0}, 3);
  for_each_cell(phi.grown(), [&](Index i, Index j, Index k) { phi(0, i, j, k) = 2.0 * double(i) - 3.0 * double(j); });
  compute_acceleration(phi, 0, g, 0, {0.5, 0.25, 1.0}, {true, true, false});
  for_each_cell(box, [&](Index i, Index j, Index k) {
    EXPECT_DOUBLE_EQ(g(0, i, j, k), -4.0);
    EXPECT_DOUBLE_EQ(g(1, i, j, k), 12.0);
    EXPECT_EQ(g(2, i, j, k), 0.0);
  });
}

TEST(Acceleration, GivenAQuadraticPotential_WhenGhostsAreExtrapolatedAtDomainFaces_ThenTheyAreExact) {
  const Box domain{{0, 0, 0}, {7, 7, 7}};
  const Box box{{0, 4, 0}, {3, 7, 7}};  // touches the low x, high y and both z faces
  FieldSet phi(box, IntVect::uniform(2), 1);
  auto quad = [](Index i, Index j, Index k) {
    const double x = double(i), y = double(j), z = double(k);
    return 1.0 + 0.5 * x - 0.25 * x * x + 0.3 * y * y + 0.1 * x * y - 0.2 * z * z + 0.05 * y * z;
  };
  for_each_cell(box, [&](Index i, Index j, Index k) { phi(0, i, j, k) = quad(i, j, k); });
  extrapolate_domain_ghosts(phi, 0, domain, {true, true, true});
  for_each_cell(phi.grown(), [&](Index i, Index j, Index k) {
    const bool outside = i < 0 || j > 7 || k < 0 || k > 7;
    const bool sibling_side = i > 3 || j < 4;  // ghosts towards neighbours inside the domain: untouched
    if (outside && !sibling_side) {
      EXPECT_NEAR(phi(0, i, j, k), quad(i, j, k), 1e-12) << i << ' ' << j << ' ' << k;
    }
  });
}

}  // namespace
