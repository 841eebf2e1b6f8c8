// Self-gravity and particles on the root grid against analytic answers: the potential of a sine
// wave (second order) and of a uniform sphere, a two-body orbit's energy and momentum, the
// growth rate of the Jeans instability; and a hydro run that allocates nothing of gravity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>

#include "run_problem.hpp"
#include "strata/core/error.hpp"

using namespace strata;

namespace {
constexpr double kPi = std::numbers::pi;
// Limits are the measured values (printed by each test, quoted in docs/gravity.md) plus this margin:
// the solves are deterministic on one rank (-ffp-contract=off); the margin absorbs changes of
// compiler or platform.
constexpr double kMargin = 0.03;
// |amplitude ratio + 1| of the stable Jeans wave after half a period, measured.
constexpr double kStableJeansDeviation = 3.2765e-5;

std::unique_ptr<Simulation> make(const std::string& file, std::vector<std::string> sets, const std::string& name) {
  sets.push_back("output.dir=\"" + test::temp_output(name) + "\"");
  sets.push_back("output.progress_interval=0");
  Params params = test::load_test_parameters(file, sets);
  return std::make_unique<Simulation>(params, Comm::world());
}

struct Errors {
  double phi = 0, g = 0;  // max |error| relative to the analytic amplitude
};

// Sine potential: φ = −4πGρ0A sin(kx)/k², g = 4πGρ0A cos(kx)/k (point values at cell centres).
Errors sine_errors(Index cells) {
  auto sim = make("problems/gravity/sine_potential.toml", {"domain.root_dims=[" + std::to_string(cells) + ", 1, 1]"},
                  "sine" + std::to_string(cells));
  const Level* g = sim->gravity_level();
  EXPECT_NE(g, nullptr);
  const double k = 2 * kPi, amp = 4 * kPi * 1.0 * 0.1;
  Errors e;
  for (int p : g->local_patches()) {
    const FieldSet& w = g->data(p);
    for_each_cell(g->box(p), [&](Index i, Index j, Index kk) {
      const double x = g->centre(0, i);
      e.phi = std::max(e.phi, std::fabs(w(Simulation::kPotential, i, j, kk) + amp * std::sin(k * x) / (k * k)) / (amp / (k * k)));
      e.g = std::max(e.g, std::fabs(w(Simulation::kAcceleration, i, j, kk) - amp * std::cos(k * x) / k) / (amp / k));
    });
  }
  e.phi = Comm::world().max(e.phi);
  e.g = Comm::world().max(e.g);
  return e;
}
}  // namespace

TEST(GravitySine, GivenASineDensity_ThenPotentialAndAccelerationConvergeAtSecondOrder) {
  const Errors a = sine_errors(32), b = sine_errors(64);
  std::printf("sine potential: max relative error phi %.3e (32 cells) %.3e (64), order %.2f; g %.3e %.3e, order %.2f\n",
              a.phi, b.phi, std::log2(a.phi / b.phi), a.g, b.g, std::log2(a.g / b.g));
  // Measured: φ 1.600e-3 → 4.012e-4, g 4.792e-3 → 1.203e-3 (orders 2.00, 1.99): limits with kMargin.
  EXPECT_LT(a.phi, 1.600e-3 * (1 + kMargin));
  EXPECT_LT(b.phi, 4.012e-4 * (1 + kMargin));
  EXPECT_LT(a.g, 4.792e-3 * (1 + kMargin));
  EXPECT_LT(b.g, 1.203e-3 * (1 + kMargin));
  EXPECT_GT(std::log2(a.phi / b.phi), 1.8);
  EXPECT_GT(std::log2(a.g / b.g), 1.8);
}

