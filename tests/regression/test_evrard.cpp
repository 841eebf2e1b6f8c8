// The Evrard (1988) adiabatic collapse (problems/gravity/evrard.toml) on a coarse AMR hierarchy:
// the initial potential energy against the analytic −(2/3) GM²/R, and the total energy
// K + U + W (W from the solved potential, plus what left through the outflow faces) conserved to
// its measured value + 3%, and the shock radius at t = 0.8 against the 1D PPM solution (Steinmetz &
// Müller 1993). The fast test follows the collapse to t = 0.8 (the first standard output, before the
// bounce); the slow one to t = 3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "run_problem.hpp"

using namespace strata;

namespace {

struct Energies {
  double kinetic = 0, thermal = 0, potential = 0, out = 0;  // out: energy carried through the faces
  double total() const { return kinetic + thermal + potential + out; }
};

// K = Σ |ρv|²/(2ρ) ΔV and U = Σ E ΔV − K over the composite cells; W = ½ Σ (ρ − ρ_a) φ ΔV with φ
// of each cell's own level (the source the solver saw); out = E and φ dm through the faces.
Energies energies(const Simulation& sim) {
  const double ambient = sim.problem().background_density();
  Energies e;
  test::for_each_leaf_cell(sim, [&](const Level& level, int p, Index i, Index j, Index k) {
    const FieldSet& u = level.data(p);
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    const double rho = u(hydro::kDensity, i, j, k);
    double m2 = 0;
    for (int d = 0; d < 3; ++d) m2 += u(hydro::momentum(d), i, j, k) * u(hydro::momentum(d), i, j, k);
    const double kinetic = 0.5 * m2 / rho;
    e.kinetic += kinetic * volume;
    e.thermal += (u(hydro::kEnergy, i, j, k) - kinetic) * volume;
    const double phi = sim.gravity_level(level.index())->data(p)(Simulation::kPotential, i, j, k);
    e.potential += 0.5 * (rho - ambient) * phi * volume;
  });
  std::vector<double> v{e.kinetic, e.thermal, e.potential};
  Comm::world().sum(v);
  const Outflow o = sim.outflow();
  return {v[0], v[1], v[2], o.energy + o.potential};
}

// The shock radius: the mid-point of the largest rise of the mass-weighted v_r between
// neighbouring shells going inwards, in 120 log shells from r = 0.005 to 2 (tools/evrard.py's),
// searched over 0.05 < r < 0.6.
double shock_radius(const Simulation& sim) {
  const int n = 120;
  const double lo = std::log(0.005), hi = std::log(2.0);
  std::vector<double> mass(n, 0.0), momentum(n, 0.0);
  test::for_each_composite_cell(sim, [&](const Level& level, const FieldSet& u, Index i, Index j, Index k, double) {
    const double x[3] = {level.centre(0, i), level.centre(1, j), level.centre(2, k)};
    const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    const int b = static_cast<int>(std::floor((std::log(r) - lo) / (hi - lo) * n));
    if (r <= 0 || b < 0 || b >= n) return;
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    mass[static_cast<std::size_t>(b)] += u(hydro::kDensity, i, j, k) * volume;
    double radial = 0;
    for (int d = 0; d < 3; ++d) radial += u(hydro::momentum(d), i, j, k) * x[d] / r;
    momentum[static_cast<std::size_t>(b)] += radial * volume;
  });
  Comm::world().sum(mass);
  Comm::world().sum(momentum);
  double best = 0, where = 0;
  for (int b = 0; b + 1 < n; ++b) {
    const double r0 = std::exp(lo + (b + 0.5) * (hi - lo) / n), r1 = std::exp(lo + (b + 1.5) * (hi - lo) / n);
    if (r0 < 0.05 || r1 > 0.6 || mass[static_cast<std::size_t>(b)] <= 0 || mass[static_cast<std::size_t>(b + 1)] <= 0) continue;
    const double rise = momentum[static_cast<std::size_t>(b)] / mass[static_cast<std::size_t>(b)] -
                        momentum[static_cast<std::size_t>(b + 1)] / mass[static_cast<std::size_t>(b + 1)];
    if (rise > best) {
      best = rise;
      where = 0.5 * (r0 + r1);
    }
  }
  return where;
}

// The smallest total energy density E over the leaf cells (collective).
double smallest_energy_density(const Simulation& sim) {
  double smallest = HUGE_VAL;
  test::for_each_composite_cell(sim, [&](const Level&, const FieldSet& u, Index i, Index j, Index k, double) {
    smallest = std::min(smallest, u(hydro::kEnergy, i, j, k));
  });
  return Comm::world().min(smallest);
}

struct Collapse {
  Energies start, end;
  double smallest_energy = HUGE_VAL;  // of E over the leaf cells, over the steps
  double worst = 0;  // largest |E(t) − E(0)| / |E(0)| over the steps
  double mass_out = 0;
  double time = 0;
  double shock = 0;
  int levels = 0;
};

Collapse run_evrard(std::vector<std::string> sets, double stop, const std::string& name) {
  sets.push_back("time.stop_time=" + std::to_string(stop));
  sets.push_back("output.times=[]");
  sets.push_back("output.dir=\"" + test::temp_output(name) + "\"");
  sets.push_back("output.progress_interval=0");
  Params params = test::load_test_parameters("problems/gravity/evrard.toml", sets);
  Simulation sim(params, Comm::world());
  Collapse r;
  r.start = energies(sim);
  while (sim.time() < stop) {
    sim.step();
    const Energies e = energies(sim);
    r.worst = std::max(r.worst, std::fabs(e.total() - r.start.total()) / std::fabs(r.start.total()));
    r.smallest_energy = std::min(r.smallest_energy, smallest_energy_density(sim));
    r.levels = std::max(r.levels, sim.num_levels());
  }
  r.end = energies(sim);
  r.mass_out = sim.outflow().mass;
  r.time = sim.time();
  r.shock = shock_radius(sim);
  return r;
}

void report(const char* what, const Collapse& r) {
  std::printf("%s: t = %.3f, up to %d levels; W(0) = %.5f (analytic -2/3), E(0) = %.5f; at the end K = %.4f, U = %.4f, "
              "W = %.4f, through the faces %.2e (mass %.2e); max |E(t) - E(0)| / |E(0)| = %.3e\n",
              what, r.time, r.levels, r.start.potential, r.start.total(), r.end.kinetic, r.end.thermal, r.end.potential,
              r.end.out, r.mass_out, r.worst);
}

}  // namespace

