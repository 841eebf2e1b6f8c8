// Unit tests of the reconstructions (strata/hydro/reconstruct/{pcm,plm,ppm}.hpp): exactness, monotonicity, order,
// uniform states and exact upwind averages under tracing, mirror symmetry (CW84; Stone et al. 2008 §4.2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <type_traits>
#include <vector>

#include "strata/hydro/pencil.hpp"
#include "strata/hydro/reconstruct/limiters.hpp"
#include "strata/hydro/reconstruct/pcm.hpp"
#include "strata/hydro/reconstruct/plm.hpp"
#include "strata/hydro/reconstruct/ppm.hpp"

namespace {

using namespace strata::hydro;

constexpr double kGamma = 1.4;
constexpr double kPi = 3.14159265358979323846;
constexpr int kNumVars = kPencilBase + 2;  // ρ, u, v_t1, v_t2, p and two advected extras

// A pencil of N interior cells on [0, 1] with the reconstruction's ghost cells on each side,
// owning the cell, left and right arrays.
struct Pencil {
  int cells = 0, ghosts = 0, interior = 0;
  std::vector<double> storage;
  PencilView w, left, right;

  Pencil(int n, int g) : cells(n + 2 * g), ghosts(g), interior(n) {
    const std::size_t length = static_cast<std::size_t>(cells + 1);
    storage.assign(3 * kNumVars * length, -1e300);  // poison: every read value must have been written
    for (PencilView* v : {&w, &left, &right}) v->num_vars = kNumVars;
    for (int q = 0; q < kNumVars; ++q) {
      w.var[q] = storage.data() + (0 * kNumVars + q) * length;
      left.var[q] = storage.data() + (1 * kNumVars + q) * length;
      right.var[q] = storage.data() + (2 * kNumVars + q) * length;
    }
  }
  int first() const { return ghosts; }
  int last() const { return ghosts + interior; }
  double h() const { return 1.0 / interior; }
  double centre(int j) const { return (j - ghosts + 0.5) * h(); }
  double face(int m) const { return (m - ghosts) * h(); }
};

// A profile per variable: its cell average over [x − h/2, x + h/2] and its point value.
struct Profile {
  std::function<double(double, double)> average;  // (x, h)
  std::function<double(double)> value;
};

Profile polynomial(double a0, double a1, double a2) {
  return {[=](double x, double h) { return a0 + a1 * x + a2 * (x * x + h * h / 12.0); },
          [=](double x) { return a0 + a1 * x + a2 * x * x; }};
}
Profile sine(double mean, double amplitude, double phase) {
  const double k = 2.0 * kPi;
  return {[=](double x, double h) {
            return mean + amplitude * std::sin(k * x + phase) * std::sin(0.5 * k * h) / (0.5 * k * h);
          },
          [=](double x) { return mean + amplitude * std::sin(k * x + phase); }};
}
Profile step(double low, double high, double at) {
  return {[=](double x, double) { return x < at ? low : high; }, [=](double x) { return x < at ? low : high; }};
}

void fill(Pencil& p, const std::vector<Profile>& profiles) {
  for (int q = 0; q < kNumVars; ++q)
    for (int j = 0; j < p.cells; ++j) p.w.var[q][j] = profiles[static_cast<std::size_t>(q)].average(p.centre(j), p.h());
}

template <class Recon>
Pencil reconstruct(int n, const std::vector<Profile>& profiles, double dtdx) {
  Pencil p(n, Recon::ghosts);
  fill(p, profiles);
  Recon::reconstruct(p.w, p.first(), p.last(), ReconContext{kGamma, dtdx}, p.left, p.right);
  return p;
}

// Smooth data for the accuracy tests: every variable varies, pressure gently (no flattening).
std::vector<Profile> smooth_polynomials() {
  // a' keeps its sign over the whole pencil, ghosts included (x in [−0.2, 1.2]).
  return {polynomial(1.0, 0.3, 0.1),  polynomial(0.2, -0.5, 0.15), polynomial(-0.1, 0.4, -0.1),
          polynomial(0.5, 0.1, 0.03), polynomial(1.0, 0.2, -0.05), polynomial(2.0, -0.7, 0.2),
          polynomial(0.3, 0.6, 0.25)};
}
std::vector<Profile> linear_only() {
  std::vector<Profile> out;
  const double slopes[kNumVars][2] = {{1.0, 0.5},  {0.3, -0.2}, {-0.2, 0.7}, {0.1, 0.1},
                                      {1.0, 0.25}, {2.0, -1.0}, {0.5, 0.3}};
  for (const auto& s : slopes) out.push_back(polynomial(s[0], s[1], 0.0));
  return out;
}

// The reconstructions under test, as types.
using PlmMinmodPrim = ReconPLM<LimiterMinmod, false>;
using PlmVanLeerPrim = ReconPLM<LimiterVanLeer, false>;
using PlmMcPrim = ReconPLM<LimiterMC, false>;
using PlmMinmodChar = ReconPLM<LimiterMinmod, true>;
using PlmVanLeerChar = ReconPLM<LimiterVanLeer, true>;
using PlmMcChar = ReconPLM<LimiterMC, true>;

template <class R>
class Plm : public ::testing::Test {};
using PlmTypes = ::testing::Types<PlmMinmodPrim, PlmVanLeerPrim, PlmMcPrim, PlmMinmodChar, PlmVanLeerChar, PlmMcChar>;
TYPED_TEST_SUITE(Plm, PlmTypes);

template <class R>
class AnyRecon : public ::testing::Test {};
using AllTypes = ::testing::Types<ReconPCM, PlmMinmodPrim, PlmVanLeerPrim, PlmMcPrim, PlmMinmodChar, PlmVanLeerChar,
                                  PlmMcChar, ReconPPM>;
TYPED_TEST_SUITE(AnyRecon, AllTypes);

template <class R>
class Traced : public ::testing::Test {};
using TracedTypes = ::testing::Types<PlmMinmodPrim, PlmMcPrim, PlmVanLeerChar, PlmMcChar, ReconPPM>;
TYPED_TEST_SUITE(Traced, TracedTypes);

// --- exactness without tracing ----------------------------------------------------------------

TYPED_TEST(Plm, GivenLinearData_WhenReconstructedWithoutTracing_ThenEveryInterfaceStateIsExact) {
  const std::vector<Profile> profiles = linear_only();
  const Pencil p = reconstruct<TypeParam>(24, profiles, 0.0);
  for (int q = 0; q < kNumVars; ++q)
    for (int m = p.first(); m <= p.last(); ++m) {
      const double exact = profiles[static_cast<std::size_t>(q)].value(p.face(m));
      EXPECT_NEAR(p.left.var[q][m], exact, 1e-13) << "var " << q << " interface " << m;
      EXPECT_NEAR(p.right.var[q][m], exact, 1e-13) << "var " << q << " interface " << m;
    }
}

TEST(Ppm, GivenQuadraticData_WhenReconstructedWithoutTracing_ThenEveryInterfaceStateIsExact) {
  // Monotone quadratics with |a''| h small against |a'|: no limiter, steepener, flattener or
  // monotonicity constraint has to act, so the fourth-order interpolation (CW84 eq. 1.6) is exact.
  const std::vector<Profile> profiles = smooth_polynomials();
  const Pencil p = reconstruct<ReconPPM>(32, profiles, 0.0);
  for (int q = 0; q < kNumVars; ++q)
    for (int m = p.first(); m <= p.last(); ++m) {
      const double exact = profiles[static_cast<std::size_t>(q)].value(p.face(m));
      EXPECT_NEAR(p.left.var[q][m], exact, 1e-13) << "var " << q << " interface " << m;
      EXPECT_NEAR(p.right.var[q][m], exact, 1e-13) << "var " << q << " interface " << m;
    }
}

// --- monotonicity -------------------------------------------------------------------------------

TYPED_TEST(AnyRecon, GivenAStepInEveryVariable_WhenReconstructed_ThenNoInterfaceValueLeavesItsNeighbours) {
  // A shock-tube-like jump (flattening and contact detection both see it), once on a cell face
  // and once through a cell (one intermediate value),
  // at dtdx = 0 (no tracing).
  for (const double at : {0.5, 0.515625 + 1e-3}) {
    const std::vector<Profile> profiles = {step(1.0, 0.125, at), step(0.0, 0.0, at), step(-1.0, 1.0, at),
                                           step(0.5, 0.5, at),   step(1.0, 0.1, at), step(2.5, 0.1, at),
                                           step(0.0, 1.0, at)};
    Pencil p(32, TypeParam::ghosts);
    fill(p, profiles);
    // Put the intermediate value in the cell the step cuts.
    for (int q = 0; q < kNumVars; ++q)
      for (int j = 0; j < p.cells; ++j) {
        const double lo = p.centre(j) - 0.5 * p.h(), hi = p.centre(j) + 0.5 * p.h();
        if (lo < at && at < hi) {
          const double f = (at - lo) / p.h();
          p.w.var[q][j] = f * profiles[static_cast<std::size_t>(q)].value(lo) +
                          (1.0 - f) * profiles[static_cast<std::size_t>(q)].value(hi);
        }
      }
    TypeParam::reconstruct(p.w, p.first(), p.last(), ReconContext{kGamma, 0.0}, p.left, p.right);
    for (int q = 0; q < kNumVars; ++q)
      for (int m = p.first(); m <= p.last(); ++m) {
        const double a = p.w.var[q][m - 1], b = p.w.var[q][m];
        const double lo = std::min(a, b), hi = std::max(a, b), tol = 1e-14 * std::max(1.0, std::fabs(hi));
        EXPECT_GE(p.left.var[q][m], lo - tol) << "var " << q << " interface " << m << " step at " << at;
        EXPECT_LE(p.left.var[q][m], hi + tol) << "var " << q << " interface " << m << " step at " << at;
        EXPECT_GE(p.right.var[q][m], lo - tol) << "var " << q << " interface " << m << " step at " << at;
        EXPECT_LE(p.right.var[q][m], hi + tol) << "var " << q << " interface " << m << " step at " << at;
      }
  }
}

// --- convergence --------------------------------------------------------------------------------

std::vector<Profile> smooth_sines() {
  return {sine(1.0, 0.2, 0.0), sine(0.1, 0.3, 0.7), sine(0.0, 0.5, 1.3), sine(0.2, 0.1, 2.1),
          sine(1.0, 0.1, 1.0), sine(2.0, 0.5, 2.5), sine(0.5, 0.3, 4.0)};
}

// L1 error (mean over interfaces, both sides, all variables) of the interface values of a sine
// profile at dtdx = 0; `away` keeps only interfaces where every variable is at least 0.15 (in
// phase) from an extremum of its own profile, |cos(2πx + φ)| > sin(0.15·2π) ≈ 0.81.
template <class Recon>
double sine_error(int n, bool away) {
  const std::vector<Profile> profiles = smooth_sines();
  const double phases[kNumVars] = {0.0, 0.7, 1.3, 2.1, 1.0, 2.5, 4.0};
  const Pencil p = reconstruct<Recon>(n, profiles, 0.0);
  double sum = 0.0;
  int count = 0;
  for (int m = p.first(); m <= p.last(); ++m) {
    const double x = p.face(m);
    for (int q = 0; q < kNumVars; ++q) {
      if (away && std::fabs(std::cos(2.0 * kPi * x + phases[q])) < 0.81) continue;
      const double exact = profiles[static_cast<std::size_t>(q)].value(x);
      sum += std::fabs(p.left.var[q][m] - exact) + std::fabs(p.right.var[q][m] - exact);
      count += 2;
    }
  }
  return sum / count;
}

template <class Recon>
std::vector<double> orders(bool away, const char* label) {
  std::vector<double> errors, out;
  for (int n : {32, 64, 128, 256, 512}) errors.push_back(sine_error<Recon>(n, away));
  std::printf("  %-30s %s L1:", label, away ? "away from extrema" : "all interfaces   ");
  for (double e : errors) std::printf(" %.3e", e);
  std::printf("  orders:");
  for (std::size_t i = 1; i < errors.size(); ++i) {
    out.push_back(std::log2(errors[i - 1] / errors[i]));
    std::printf(" %.2f", out.back());
  }
  std::printf("\n");
  return out;
}

TYPED_TEST(Plm, GivenASineProfile_WhenRefined_ThenTheInterfaceErrorConvergesAtSecondOrder) {
  const std::vector<double> all =
      orders<TypeParam>(false, ::testing::UnitTest::GetInstance()->current_test_info()->type_param());
  for (double o : all) EXPECT_GE(o, 1.9);
}

TEST(Ppm, GivenASineProfile_WhenRefined_ThenTheInterfaceErrorConvergesAtThirdOrderAwayFromExtrema) {
  // Away from extrema the limiters are idle and CW84 eq. 1.6 is fourth order; at the extrema the
  // monotonicity constraints clip the parabolae, which limits the all-interface L1 order.
  const std::vector<double> away = orders<ReconPPM>(true, "ppm");
  const std::vector<double> all = orders<ReconPPM>(false, "ppm");
  for (double o : away) EXPECT_GE(o, 2.9);
  for (double o : all) EXPECT_GE(o, 1.9);
}

// --- tracing ------------------------------------------------------------------------------------

TYPED_TEST(AnyRecon, GivenAUniformState_WhenTracedOverAStep_ThenItStaysExactlyUniform) {
  // Subsonic both ways and supersonic both ways (every wave upwind), with extras.
  for (const double u : {0.3, -0.7, 2.5, -3.0}) {
    const double values[kNumVars] = {1.3, u, -0.4, 0.25, 0.9, 1.7, 0.01};
    std::vector<Profile> profiles;
    for (double v : values) profiles.push_back(polynomial(v, 0.0, 0.0));
    const Pencil p = reconstruct<TypeParam>(70, profiles, 0.4);  // 70 > one PPM chunk
    for (int q = 0; q < kNumVars; ++q)
      for (int m = p.first(); m <= p.last(); ++m) {
        EXPECT_EQ(p.left.var[q][m], values[q]) << "var " << q << " interface " << m << " u " << u;
        EXPECT_EQ(p.right.var[q][m], values[q]) << "var " << q << " interface " << m << " u " << u;
      }
  }
}

TYPED_TEST(Traced, GivenAnEntropyWaveInUniformFlow_WhenTraced_ThenTheUpwindStateIsTheExactTimeAverage) {
  // Density and the advected quantities vary, velocity and pressure are uniform: the exact
  // interface value averaged over Δt is the cell-average profile's mean over [x − uΔt, x] (u > 0),
  // which PLM reproduces for linear data and PPM for quadratic data.
  const bool quadratic = std::is_same_v<TypeParam, ReconPPM>;
  const double c2 = quadratic ? 0.2 : 0.0;
  const double dtdx = 0.3;
  for (const double u : {0.4, -0.6}) {
    // Monotone over the whole pencil (no extremum for the limiters to clip).
    std::vector<Profile> profiles = {polynomial(1.0, 0.3, c2),   polynomial(u, 0.0, 0.0),
                                     polynomial(0.1, -0.4, -c2), polynomial(0.2, 0.5, -0.5 * c2),
                                     polynomial(1.0, 0.0, 0.0),  polynomial(2.0, -0.7, c2),
                                     polynomial(0.3, 0.6, c2)};
    const Pencil p = reconstruct<TypeParam>(32, profiles, dtdx);
    const double h = p.h(), shift = u * dtdx * h;  // distance the flow moves in Δt
    for (const int q : {int{kRho}, int{kVt1}, int{kVt2}, int{kPencilBase}, kPencilBase + 1}) {
      const Profile& f = profiles[static_cast<std::size_t>(q)];
      for (int m = p.first(); m <= p.last(); ++m) {
        // Mean of the polynomial over [x − shift, x] (or [x, x − shift] for u < 0).
        const double x = p.face(m), centre = x - 0.5 * shift;
        const double exact = f.average(centre, std::fabs(shift));
        const double upwind = u > 0.0 ? p.left.var[q][m] : p.right.var[q][m];
        EXPECT_NEAR(upwind, exact, 1e-13) << "var " << q << " interface " << m << " u " << u;
      }
    }
  }
}

// --- symmetry -----------------------------------------------------------------------------------

// Contact steepening (CW84 eqs. 1.14–1.17) acts on density alone: with the same smeared contact in ρ
// and in a transverse velocity (never steepened) and no tracing, the density's interface states
// are steeper than the velocity's at the contact when it is on, and the velocity's bit for bit when
// it is off (hydro.ppm_steepening = false, ENZO's PPMSteepeningParameter = 0).
TEST(Ppm, GivenASmearedContact_WhenSteepeningIsOff_ThenDensityIsReconstructedLikeAnUnsteepenedVariable) {
  const int n = 32;
  Pencil p(n, ReconPPM::ghosts);
  for (int j = 0; j < p.cells; ++j) {
    const double x = p.centre(j), profile = 1.0 + 0.5 * (1.0 + std::tanh((x - 0.5) / (1.5 * p.h())));
    p.w.var[kRho][j] = profile;
    p.w.var[kVt1][j] = profile;
    p.w.var[kVn][j] = 0.3;
    p.w.var[kVt2][j] = 0.0;
    p.w.var[kP][j] = 1.0;  // uniform pressure: a contact
    p.w.var[kPencilBase][j] = 0.0;
    p.w.var[kPencilBase + 1][j] = 0.0;
  }
  ReconContext on{kGamma, 0.0};
  ReconContext off = on;
  off.steepening = false;
  ReconPPM::reconstruct(p.w, p.first(), p.last(), off, p.left, p.right);
  for (int m = p.first(); m <= p.last(); ++m) {
    EXPECT_EQ(p.left.var[kRho][m], p.left.var[kVt1][m]) << "interface " << m;
    EXPECT_EQ(p.right.var[kRho][m], p.right.var[kVt1][m]) << "interface " << m;
  }
  ReconPPM::reconstruct(p.w, p.first(), p.last(), on, p.left, p.right);
  // Steeper: in the cells at the contact the parabola rises more from its low face to its high face
  // (the faces pulled toward the neighbours' linear profiles) in ρ than in the unsteepened copy.
  const int mid = p.first() + n / 2;  // the face at x = 0.5
  int steepened = 0;
  for (int m = mid - 2; m <= mid + 2; ++m) {
    const double inside_rho = p.left.var[kRho][m + 1] - p.right.var[kRho][m];
    const double inside_vt = p.left.var[kVt1][m + 1] - p.right.var[kVt1][m];
    EXPECT_GE(std::fabs(inside_rho), std::fabs(inside_vt) - 1e-15) << "cell right of interface " << m;
    if (std::fabs(inside_rho) > std::fabs(inside_vt) + 1e-3) ++steepened;
  }
  EXPECT_GE(steepened, 1);
}


TYPED_TEST(AnyRecon, GivenAPencilAndItsMirrorImage_WhenReconstructed_ThenTheStatesAreMirroredBitForBit) {
  // Rough data with a shock, a contact, smooth parts and flow both ways, sub- and supersonic.
  const int n = 80;
  Pencil p(n, TypeParam::ghosts), mirror(n, TypeParam::ghosts);
  for (int j = 0; j < p.cells; ++j) {
    const double x = p.centre(j);
    const double shock = x < 0.3 ? 1.0 : 0.0, contact = x < 0.6 ? 1.0 : 0.0;
    p.w.var[kRho][j] = 0.2 + 0.8 * shock + 0.5 * contact + 0.1 * std::sin(17.0 * x);
    p.w.var[kVn][j] = 1.9 * shock - 0.4 + 0.8 * std::sin(9.0 * x) - 2.0 * (x > 0.85 ? 1.0 : 0.0);
    p.w.var[kVt1][j] = std::cos(5.0 * x) + contact;
    p.w.var[kVt2][j] = 0.3 * x;
    p.w.var[kP][j] = 0.1 + 3.0 * shock + 0.05 * std::sin(23.0 * x);
    p.w.var[kPencilBase][j] = contact + 0.2 * std::sin(3.0 * x);
    p.w.var[kPencilBase + 1][j] = x * x;
  }
  for (int q = 0; q < kNumVars; ++q)
    for (int j = 0; j < p.cells; ++j) mirror.w.var[q][p.cells - 1 - j] = q == kVn ? -p.w.var[q][j] : p.w.var[q][j];
  for (const double dtdx : {0.0, 0.35}) {
    const ReconContext ctx{kGamma, dtdx};
    TypeParam::reconstruct(p.w, p.first(), p.last(), ctx, p.left, p.right);
    TypeParam::reconstruct(mirror.w, mirror.first(), mirror.last(), ctx, mirror.left, mirror.right);
    // Interface m of the pencil is interface cells − m of the mirror, with left and right swapped.
    for (int q = 0; q < kNumVars; ++q)
      for (int m = p.first(); m <= p.last(); ++m) {
        const int mm = p.cells - m;
        const double sign = q == kVn ? -1.0 : 1.0;
        EXPECT_EQ(mirror.left.var[q][mm], sign * p.right.var[q][m]) << "var " << q << " interface " << m;
        EXPECT_EQ(mirror.right.var[q][mm], sign * p.left.var[q][m]) << "var " << q << " interface " << m;
      }
  }
}

}  // namespace