TEST(GravitySphere, GivenAUniformSphereWithIsolatedBoundaries_ThenPotentialAndForceMatchTheAnalyticOnes) {
  auto sim = make("problems/gravity/uniform_sphere.toml", {}, "sphere");
  const Level* g = sim->gravity_level();
  ASSERT_NE(g, nullptr);
  const double R = 0.25, rho = 1.0, dx = g->dx(0);
  // The mass on the grid (the sampled sphere), so the exterior check sees the solver's error only.
  double mass = 0;
  for (int p : g->local_patches())
    for_each_cell(g->box(p), [&](Index i, Index j, Index k) {
      mass += (sim->root().data(p)(hydro::kDensity, i, j, k) - 1e-3) * dx * dx * dx;
    });
  mass = Comm::world().sum(mass);
  double phi_err = 0, g_err = 0;
  for (int p : g->local_patches()) {
    const FieldSet& w = g->data(p);
    for_each_cell(g->box(p), [&](Index i, Index j, Index k) {
      const double x = g->centre(0, i) - 0.5, y = g->centre(1, j) - 0.5, z = g->centre(2, k) - 0.5;
      const double r = std::sqrt(x * x + y * y + z * z);
      const double exact = r <= R ? -2 * kPi * rho * (R * R - r * r / 3) : -mass / r;
      phi_err = std::max(phi_err, std::fabs(w(Simulation::kPotential, i, j, k) - exact) / (2 * kPi * rho * R * R));
      if (r > R + 2 * dx) {
        const double gr = -(w(Simulation::kAcceleration, i, j, k) * x + w(Simulation::kAcceleration + 1, i, j, k) * y +
                            w(Simulation::kAcceleration + 2, i, j, k) * z) / r;
        g_err = std::max(g_err, std::fabs(gr - mass / (r * r)) / (mass / (r * r)));
      }
    });
  }
  phi_err = Comm::world().max(phi_err);
  g_err = Comm::world().max(g_err);
  std::printf("uniform sphere 32^3: max |phi error| %.4e of the central depth; radial g outside R + 2dx within %.4e\n",
              phi_err, g_err);
  // Measured 1.8491e-3 and 1.0128e-2: limits with kMargin on top.
  EXPECT_LT(phi_err, 1.8491e-3 * (1 + kMargin));
  EXPECT_LT(g_err, 1.0128e-2 * (1 + kMargin));
}

namespace {
struct Orbit {
  double energy = 0, momentum = 0, turns = 0, rmin = 0, rmax = 0;
  long long steps = 0;
};
// Runs two_body.toml (with `sets`) to its stop time; the largest relative change of the energy
// (kinetic + −G m²/r), of the total momentum relative to one particle's, and the orbits turned.
Orbit two_body_orbit(const std::vector<std::string>& sets, const std::string& name, std::unique_ptr<Simulation>& keep) {
  keep = make("problems/gravity/two_body.toml", sets, name);
  Simulation* sim = keep.get();
  const Particles* parts = sim->particles();
  EXPECT_NE(parts, nullptr);
  const double m = 0.5, v0 = std::sqrt(m / (2 * 0.5));
  auto gather = [&](std::array<double, 3> x[2], std::array<double, 3> v[2]) {
    std::vector<double> buf(12, 0.0);
    for (std::size_t i = 0; i < parts->size(); ++i) {
      const auto n = static_cast<std::size_t>(parts->ids()[i]);
      for (int d = 0; d < 3; ++d) {
        buf[6 * n + static_cast<std::size_t>(d)] = parts->position(d)[i];
        buf[6 * n + 3 + static_cast<std::size_t>(d)] = parts->velocity(d)[i];
      }
    }
    Comm::world().sum(buf);
    for (std::size_t n = 0; n < 2; ++n)
      for (std::size_t d = 0; d < 3; ++d) {
        x[n][d] = buf[6 * n + d];
        v[n][d] = buf[6 * n + 3 + d];
      }
  };
  auto energy = [&](double* momentum, double* radius, double* angle) {
    std::array<double, 3> x[2], v[2];
    gather(x, v);
    double ke = 0, r2 = 0;
    for (std::size_t d = 0; d < 3; ++d) {
      ke += 0.5 * m * (v[0][d] * v[0][d] + v[1][d] * v[1][d]);
      r2 += (x[0][d] - x[1][d]) * (x[0][d] - x[1][d]);
      momentum[d] = m * (v[0][d] + v[1][d]);
    }
    *radius = std::sqrt(r2);
    *angle = std::atan2(x[0][1] - x[1][1], x[0][0] - x[1][0]);
    return ke - m * m / *radius;
  };
  double p[3], r, angle;
  const double e0 = energy(p, &r, &angle);
  Orbit o;
  o.rmin = o.rmax = r;
  double last = angle;
  while (sim->time() < sim->params().get_real("time.stop_time")) {
    sim->step();
    const double e = energy(p, &r, &angle);
    o.energy = std::max(o.energy, std::fabs(e - e0) / std::fabs(e0));
    for (double q : p) o.momentum = std::max(o.momentum, std::fabs(q) / (m * v0));
    o.rmin = std::min(o.rmin, r);
    o.rmax = std::max(o.rmax, r);
    double d = angle - last;
    if (d < -kPi) d += 2 * kPi;
    if (d > kPi) d -= 2 * kPi;
    o.turns += d / (2 * kPi);
    last = angle;
  }
  o.steps = sim->cycle();
  return o;
}
}  // namespace