TEST(Evrard, GivenTheCollapse_WhenRunToTheFirstOutput_ThenEnergyIsConservedAndTheShockIsWhereThe1DPPMPutsIt) {
  // The problem file as it is (32³ root on [−2, 2]³, 4 levels: Δx = 0.0078 at the centre).
  const Collapse r = run_evrard({}, 0.8, "evrard_fast");
  report("Evrard 32^3 + 4 levels", r);
  std::printf("Evrard at t = 0.8: shock radius %.4f (1D PPM 0.133, GADGET-4 SPH 0.16); smallest E of a cell over the "
              "run %.3e (the ambient medium's at rest: 5e-7)\n", r.shock, r.smallest_energy);
  EXPECT_NEAR(r.start.potential, -2.0 / 3.0, 0.005 * 2.0 / 3.0);  // the sampled sphere's solved potential
  EXPECT_NEAR(r.start.thermal, 0.05, 1e-3);
  EXPECT_EQ(r.levels, 5);
  // The collapse has turned potential energy into kinetic and thermal energy (SPH at t = 0.8125:
  // W = −1.43, K = 0.36, U = 0.45); measured K = 0.4310, U = 0.4653, W = −1.5121, each within 3% ...
  EXPECT_NEAR(r.end.kinetic, 0.4310, 0.03 * 0.4310);
  EXPECT_NEAR(r.end.thermal, 0.4653, 0.03 * 0.4653);
  EXPECT_NEAR(r.end.potential, -1.5121, 0.03 * 1.5121);
  // ... the total is kept to the measured 1.007e-3 + 3% (the kinetic source of the parent of
  // 6a4ccd5 measures 5.85e-3 here) ...
  EXPECT_LT(r.worst, 1.007e-3 * 1.03);
  // ... and the accretion shock is in the measured shell, 0.1350 (1D PPM 0.133): the shells are 5.1%
  // wide in r, so ±2.5% admits no neighbour (the kinetic source puts it one shell out, 0.1419).
  // The mass-flux source, split between the cells of a face by their masses, leaves every cell's E
  // positive (split in halves, the ambient cells next to the sphere's edge were charged half the
  // work on the sphere's gas and went negative, and 33 000 faces fell back to first-order fluxes by
  // t = 0.8).
  EXPECT_NEAR(r.shock, 0.1350, 0.025 * 0.1350);
  EXPECT_GT(r.smallest_energy, 0.0);
}

namespace {
// The leaf cells of a hierarchy in a fixed order with their mass, gas energy and the potential of
// their own level (collective sums are taken by the caller).
struct Leaf {
  std::vector<double> mass, energy, phi;
};
Leaf leaf_state(const Simulation& sim) {
  Leaf s;
  test::for_each_leaf_cell(sim, [&](const Level& level, int p, Index i, Index j, Index k) {
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    s.mass.push_back(level.data(p)(hydro::kDensity, i, j, k) * volume);
    s.energy.push_back(level.data(p)(hydro::kEnergy, i, j, k) * volume);
    s.phi.push_back(sim.gravity_level(level.index())->data(p)(Simulation::kPotential, i, j, k));
  });
  return s;
}
}  // namespace

