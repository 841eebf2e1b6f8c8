// Comoving expansion sources (DESIGN.md §1) against their exact solution, and the dual-energy
// synchronisation rule.
#include <gtest/gtest.h>

#include <cmath>

#include "strata/hydro/hydro.hpp"

using namespace strata;
using namespace strata::hydro;

namespace {
FieldSet uniform(const HydroConfig& c, double d, double v, double p) {
  FieldSet u(Box{{0, 0, 0}, {3, 0, 0}}, {1, 0, 0}, c.fields.num_fields());
  for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
    u(kDensity, i, j, k) = d;
    u(kMomentumX, i, j, k) = d * v;
    u(kEnergy, i, j, k) = p / (c.gamma - 1.0) + 0.5 * d * v * v;
    if (c.fields.dual_energy) u(c.fields.internal_energy(), i, j, k) = p / (c.gamma - 1.0);
  });
  return u;
}
}  // namespace

TEST(Expansion, GivenAUniformMovingGas_WhenExpanded_ThenVelocityDecaysAsOneOverAAndTemperatureAsOneOverASquared) {
  for (bool dual : {false, true}) {
    HydroConfig c;
    c.gamma = 5.0 / 3.0;
    c.fields.dual_energy = dual;
    FieldSet u = uniform(c, 2.0, 3.0, 0.5);
    // H = ȧ/a constant: a grows by e^{H t}; after 100 steps of dt, a = e^{H T}.
    const double hubble = 0.7, dt = 0.01;
    for (int s = 0; s < 100; ++s) apply_expansion(u, c, dt, hubble);
    const double a = std::exp(hubble * 100 * dt);
    const Index n = u.layout().index(1, 0, 0);
    const double v = u.field(kMomentumX)[n] / u.field(kDensity)[n];
    const double p = pressure_of(u, c, n);
    EXPECT_NEAR(v / (3.0 / a), 1.0, 1e-12);
    // Comoving density is constant, so T ∝ p/ρ ∝ a^{−3(γ−1)} = a^{−2} for γ = 5/3.
    EXPECT_NEAR(p / (0.5 / (a * a)), 1.0, 1e-12);
    EXPECT_EQ(u.field(kDensity)[n], 2.0);
  }
}

TEST(DualEnergy, GivenAHypersonicCell_ThenThePressureComesFromTheInternalEnergyAndSurvivesSynchronisation) {
  HydroConfig c;
  c.gamma = 5.0 / 3.0;
  c.fields.dual_energy = true;
  // Mach ~ 1e5: E − ρv²/2 is below η E, so ρe is the trusted value.
  FieldSet u = uniform(c, 1.0, 1e3, 1e-7);
  const Index n = u.layout().index(1, 0, 0);
  u.field(kEnergy)[n] *= 1.0 + 1e-12;  // round-off noise in E, far above the thermal energy
  EXPECT_NEAR(pressure_of(u, c, n) / 1e-7, 1.0, 1e-12);
  synchronise_internal_energy(u, c);
  EXPECT_NEAR(u.field(c.fields.internal_energy())[n] / (1e-7 / (c.gamma - 1.0)), 1.0, 1e-12);
  // A subsonic cell takes its thermal energy from E.
  FieldSet w = uniform(c, 1.0, 0.1, 1.0);
  w.field(c.fields.internal_energy())[n] = 123.0;
  synchronise_internal_energy(w, c);
  EXPECT_NEAR(w.field(c.fields.internal_energy())[n], 1.0 / (c.gamma - 1.0), 1e-14);
}