TEST(GravityTwoBody, GivenACircularOrbit_WhenRunForTenOrbits_ThenEnergyIsKeptTo1e3AndMomentumToRoundOff) {
  std::unique_ptr<Simulation> sim;
  const Orbit o = two_body_orbit({}, "two_body", sim);
  std::printf("two-body, %lld steps, %.3f orbits: max |dE/E| %.3e, max |total momentum| %.3e of m v, separation "
              "%.5f..%.5f\n", o.steps, o.turns, o.energy, o.momentum, o.rmin, o.rmax);
  EXPECT_GT(o.turns, 9.5);
  EXPECT_LE(o.energy, 4.976e-4 * (1 + kMargin));  // measured 4.976e-4
  EXPECT_LE(o.momentum, 2e-13);                    // round-off (measured 5.9e-14)
  EXPECT_GT(sim->timers().calls("particle_kick"), 2 * sim->cycle() - 1);
}

TEST(GravityCoupling, GivenGasAndParticlesInAPeriodicBox_ThenTheTotalMomentumIsConservedToRoundOff) {
  // The gas feels g at its cell centres and gravitates from them; the particles deposit and read
  // g with one kernel; with a symmetric Green's function and an antisymmetric gradient every pair
  // force (gas–gas, gas–particle, particle–particle) is equal and opposite.
  auto sim = make("problems/gravity/two_body.toml",
                  {"domain.boundary.x=[\"periodic\", \"periodic\"]", "domain.boundary.y=[\"periodic\", \"periodic\"]",
                   "domain.boundary.z=[\"periodic\", \"periodic\"]", "gravity.boundary=\"periodic\"", "hydro.enabled=true", "gravity.gas=true",
                   "problem.two_body.gas_density=0.05", "problem.two_body.gas_pressure=0.01", "problem.two_body.mass_ratio=0.5",
                   "time.max_cycles=40"},
                  "coupling");
  auto momentum = [&](double* gas) {
    const Totals t = sim->totals();
    std::array<double, 3> p{t.momentum[0], t.momentum[1], t.momentum[2]};
    std::vector<double> mine(3, 0.0);
    const Particles& parts = *sim->particles();
    for (std::size_t i = 0; i < parts.size(); ++i)
      for (int d = 0; d < 3; ++d) mine[static_cast<std::size_t>(d)] += parts.masses()[i] * parts.velocity(d)[i];
    Comm::world().sum(mine);
    *gas = std::max({std::fabs(t.momentum[0]), std::fabs(t.momentum[1]), std::fabs(t.momentum[2])});
    for (std::size_t d = 0; d < 3; ++d) p[d] += mine[d];
    return p;
  };
  double gas0 = 0, gas = 0;
  const auto p0 = momentum(&gas0);
  sim->run();
  const auto p1 = momentum(&gas);
  const double scale = 0.5 * std::sqrt(0.5 / (2 * 0.5));  // one particle's momentum
  double change = 0;
  for (std::size_t d = 0; d < 3; ++d) change = std::max(change, std::fabs(p1[d] - p0[d]) / scale);
  std::printf("gas + particles, periodic, %lld steps: gas momentum reached %.3e of m v; total momentum changed by %.3e\n",
              sim->cycle(), gas / scale, change);
  EXPECT_GT(gas / scale, 1e-3);  // the gas did take momentum from the particles
  EXPECT_LT(change, 1e-13);
}

TEST(GravityAmr, GivenTheTwoBodyOrbitInsideARefinedLevel_ThenTheParticlesUseItsForceAndKeepEnergyAndMomentum) {
  // Three orbits with the particles owned by a level of twice the root's resolution.
  std::unique_ptr<Simulation> sim;
  // (particles-only runs are uniform grids: the gas is on, decoupled, as before that mode existed)
  const Orbit o = two_body_orbit({"hydro.enabled=true", "amr.max_level=1", "amr.criteria.region.boxes=[0.25,0.25,0.25,0.75,0.75,0.75]",
                                  "mesh.max_patch_size=32", "time.stop_time=6.6643244"},
                                 "two_body_amr", sim);
  std::printf("two-body on a refined level, %lld steps, %.3f orbits: max |dE/E| %.3e, max |total momentum| %.3e of m v, "
              "separation %.5f..%.5f\n", o.steps, o.turns, o.energy, o.momentum, o.rmin, o.rmax);
  EXPECT_EQ(sim->num_levels(), 2);
  for (std::size_t i = 0; i < sim->particles()->size(); ++i) EXPECT_EQ(sim->particles()->level(i), 1);
  EXPECT_GT(o.turns, 2.9);
  EXPECT_LE(o.energy, 8.605e-4 * (1 + kMargin));  // measured 8.605e-4
  // Not round-off here: the refined level's potential has Dirichlet values from the parent (and a
  // multigrid tolerance), so the pair forces are not exactly antisymmetric: measured 1.423e-8.
  EXPECT_LE(o.momentum, 1.423e-8 * (1 + kMargin));
}