TEST(EvrardAmr, GivenTheMassFluxEnergySourceOnTwoLevels_ThenTheGasEnergyChangesByMinusTheSumOfPhiDmOverTheLeafCells) {
  // The scheme's promise on a hierarchy (src/driver/gravity.cpp): with gravity.energy_source =
  // "mass_flux" the gas energy of the leaf cells changes in a root step by exactly −Σ φ̄ Δm, the
  // sum over the leaf cells of their mass change (refluxed) times their own level's step-averaged
  // potential — the first-order change of W — so that K + U + W is conserved as far as the
  // potentials form a symmetric operator. Checked to round-off on the Evrard sphere (16³ root on
  // [−2, 2]³ with reflecting faces, so no mass leaves) with a static level 1 over [−1, 1]³ that
  // the collapse flows through in every direction. The root steps are held short by output times
  // so that level 1 takes one sub-step per root step: then its φ̄ is that of the step's ends.
  std::vector<std::string> sets = {"domain.root_dims=[16,16,16]", "domain.boundary.x=[\"reflecting\",\"reflecting\"]",
                                   "domain.boundary.y=[\"reflecting\",\"reflecting\"]",
                                   "domain.boundary.z=[\"reflecting\",\"reflecting\"]", "amr.max_level=1",
                                   "amr.criteria.overdensity.gas=[]", "amr.criteria.region.boxes=[-1,-1,-1,1,1,1]",
                                   "gravity.energy_source=\"mass_flux\"", "time.stop_time=0.3",
                                   "output.dir=\"" + test::temp_output("evrard_two_levels") + "\"",
                                   "output.progress_interval=0"};
  std::string times = "output.times=[";
  for (int n = 1; n <= 30; ++n) {
    char t[32];
    std::snprintf(t, sizeof t, "%s%.2f", n > 1 ? "," : "", 0.01 * n);
    times += t;
  }
  times += "]";
  sets.push_back(times);
  Params params = load_parameters(test::problem_path("problems/gravity/evrard.toml"), sets);
  Simulation sim(params, Comm::world());
  ASSERT_EQ(sim.num_levels(), 2);
  const std::vector<Box> fine_boxes = sim.hierarchy().level(1).boxes();
  double worst = 0, largest_change = 0, energy = 0;
  int steps = 0;
  while (sim.time() < 0.3 - 1e-12) {
    const Leaf before = leaf_state(sim);
    const double updates = sim.cell_updates();
    sim.step();
    ASSERT_EQ(sim.hierarchy().level(1).boxes(), fine_boxes);  // a static level
    ASSERT_EQ(sim.cell_updates() - updates, double(sim.hierarchy().level(0).cells() + sim.hierarchy().level(1).cells()))
        << "level 1 must take one sub-step per root step (step " << steps << ", t = " << sim.time() << ")";
    const Leaf after = leaf_state(sim);
    ASSERT_EQ(after.mass.size(), before.mass.size());
    std::vector<double> sums(3, 0.0);  // ΔE, Σ φ̄ Δm, Σ E
    for (std::size_t c = 0; c < after.mass.size(); ++c) {
      sums[0] += after.energy[c] - before.energy[c];
      sums[1] += 0.5 * (after.phi[c] + before.phi[c]) * (after.mass[c] - before.mass[c]);
      sums[2] += after.energy[c];
    }
    Comm::world().sum(sums);
    worst = std::max(worst, std::fabs(sums[0] + sums[1]));
    largest_change = std::max(largest_change, std::fabs(sums[0]));
    energy = sums[2];
    ++steps;
  }
  std::printf("Evrard, 16^3 root + a static level over [-1, 1]^3, mass-flux source, %d root steps to t = 0.3: largest "
              "|dE + sum phi dm| per step %.3e, largest |dE| per step %.3e, gas energy %.4f\n",
              steps, worst, largest_change, energy);
  EXPECT_GE(steps, 30);
  EXPECT_GT(largest_change, 1e-4);    // the gas does gain energy from the collapse ...
  EXPECT_LT(worst, 1e-13 * energy);   // ... exactly as the leaf cells' −Σ φ̄ Δm
}

TEST(EvrardSlow, GivenTheCollapse_WhenRunToT3_ThenTotalEnergyIsConservedToItsMeasuredValue) {
  const Collapse r = run_evrard({}, 3.0, "evrard_slow");
  report("Evrard 32^3 + 4 levels", r);
  // After the bounce, virialising (SPH at t = 3: U = 0.70, W = −1.44); measured U = 0.7947,
  // W = −1.6229, each within 3%; the total kept to the measured 2.121e-3 + 3% (the kinetic source:
  // 5.08e-2).
  EXPECT_NEAR(r.end.thermal, 0.7947, 0.03 * 0.7947);
  EXPECT_NEAR(r.end.potential, -1.6229, 0.03 * 1.6229);
  EXPECT_LT(r.worst, 2.121e-3 * 1.03);
}