TEST(FluxCapture, GivenASweep_WhenFluxesAreCaptured_ThenEachRowChangesByTheDifferenceOfItsBoundaryFluxes) {
  HydroConfig c;
  c.gamma = 1.4;
  c.reconstruction = Reconstruction::PPM;
  c.riemann = RiemannSolver::HLLC;
  const HydroSolver solver(c);
  const Box box{{0, 0, 0}, {15, 11, 0}};
  FieldSet u(box, {4, 4, 0}, c.fields.num_fields());
  for_each_cell(u.grown(), [&](Index i, Index j, Index k) {
    const double d = 1.0 + 0.3 * std::sin(0.4 * double(i) + 0.7 * double(j));
    const double vx = 0.3 * std::cos(0.5 * double(j)), vy = -0.2 * std::sin(0.3 * double(i));
    u(kDensity, i, j, k) = d;
    u(kMomentumX, i, j, k) = d * vx;
    u(kMomentumY, i, j, k) = d * vy;
    u(kEnergy, i, j, k) = (1.0 + 0.1 * std::cos(double(i + j))) / 0.4 + 0.5 * d * (vx * vx + vy * vy);
  });
  for (int dir : {0, 1}) {
    FieldSet v = u;
    SweepScratch scratch;
    const double dt = 0.01, dx = 0.05;
    Box faces;
    std::vector<double> flux;
    solver.advance(v, {dir, 0, 0}, 1, dt, {dx, dx, dx}, scratch, [&](int d, const Box& f, const std::vector<double>& q) {
      EXPECT_EQ(d, dir);
      faces = f;
      flux = q;
    });
    ASSERT_EQ(faces.length(dir), box.length(dir) + 1);
    const int other = 1 - dir;
    for (int f = 0; f < c.fields.num_fields(); ++f)
      for (Index t = box.lo[other]; t <= box.hi[other]; ++t) {
        double change = 0.0;
        for (Index s = box.lo[dir]; s <= box.hi[dir]; ++s) {
          const Index i = dir == 0 ? s : t, j = dir == 0 ? t : s;
          change += v(f, i, j, 0) - u(f, i, j, 0);
        }
        auto face = [&](Index s) {
          const Index i = dir == 0 ? s : t, j = dir == 0 ? t : s;
          return flux[static_cast<std::size_t>(f * faces.cells() + (i - faces.lo[0]) + faces.length(0) * (j - faces.lo[1]))];
        };
        EXPECT_NEAR(change, -dt / dx * (face(box.hi[dir] + 1) - face(box.lo[dir])), 1e-13) << "field " << f;
      }
  }
}

TEST(AdmissibleFraction, GivenAChangeThatKeepsTheStateAdmissible_ThenAllOfItIsTaken_ElseTheLargestPartKeepingTheFraction) {
  for (bool dual : {false, true}) {
    HydroConfig c;
    c.gamma = 5.0 / 3.0;
    c.fields.dual_energy = dual;
    const int nf = c.fields.num_fields();
    const int ie = c.fields.internal_energy();
    // ρ = 1, v = 0.5, p = 2: E = 3 + 0.125.
    std::vector<double> state(static_cast<std::size_t>(nf), 0.0), change(static_cast<std::size_t>(nf), 0.0);
    state[kDensity] = 1.0;
    state[kMomentumX] = 0.5;
    state[kEnergy] = 2.0 / (c.gamma - 1.0) + 0.125;
    if (ie >= 0) state[static_cast<std::size_t>(ie)] = 2.0 / (c.gamma - 1.0);
    change[kEnergy] = -1.0;  // p = 2 − 2/3: admissible
    if (ie >= 0) change[static_cast<std::size_t>(ie)] = -1.0;
    EXPECT_EQ(admissible_fraction(state.data(), change.data(), c, 1e-3), 1.0);
    // Remove 4 of the 3 units of thermal energy: p(α) = 2 − (2/3)·4α ≥ 2·10⁻³ at α = 0.74925.
    change[kEnergy] = -4.0;
    if (ie >= 0) change[static_cast<std::size_t>(ie)] = -4.0;
    const double alpha = admissible_fraction(state.data(), change.data(), c, 1e-3);
    EXPECT_NEAR(alpha, (1.0 - 1e-3) * 0.75, 1e-12);
    EXPECT_LE(alpha, (1.0 - 1e-3) * 0.75);
    // The density (gas at rest, so the pressure stays): a change removing twice the mass is taken to
    // a thousandth of the density left.
    state[kMomentumX] = 0.0;
    state[kEnergy] = 2.0 / (c.gamma - 1.0);
    std::fill(change.begin(), change.end(), 0.0);
    change[kDensity] = -2.0;
    const double beta = admissible_fraction(state.data(), change.data(), c, 1e-3);
    EXPECT_NEAR(1.0 - 2.0 * beta, 1e-3, 1e-12);
    EXPECT_GE(1.0 - 2.0 * beta, 1e-3 * (1.0 - 1e-12));
  }
}