TEST(GravityAmr, GivenTheTwoBodyOrbitInsideARefinedLevelWithLevelSteps_ThenTheLevelSubCyclesAndKeepsTheEnergyOfRootSteps) {
  // Ten orbits (separation 4 root cells, 8 refined ones) with the particles owned by a static
  // refined level. With particles.timestep = "levels" the particles take the refined level's
  // steps, two per root step (the root step is limited by them on the root's mesh only): opening
  // and closing kicks in each root step and in each refined step, where the scheme in which every
  // particle took root steps kicked twice per root step. Sub-cycling must not cost accuracy: the
  // energy is kept as well as with particles.timestep = "root" (one refined step per root step).
  const std::vector<std::string> sets = {"hydro.enabled=true", "amr.max_level=1", "amr.criteria.region.boxes=[0.25,0.25,0.25,0.75,0.75,0.75]",
                                         "mesh.max_patch_size=32", "problem.two_body.separation=0.25", "time.stop_time=7.8539816"};
  auto with = [&](const char* mode) {
    std::vector<std::string> s = sets;
    s.push_back(std::string("particles.timestep=\"") + mode + "\"");
    return s;
  };
  std::unique_ptr<Simulation> sim, ref;
  const Orbit o = two_body_orbit(with("levels"), "two_body_level_steps", sim);
  const Orbit r = two_body_orbit(with("root"), "two_body_root_steps", ref);
  const double kicks = double(sim->timers().calls("particle_kick"));
  std::printf("two-body on a refined level, level steps: %lld root steps, %.2f kicks per root step, %.3f orbits, max |dE/E| "
              "%.3e, max |total momentum| %.3e of m v, separation %.5f..%.5f; root steps: %lld, max |dE/E| %.3e\n",
              o.steps, kicks / double(o.steps), o.turns, o.energy, o.momentum, o.rmin, o.rmax, r.steps, r.energy);
  EXPECT_EQ(sim->num_levels(), 2);
  for (std::size_t i = 0; i < sim->particles()->size(); ++i) EXPECT_EQ(sim->particles()->level(i), 1);
  EXPECT_GE(kicks, 6.0 * double(o.steps) - 2.0);  // the last root step may end with one refined step
  EXPECT_LT(double(o.steps), 0.75 * double(r.steps));
  EXPECT_GT(o.turns, 9.9);
  // The nested-grid force, not the steps, sets it (as with root steps): measured 8.683e-3 (root
  // steps 8.866e-3), momentum 2.420e-10.
  EXPECT_LE(o.energy, 8.683e-3 * (1 + kMargin));
  EXPECT_LE(o.energy, 1.1 * r.energy);
  EXPECT_LE(o.momentum, 2.420e-10 * (1 + kMargin));
}

namespace {
// The amplitude of the cos(kx) mode of δ = ρ/ρ0 − 1 (collective).
double jeans_amplitude(const Simulation& sim) {
  const Level& level = sim.root();
  double s = 0;
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      s += (level.data(p)(hydro::kDensity, i, j, k) - 1.0) * std::cos(2 * kPi * level.centre(0, i));
    });
  return 2.0 * Comm::world().sum(s) / double(level.cells());
}
}  // namespace

TEST(GravityJeans, GivenAnUnstableWavelengthAt64CellsPerWavelength_ThenTheGrowthRateIsWithin2PercentOfLinearTheory) {
  auto sim = make("problems/gravity/jeans.toml", {}, "jeans");
  const double rate = 2 * kPi * std::sqrt(3.0);  // sqrt(4πGρ0 − c²k²) with 4πGρ0 = 4c²k²
  const double a0 = jeans_amplitude(*sim), t0 = sim->time();
  // Least-squares slope of ln(amplitude) against time over the run.
  double st = 0, sa = 0, stt = 0, sta = 0;
  int n = 0;
  while (sim->time() < sim->params().get_real("time.stop_time")) {
    sim->step();
    const double t = sim->time() - t0, la = std::log(jeans_amplitude(*sim) / a0);
    st += t;
    sa += la;
    stt += t * t;
    sta += t * la;
    ++n;
  }
  const double fit = (n * sta - st * sa) / (n * stt - st * st);
  const double endpoint = std::log(jeans_amplitude(*sim) / a0) / (sim->time() - t0);
  std::printf("Jeans, 64 cells per wavelength, lambda = 2 lambda_J: growth rate %.5f (fit), %.5f (end point), linear "
              "theory %.5f: relative error %.4e (fit), %.4e (end point)\n", fit, endpoint, rate, std::fabs(fit - rate) / rate,
              std::fabs(endpoint - rate) / rate);
  // Measured −1.118e-3 (fit) and −1.139e-3 (end point): limits with kMargin on top.
  EXPECT_LT(std::fabs(fit - rate) / rate, 1.118e-3 * (1 + kMargin));
  EXPECT_LT(std::fabs(endpoint - rate) / rate, 1.139e-3 * (1 + kMargin));
}

TEST(GravityJeans, GivenAStableWavelength_ThenTheDensityOscillatesAtTheJeansFrequency) {
  // λ = λ_J / 2: ω = sqrt(c²k² − 4πGρ0) = c k sqrt(3/4); half a period from rest flips the sign.
  const double G = kPi / 4;  // 4πGρ0 = c²k² / 4 with c = 1, k = 2π
  const double omega = 2 * kPi * std::sqrt(0.75);
  auto sim = make("problems/gravity/jeans.toml",
                  {"gravity.gravitational_constant=" + std::to_string(G), "problem.jeans.growing_mode=false",
                   "time.stop_time=" + std::to_string(kPi / omega)},
                  "jeans_stable");
  const double a0 = jeans_amplitude(*sim);
  sim->run();
  const double ratio = jeans_amplitude(*sim) / a0;
  std::printf("Jeans, stable lambda = lambda_J/2, after half a period: amplitude ratio %.6f (linear theory -1; |ratio + 1| "
              "%.4e)\n", ratio, std::fabs(ratio + 1.0));
  EXPECT_NEAR(ratio, -1.0, kStableJeansDeviation * (1 + kMargin));
}

TEST(GravityOff, GivenAHydroProblem_ThenNothingOfGravityIsAllocatedOrCalled) {
  auto sim = test::run_problem("problems/hydro/sod.toml", {"time.max_cycles=5"}, "no_gravity");
  EXPECT_EQ(sim->gravity_level(), nullptr);
  EXPECT_EQ(sim->particles(), nullptr);
  for (const char* t : {"gravity_deposit", "gravity_poisson", "gravity_accel", "gravity_source", "particle_kick"})
    EXPECT_EQ(sim->timers().calls(t), 0) << t;
}

TEST(GravityInput, GivenInconsistentGravityKeys_ThenLoadingFailsNamingTheKey) {
  auto error = [](const std::string& file, const std::vector<std::string>& sets) {
    try {
      load_parameters(test::problem_path(file), sets);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("problems/gravity/jeans.toml", {"domain.boundary.x=[\"outflow\", \"outflow\"]"}).find("gravity.boundary"),
            std::string::npos);
  EXPECT_NE(error("problems/gravity/two_body.toml", {"gravity.boundary=\"periodic\""}).find("periodic gravity needs"),
            std::string::npos);
  EXPECT_NE(error("problems/gravity/two_body.toml", {"gravity.enabled=false"}).find("particles.enabled"), std::string::npos);
  EXPECT_NE(error("problems/gravity/jeans.toml", {"gravity.gradient_order=3"}).find("must be 2 or 4"), std::string::npos);
  EXPECT_NE(error("problems/gravity/two_body.toml", {"domain.hi=[1.0, 2.0, 1.0]"}).find("cubic"), std::string::npos);
}

TEST(GravityProblems, EveryGravityParameterFileSetsUpAndCitesItsSource) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::problem_path("problems/gravity"))) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    std::ifstream in(entry.path());
    std::string header;
    for (std::string line; std::getline(in, line) && line.rfind("#", 0) == 0;) header += line + "\n";
    EXPECT_TRUE(std::regex_search(header, std::regex("(19|20)[0-9][0-9]")))
        << entry.path().filename() << " does not open with a comment citing its source";
    std::unique_ptr<Simulation> sim;
    ASSERT_NO_THROW(sim = make("problems/gravity/" + entry.path().filename().string(), {"time.max_cycles=1"},
                               "setup_" + entry.path().stem().string()))
        << entry.path().filename();
    // The initial solve gives a finite potential with a well somewhere (every file holds a mass).
    const Level* g = sim->gravity_level();
    ASSERT_NE(g, nullptr) << entry.path().filename();
    double lowest = HUGE_VAL;
    int bad = 0;
    for (int p : g->local_patches())
      for_each_cell(g->box(p), [&](Index i, Index j, Index k) {
        const double phi = g->data(p)(Simulation::kPotential, i, j, k);
        if (!std::isfinite(phi)) ++bad;
        lowest = std::min(lowest, phi);
      });
    EXPECT_EQ(Comm::world().sum(std::int64_t(bad)), 0) << entry.path().filename();
    EXPECT_LT(Comm::world().min(lowest), 0.0) << entry.path().filename();
  }
  EXPECT_GE(files, 4);
}

TEST(GravityAmr, GivenACompactMassInAStaticRefinedRegion_ThenTheForceFollowsInverseSquareOnEveryLevel) {
  auto sim = make("problems/gravity/point_mass.toml", {}, "point_mass");
  ASSERT_EQ(sim->num_levels(), 3);
  const double radius = 0.025, background = 1e-3;
  // The gravitating mass from the root (which holds the average of the finer levels).
  const Level& root = sim->root();
  double mass = 0;
  for (int p : root.local_patches())
    for_each_cell(root.box(p), [&](Index i, Index j, Index k) {
      mass += (root.data(p)(hydro::kDensity, i, j, k) - background) * root.dx(0) * root.dx(1) * root.dx(2);
    });
  mass = Comm::world().sum(mass);
  // Per level: the largest |g r² / GM − 1| over its composite cells beyond 2 of its cells from the
  // mass, apart from the layer next to its coarse-fine faces, and in that layer.
  std::vector<double> inner(3, 0.0), face(3, 0.0);
  // And the issue's measure: the rms of g r² / GM − 1 over all of a level's composite cells
  // beyond 2 of its cells from the mass, the coarse–fine layer included.
  std::vector<double> square(3, 0.0), count(3, 0.0);
  for (int l = 0; l < 3; ++l) {
    const Level* g = sim->gravity_level(l);
    ASSERT_NE(g, nullptr);
    std::vector<Box> covers;
    if (l + 1 < 3)
      for (const Box& b : sim->hierarchy().level(l + 1).boxes()) covers.push_back(b.coarsened(sim->hierarchy().refinement_ratio()));
    auto on_level = [&](IntVect c) {
      for (const Box& b : g->boxes())
        if (b.contains(c)) return true;
      return false;
    };
    const double dx = g->dx(0);
    for (int p : g->local_patches()) {
      const FieldSet& w = g->data(p);
      for_each_cell(g->box(p), [&](Index i, Index j, Index k) {
        for (const Box& b : covers)
          if (b.contains(IntVect{i, j, k})) return;
        const double x = g->centre(0, i) - 0.5, y = g->centre(1, j) - 0.5, z = g->centre(2, k) - 0.5;
        const double r = std::sqrt(x * x + y * y + z * z);
        if (r <= radius + 2 * dx) return;
        bool at_face = false;
        for (int d = 0; d < 3 && l > 0; ++d)
          for (int s : {-1, 1}) {
            IntVect c{i, j, k};
            c[d] += s;
            at_face = at_face || !on_level(c);
          }
        const double gr = -(w(Simulation::kAcceleration, i, j, k) * x + w(Simulation::kAcceleration + 1, i, j, k) * y +
                            w(Simulation::kAcceleration + 2, i, j, k) * z) / r;
        double& worst = (at_face ? face : inner)[static_cast<std::size_t>(l)];
        worst = std::max(worst, std::fabs(gr * r * r / mass - 1.0));
        square[static_cast<std::size_t>(l)] += (gr * r * r / mass - 1.0) * (gr * r * r / mass - 1.0);
        count[static_cast<std::size_t>(l)] += 1.0;
      });
    }
    square[static_cast<std::size_t>(l)] = Comm::world().sum(square[static_cast<std::size_t>(l)]);
    count[static_cast<std::size_t>(l)] = Comm::world().sum(count[static_cast<std::size_t>(l)]);
    inner[static_cast<std::size_t>(l)] = Comm::world().max(inner[static_cast<std::size_t>(l)]);
    face[static_cast<std::size_t>(l)] = Comm::world().max(face[static_cast<std::size_t>(l)]);
  }
  std::printf("point mass, 32^3 + 2 levels: max |g r^2 / GM - 1| beyond 2 cells of the mass: level 0 %.3e, level 1 %.3e, "
              "level 2 %.3e; in the cell layer at coarse-fine faces: level 1 %.3e, level 2 %.3e\n",
              inner[0], inner[1], inner[2], face[1], face[2]);
  std::vector<double> rms(3, 0.0);
  for (std::size_t l = 0; l < 3; ++l) rms[l] = std::sqrt(square[l] / count[l]);
  std::printf("point mass: rms |g r^2 / GM - 1| beyond 2 cells, coarse-fine layer included: level 0 %.3e (%0.f cells), "
              "level 1 %.3e (%0.f), level 2 %.3e (%0.f)\n", rms[0], count[0], rms[1], count[1], rms[2], count[2]);
  // Measured per level (docs/gravity.md): limits with kMargin on top.
  const double rms_measured[3] = {1.276e-3, 7.167e-3, 6.498e-3}, inner_measured[3] = {1.013e-2, 1.374e-2, 5.006e-3};
  for (std::size_t l = 0; l < 3; ++l) {
    EXPECT_LE(rms[l], rms_measured[l] * (1 + kMargin)) << "level " << l;
    EXPECT_LT(inner[l], inner_measured[l] * (1 + kMargin)) << "level " << l;
  }
  // The Dirichlet values there are the parent potential by limited linear interpolation (O(Δx²)).
  EXPECT_LT(face[1], 4.346e-2 * (1 + kMargin));
  EXPECT_LT(face[2], 3.860e-2 * (1 + kMargin));
  EXPECT_EQ(sim->timers().calls("gravity_poisson"), 3);
}

TEST(GravityAmr, GivenTheJeansWaveWithARefinedMiddleHalf_ThenTheGrowthRateIsStillWithin2PercentOfLinearTheory) {
  // The refined level (twice the resolution over half the box, sub-cycled) solves its own
  // potential with boundary values from the root; the root holds the restricted density.
  auto sim = make("problems/gravity/jeans.toml", {"amr.max_level=1", "amr.criteria.region.boxes=[0.25, 0, 0, 0.75, 1, 1]"},
                  "jeans_amr");
  ASSERT_EQ(sim->num_levels(), 2);
  const double rate = 2 * kPi * std::sqrt(3.0);
  const double a0 = jeans_amplitude(*sim);
  sim->run();
  const double measured = std::log(jeans_amplitude(*sim) / a0) / sim->time();
  std::printf("Jeans with a refined middle half (64 + 2x): growth rate %.5f, linear theory %.5f: relative error %.4e\n",
              measured, rate, std::fabs(measured - rate) / rate);
  EXPECT_LT(std::fabs(measured - rate) / rate, 9.603e-4 * (1 + kMargin));  // measured −9.603e-4
  EXPECT_GT(sim->timers().calls("gravity_poisson"), 2 * sim->cycle());
}

TEST(GravitySnapshot, GivenAGravityRunWithParticles_ThenItsSnapshotHoldsThePotentialAndTheParticles) {
  auto sim = test::run_problem("problems/gravity/two_body.toml", {"time.max_cycles=3"}, "snapshot_particles");
  const io::SnapshotData s = io::read_snapshot(sim->last_output());
  ASSERT_EQ(s.levels.size(), 1u);
  ASSERT_TRUE(s.levels[0].fields.count("potential"));
  EXPECT_LT(*std::min_element(s.levels[0].fields.at("potential").begin(), s.levels[0].fields.at("potential").end()), 0.0);
  ASSERT_TRUE(s.has_particles);
  ASSERT_EQ(s.particle_id.size(), 2u);
  EXPECT_EQ(s.particle_id[0], 0);
  EXPECT_EQ(s.particle_id[1], 1);
  ASSERT_EQ(s.particle_position.size(), 6u);
  ASSERT_EQ(s.particle_velocity.size(), 6u);
  const Particles& p = *sim->particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto n = static_cast<std::size_t>(p.ids()[i]);
    EXPECT_EQ(s.particle_mass[n], p.masses()[i]);
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(s.particle_position[3 * n + static_cast<std::size_t>(d)], p.position(d)[i]);  // bit for bit
      EXPECT_EQ(s.particle_velocity[3 * n + static_cast<std::size_t>(d)], p.velocity(d)[i]);
    }
  }
  // A hydro snapshot has neither.
  auto hydro = test::run_problem("problems/hydro/sod.toml", {"time.max_cycles=2"}, "snapshot_hydro");
  const io::SnapshotData h = io::read_snapshot(hydro->last_output());
  EXPECT_FALSE(h.has_particles);
  EXPECT_FALSE(h.levels[0].fields.count("potential"));
}

namespace {
// Gas energy Σ E ΔV and gravitational energy ½ Σ (ρ − ρ̄) φ ΔV of the root grid (collective).
std::pair<double, double> gas_and_potential_energy(const Simulation& sim) {
  const Level& level = sim.root();
  const Level& g = *sim.gravity_level();
  const double volume = level.dx(0) * level.dx(1) * level.dx(2);
  double e = 0, w = 0, mass = 0;
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      e += level.data(p)(hydro::kEnergy, i, j, k) * volume;
      mass += level.data(p)(hydro::kDensity, i, j, k);
    });
  const double mean = Comm::world().sum(mass) / double(level.cells());
  for (int p : level.local_patches())
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      w += 0.5 * (level.data(p)(hydro::kDensity, i, j, k) - mean) * g.data(p)(Simulation::kPotential, i, j, k) * volume;
    });
  return {Comm::world().sum(e), Comm::world().sum(w)};
}
}  // namespace

// One period of the stable Jeans oscillation (G = π/4): the largest swing of the gravitational
// energy W and the largest drift of gas + gravitational energy from their start, and the start's
// gas energy.
struct JeansEnergy {
  double swing = 0, drift = 0, gas0 = 0;
};
JeansEnergy jeans_energy_over_a_period(const std::vector<std::string>& extra, const std::string& name) {
  const double G = kPi / 4, omega = 2 * kPi * std::sqrt(0.75);
  std::vector<std::string> sets = {"gravity.gravitational_constant=" + std::to_string(G), "problem.jeans.growing_mode=false",
                                   "problem.jeans.amplitude=0.01", "time.stop_time=" + std::to_string(2 * kPi / omega)};
  sets.insert(sets.end(), extra.begin(), extra.end());
  auto sim = make("problems/gravity/jeans.toml", sets, name);
  const auto [e0, w0] = gas_and_potential_energy(*sim);
  JeansEnergy r;
  r.gas0 = e0;
  while (sim->time() < sim->params().get_real("time.stop_time")) {
    sim->step();
    const auto [e, w] = gas_and_potential_energy(*sim);
    r.swing = std::max(r.swing, std::fabs(w - w0));
    r.drift = std::max(r.drift, std::fabs(e + w - e0 - w0));
  }
  return r;
}

TEST(GravityEnergy, GivenTheStableJeansOscillation_ThenGasPlusGravitationalEnergyIsConservedAsTheyExchange) {
  const JeansEnergy r = jeans_energy_over_a_period({}, "jeans_energy");
  std::printf("stable Jeans wave, one period: gravitational energy swings by %.3e, gas + gravitational energy by %.3e "
              "(%.4e of the swing)\n", r.swing, r.drift, r.drift / r.swing);
  EXPECT_LT(r.drift / r.swing, 2.2925e-3 * (1 + kMargin));  // measured 2.2925e-3
}

TEST(GravityEnergy, GivenTheMassFluxEnergySource_ThenGasPlusGravitationalEnergyIsConservedToRoundOff) {
  // −F·∇φ̄ at the faces with φ̄ the step average: Σ_faces F Δφ̄ = Σ_i φ̄_i Δρ_i = ΔW exactly for the
  // FFT's symmetric Green's function (periodic: the mean drops out since Σ Δρ = 0).
  const JeansEnergy r = jeans_energy_over_a_period({"gravity.energy_source=\"mass_flux\""}, "jeans_energy_flux");
  std::printf("stable Jeans wave, one period, mass-flux energy source: gravitational energy swings by %.3e, gas + "
              "gravitational energy by %.3e (%.2e of the swing, %.2e of the gas energy)\n", r.swing, r.drift,
              r.drift / r.swing, r.drift / std::fabs(r.gas0));
  EXPECT_LT(r.drift, 1e-12 * std::fabs(r.gas0));
}

namespace {
// Plummer sphere (problems/gravity/plummer.toml) on an n³ root: the largest |φ − φ_exact| inside
// the truncation radius, relative to the central depth GM/b.
double plummer_error(Index n) {
  const std::string dims = std::to_string(n);
  auto sim = make("problems/gravity/plummer.toml", {"domain.root_dims=[" + dims + "," + dims + "," + dims + "]"},
                  "plummer" + dims);
  const Level* g = sim->gravity_level();
  EXPECT_NE(g, nullptr);
  const double M = sim->params().get_real("problem.plummer.mass"), b = sim->params().get_real("problem.plummer.scale_radius"),
               rt = sim->params().get_real("problem.plummer.truncation_radius");
  const double shift = M * b * b / std::pow(rt * rt + b * b, 1.5);  // the left-out shell (plummer.cpp)
  double err = 0;
  for (int p : g->local_patches()) {
    const FieldSet& w = g->data(p);
    for_each_cell(g->box(p), [&](Index i, Index j, Index k) {
      const double x = g->centre(0, i), y = g->centre(1, j), z = g->centre(2, k);
      const double r2 = x * x + y * y + z * z;
      if (r2 > rt * rt) return;
      const double exact = -M / std::sqrt(r2 + b * b) + shift;
      err = std::max(err, std::fabs(w(Simulation::kPotential, i, j, k) - exact) / (M / b));
    });
  }
  return Comm::world().max(err);
}
}  // namespace

TEST(GravityPlummer, GivenAPlummerSphereWithIsolatedBoundaries_ThenThePotentialConvergesAtSecondOrder) {
  const double coarse = plummer_error(32), fine = plummer_error(64);
  std::printf("Plummer sphere, b = 6.4 and 12.8 cells: max |phi - phi_exact| inside r_t %.3e (32^3), %.3e (64^3) of GM/b, "
              "order %.2f\n", coarse, fine, std::log2(coarse / fine));
  EXPECT_LT(coarse, 5.366e-3 * (1 + kMargin));  // measured 5.366e-3 and 1.396e-3 (order 1.94)
  EXPECT_LT(fine, 1.396e-3 * (1 + kMargin));
  EXPECT_GT(std::log2(coarse / fine), 1.8);
}
