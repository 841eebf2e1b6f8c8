// The initial states of the problem generators, set up through the in-process API from the
// parameter files in problems/hydro: totals against exact integrals, cell averages, inflow states.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "strata/core/error.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/problems/analytic.hpp"
#include "strata/problems/cell_average.hpp"
#include "strata/problems/problem.hpp"

using namespace strata;
namespace fs = std::filesystem;

namespace {

const std::string kHydro = std::string(STRATA_SOURCE_DIR) + "/problems/hydro/";
const double kPi = std::acos(-1.0);

// One cell of the root level as the tests see it.
struct Cell {
  std::array<double, 3> centre;
  double density, energy;
  std::array<double, 3> momentum;
  std::vector<double> scalars;  // conserved (ρ·scalar), in the order of Problem::scalars()
};

class ProblemSetup : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("strata_problem_setups_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Params parameters(const std::string& file, std::vector<std::string> sets = {}) {
    sets.push_back("output.dir=\"" + (dir_ / "out").string() + "\"");
    sets.push_back("output.progress_interval=0");
    return load_parameters(kHydro + file, sets);
  }
  std::unique_ptr<Simulation> simulation(const std::string& file, const std::vector<std::string>& sets = {}) {
    return std::make_unique<Simulation>(parameters(file, sets), Comm::world());
  }

  // Every root cell (one rank).
  static std::vector<Cell> cells(const Simulation& sim) {
    const Level& level = sim.root();
    std::vector<int> scalar_fields;
    for (int f = 5; f < level.num_fields(); ++f)  // after ρ, ρv, E: ρe (if any), then the scalars
      if (level.fields()[static_cast<std::size_t>(f)].name != "internal_energy_density") scalar_fields.push_back(f);
    std::vector<Cell> out;
    for (int p : level.local_patches()) {
      const FieldSet& u = level.data(p);
      for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
        Cell c;
        c.centre = {level.centre(0, i), level.centre(1, j), level.centre(2, k)};
        c.density = u(0, i, j, k);
        c.momentum = {u(1, i, j, k), u(2, i, j, k), u(3, i, j, k)};
        c.energy = u(4, i, j, k);
        for (int f : scalar_fields) c.scalars.push_back(u(f, i, j, k));
        out.push_back(c);
      });
    }
    return out;
  }
  // Volume of a root cell counting active dimensions only (per unit length in 2D, area in 1D).
  static double cell_volume(const Simulation& sim) {
    double v = 1;
    for (int d = 0; d < 3; ++d)
      if (sim.geometry().active(d)) v *= sim.root().dx(d);
    return v;
  }
  static std::unique_ptr<Problem> problem(const Simulation& sim) {
    const ProblemInfo* info = ProblemRegistry::instance().find(sim.params().get_string("problem.name"));
    return info->create(ProblemContext{sim.params(), sim.geometry(), sim.params().get_real("hydro.gamma")});
  }
  std::string input_error(const std::string& file, const std::vector<std::string>& sets) {
    try {
      simulation(file, sets);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  }

  fs::path dir_;
};

}  // namespace

TEST_F(ProblemSetup, EveryHydroParameterFileSetsUpAndCitesItsSource) {
  int files = 0;
  for (const auto& entry : fs::directory_iterator(kHydro)) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    // The opening comment block names its source, which includes the year of the paper.
    std::ifstream in(entry.path());
    std::string header;
    for (std::string line; std::getline(in, line) && line.rfind("#", 0) == 0;) header += line + "\n";
    EXPECT_TRUE(std::regex_search(header, std::regex("(19|20)[0-9][0-9]")))
        << entry.path().filename() << " does not open with a comment citing its source";
    std::unique_ptr<Simulation> sim;
    ASSERT_NO_THROW(sim = simulation(entry.path().filename().string())) << entry.path().filename();
    // The initial state covers the root grid with finite, positive density and thermal energy.
    const std::vector<Cell> state = cells(*sim);
    const auto dims = sim->params().get_int_list("domain.root_dims");
    EXPECT_EQ(static_cast<long long>(state.size()), dims[0] * dims[1] * dims[2]) << entry.path().filename();
    int bad = 0;
    for (const Cell& c : state) {
      const double kinetic =
          0.5 * (c.momentum[0] * c.momentum[0] + c.momentum[1] * c.momentum[1] + c.momentum[2] * c.momentum[2]) / c.density;
      if (!(std::isfinite(c.density) && c.density > 0 && std::isfinite(c.energy) && c.energy - kinetic > 0)) ++bad;
    }
    EXPECT_EQ(bad, 0) << entry.path().filename() << ": cells with non-positive or non-finite density or thermal energy";
  }
  EXPECT_GE(files, 16);
}

// The five tests of PROBLEMS.md (Toro 2009, chapters 6 and 10).
TEST_F(ProblemSetup, ToroFilesHoldTheTabulatedStates) {
  struct Row {
    std::vector<double> left, right;
    double interface, stop;
  };
  const std::map<int, Row> table = {
      {1, {{1, 0.75, 1}, {0.125, 0, 0.1}, 0.3, 0.2}},
      {2, {{1, -2, 0.4}, {1, 2, 0.4}, 0.5, 0.15}},
      {3, {{1, 0, 1000}, {1, 0, 0.01}, 0.5, 0.012}},
      {4, {{5.99924, 19.5975, 460.894}, {5.99242, -6.19633, 46.0950}, 0.4, 0.035}},
      {5, {{1, -19.59745, 1000}, {1, -19.59745, 0.01}, 0.8, 0.012}},
  };
  for (const auto& [n, row] : table) {
    const Params p = parameters("toro" + std::to_string(n) + ".toml");
    EXPECT_EQ(p.get_real_list("problem.shock_tube.left"), row.left) << n;
    EXPECT_EQ(p.get_real_list("problem.shock_tube.right"), row.right) << n;
    EXPECT_EQ(p.get_real("problem.shock_tube.interface"), row.interface) << n;
    EXPECT_EQ(p.get_real("time.stop_time"), row.stop) << n;
    EXPECT_EQ(p.get_real("hydro.gamma"), 1.4);
    EXPECT_EQ(p.get_int_list("domain.root_dims"), (std::vector<std::int64_t>{200, 1, 1}));
    EXPECT_EQ(p.get_string_list("domain.boundary.x"), (std::vector<std::string>{"outflow", "outflow"}));
  }
}

TEST_F(ProblemSetup, InteractingBlastsHoldTheExactEnergyOfTheThreeRegions) {
  // 404 cells: the interfaces at 0.1 and 0.9 cut cells, so the averages are tested too.
  for (const std::string dims : {"[400, 1, 1]", "[404, 1, 1]"}) {
    const auto sim = simulation("woodward_colella.toml", {"domain.root_dims=" + dims});
    double mass = 0, energy = 0;
    for (const Cell& c : cells(*sim)) {
      mass += c.density * cell_volume(*sim);
      energy += c.energy * cell_volume(*sim);
      EXPECT_EQ(c.momentum[0], 0.0);
    }
    EXPECT_NEAR(mass, 1.0, 1e-13);
    EXPECT_NEAR(energy / ((1000 * 0.1 + 0.01 * 0.8 + 100 * 0.1) / 0.4), 1.0, 1e-13) << dims;
  }
  EXPECT_EQ(parameters("woodward_colella.toml").get_real("time.stop_time"), 0.038);
}

// Sound waves: the totals are exact to second order in the amplitude (∫ρ = ρ0 V,
// ∫ρv = ρ0 c A² V/2 n̂, ∫E = (p0/(γ−1) + ρ0 c² A²/4) V with U = 0), and each cell average agrees
// with a high-order quadrature of the point values.
TEST_F(ProblemSetup, LinearWaveAveragesAndTotals) {
  struct Case {
    std::string file;
    std::vector<std::string> sets;
  };
  const std::vector<Case> cases = {
      {"linear_wave1d.toml", {"problem.linear_wave.amplitude=0.01", "domain.root_dims=[32, 1, 1]"}},
      {"linear_wave2d.toml", {"problem.linear_wave.amplitude=0.01", "domain.root_dims=[32, 16, 1]"}},
      {"linear_wave3d.toml", {"problem.linear_wave.amplitude=0.01", "domain.root_dims=[16, 8, 8]"}},
  };
  const GaussLegendre rule(8);
  for (const Case& cs : cases) {
    const auto sim = simulation(cs.file, cs.sets);
    const Geometry& g = sim->geometry();
    analytic::LinearWave wave;
    wave.gamma = 5.0 / 3.0;
    wave.pressure = 0.6;
    wave.amplitude = 0.01;
    const auto counts = sim->params().get_int_list("problem.linear_wave.wavenumbers");
    for (std::size_t d = 0; d < 3; ++d) {
      wave.wavevector[d] = 2 * kPi * double(counts[d]) / (g.hi[d] - g.lo[d]);
      wave.origin[d] = g.lo[d];
    }
    double volume = 1;
    for (std::size_t d = 0; d < 3; ++d)
      if (g.active(static_cast<int>(d))) volume *= g.hi[d] - g.lo[d];
    const double dV = cell_volume(*sim), A = 0.01;
    const std::array<double, 3> dx{sim->root().dx(0), sim->root().dx(1), sim->root().dx(2)};
    const std::array<bool, 3> active{g.active(0), g.active(1), g.active(2)};
    double mass = 0, energy = 0;
    std::array<double, 3> momentum{0, 0, 0};
    double worst = 0;
    for (const Cell& c : cells(*sim)) {
      mass += c.density * dV;
      energy += c.energy * dV;
      for (std::size_t d = 0; d < 3; ++d) momentum[d] += c.momentum[d] * dV;
      const Conserved q = average_conserved(rule, c.centre, dx, active, wave.gamma, [&](const std::array<double, 3>& x) {
        GasState s;
        s.density = wave.density_at(x, 0);
        s.velocity = {wave.velocity_at(x, 0, 0), wave.velocity_at(x, 0, 1), wave.velocity_at(x, 0, 2)};
        s.pressure = wave.pressure_at(x, 0);
        return s;
      });
      worst = std::max({worst, std::fabs(q.density - c.density), std::fabs(q.energy - c.energy)});
      for (std::size_t d = 0; d < 3; ++d) worst = std::max(worst, std::fabs(q.momentum[d] - c.momentum[d]));
    }
    EXPECT_LT(worst, 1e-14) << cs.file;
    EXPECT_NEAR(mass / volume, 1.0, 1e-13) << cs.file;
    const auto n = wave.direction();
    for (std::size_t d = 0; d < 3; ++d) EXPECT_NEAR(momentum[d] / volume, 0.5 * A * A * n[d], 1e-14) << cs.file;
    EXPECT_NEAR(energy / volume, 0.6 / (2.0 / 3.0) + 0.25 * A * A, 1e-13) << cs.file;
  }
}

TEST_F(ProblemSetup, LinearEntropyWaveMovesWithTheFlow) {
  const auto sim = simulation("linear_wave1d.toml", {"problem.linear_wave.wave=\"entropy\"",
                                                     "problem.linear_wave.flow_speed=1.0", "domain.root_dims=[16, 1, 1]"});
  for (const Cell& c : cells(*sim)) {
    const double velocity = c.momentum[0] / c.density;
    EXPECT_NEAR(velocity, 1.0, 1e-15);
    const double pressure = (5.0 / 3.0 - 1.0) * (c.energy - 0.5 * c.momentum[0] * velocity);
    EXPECT_NEAR(pressure, 0.6, 1e-15);
  }
}

TEST_F(ProblemSetup, LinearWaveRejectsAWaveAlongAnUnusedOrNonPeriodicAxis) {
  EXPECT_NE(input_error("linear_wave1d.toml", {"problem.linear_wave.wavenumbers=[1, 1, 0]"}).find("single cell"),
            std::string::npos);
  EXPECT_NE(input_error("linear_wave1d.toml", {"domain.boundary.x=[\"outflow\", \"outflow\"]"}).find("not periodic"),
            std::string::npos);
  EXPECT_NE(input_error("linear_wave1d.toml", {"problem.linear_wave.wavenumbers=[0, 0, 0]"}).find("nonzero"),
            std::string::npos);
}

// Mass: the free stream plus the vortex's deficit 2π ∫ (ρ − 1) r dr (the tail beyond the box's
// inscribed circle is below 1e-10); x momentum: u∞ times the mass, the swirl cancelling by symmetry.
TEST_F(ProblemSetup, IsentropicVortexTotals) {
  const auto sim = simulation("vortex2d.toml", {"domain.root_dims=[64, 64, 1]"});
  analytic::IsentropicVortex vortex;
  vortex.periodic = false;  // the isolated vortex for the radial integral
  const GaussLegendre rule(10);
  double deficit = 0;
  for (int panel = 0; panel < 200; ++panel)
    for (int q = 0; q < rule.size(); ++q) {
      const double h = 10.0 / 200, r = (panel + 0.5 + rule.node(q)) * h;
      deficit += rule.weight(q) * h * 2 * kPi * r * (vortex.at(r, 0, 0).density - 1.0);
    }
  double mass = 0, px = 0, py = 0;
  for (const Cell& c : cells(*sim)) {
    mass += c.density * cell_volume(*sim);
    px += c.momentum[0] * cell_volume(*sim);
    py += c.momentum[1] * cell_volume(*sim);
  }
  EXPECT_NEAR(mass, 100.0 + deficit, 1e-9);
  EXPECT_NEAR(px, mass, 1e-12);
  EXPECT_NEAR(py, mass, 1e-12);
}

// The averages from n-point Gauss–Legendre quadrature converge to the exact cell averages at order
// 2n: 4 with two points, at least 6 with the default four (until round-off).
TEST_F(ProblemSetup, IsentropicVortexAveragesConvergeAtFourthOrderOrBetter) {
  const analytic::IsentropicVortex vortex;
  const GaussLegendre reference(16);
  for (const int points : {2, 4}) {
    std::vector<double> errors;
    for (const int n : {8, 16, 32}) {
      const std::string dims = "domain.root_dims=[" + std::to_string(n) + ", " + std::to_string(n) + ", 1]";
      const auto sim = simulation("vortex2d.toml", {dims, "problem.isentropic_vortex.quadrature_points=" + std::to_string(points)});
      const std::array<double, 3> dx{sim->root().dx(0), sim->root().dx(1), sim->root().dx(2)};
      double worst = 0;
      for (const Cell& c : cells(*sim)) {
        const Conserved q = average_conserved(reference, c.centre, dx, {true, true, false}, 1.4, [&](const std::array<double, 3>& x) {
          const auto w = vortex.at(x[0], x[1], 0.0);
          GasState s;
          s.density = w.density;
          s.velocity = {w.velocity_x, w.velocity_y, 0};
          s.pressure = w.pressure;
          return s;
        });
        worst = std::max({worst, std::fabs(q.density - c.density), std::fabs(q.momentum[0] - c.momentum[0]),
                          std::fabs(q.energy - c.energy)});
      }
      errors.push_back(worst);
    }
    const double order = std::log2(errors[1] / errors[2]);
    if (points == 2) {
      EXPECT_NEAR(order, 4.0, 0.3) << errors[1] << " " << errors[2];
    } else {
      EXPECT_GT(order, 6.0) << errors[1] << " " << errors[2];
    }
  }
}

TEST_F(ProblemSetup, IsentropicVortexIsTwoDimensionalAndPeriodic) {
  EXPECT_NE(input_error("vortex2d.toml", {"domain.root_dims=[16, 16, 16]"}).find("2D problem"), std::string::npos);
  EXPECT_NE(input_error("vortex2d.toml", {"domain.boundary.x=[\"outflow\", \"outflow\"]"}).find("periodic"),
            std::string::npos);
}

// The deposited energy (above the ambient thermal energy) is `energy` to round-off, in the
// expected cells, for 2D and 3D, a deposit centred on a vertex or on a cell centre.
TEST_F(ProblemSetup, SedovDepositsExactlyTheEnergy) {
  struct Case {
    std::string file;
    std::vector<std::string> sets;
    double energy;
  };
  const std::vector<Case> cases = {
      {"sedov3d.toml", {"domain.root_dims=[32, 32, 32]"}, 1.0},
      {"sedov3d.toml", {}, 1.0},
      {"sedov2d.toml", {"domain.root_dims=[64, 64, 1]", "problem.sedov.energy=2.5"}, 2.5},
      // centred on a cell centre (index 20 of 40 along each axis), radius 3.5 cells
      {"sedov3d.toml", {"domain.root_dims=[40, 40, 40]", "problem.sedov.centre=[0.0125, 0.0125, 0.0125]",
                        "problem.sedov.radius_cells=3.5"}, 1.0},
  };
  for (const Case& cs : cases) {
    const auto sim = simulation(cs.file, cs.sets);
    const Geometry& g = sim->geometry();
    const auto centre = sim->params().get_real_list("problem.sedov.centre");
    const double radius = sim->params().get_real("problem.sedov.radius_cells");
    const auto all = cells(*sim);
    double ambient = all.front().energy;
    for (const Cell& c : all) ambient = std::min(ambient, c.energy);
    double deposited = 0;
    long long hot = 0, expected = 0;
    for (const Cell& c : all) {
      EXPECT_EQ(c.density, 1.0);
      deposited += (c.energy - ambient) * cell_volume(*sim);
      if (c.energy > ambient) ++hot;
      double r2 = 0;
      for (std::size_t d = 0; d < 3; ++d)
        if (g.active(static_cast<int>(d))) r2 += std::pow((c.centre[d] - centre[d]) / sim->root().dx(static_cast<int>(d)), 2);
      if (r2 <= radius * radius * (1 + 1e-12)) ++expected;
    }
    EXPECT_NEAR(deposited / cs.energy, 1.0, 1e-12) << cs.file;
    EXPECT_EQ(hot, expected) << cs.file;
    // The ambient pressure is 1e-5 of the deposit's.
    const double blast = cs.energy / (double(hot) * cell_volume(*sim));
    EXPECT_NEAR(ambient / blast, 1e-5, 1e-17) << cs.file;
  }
}

TEST_F(ProblemSetup, SedovDepositMustLieInsideTheDomain) {
  EXPECT_NE(input_error("sedov3d.toml", {"problem.sedov.centre=[0.49, 0.0, 0.0]"}).find("outside the domain"),
            std::string::npos);
}

TEST_F(ProblemSetup, NohInitialStateAndInflow) {
  for (const std::string file : {"noh2d.toml", "noh3d.toml"}) {
    const bool three = file == "noh3d.toml";
    const auto sim = simulation(file, {three ? "domain.root_dims=[16, 16, 16]" : "domain.root_dims=[32, 32, 1]"});
    const int dim = three ? 3 : 2;
    for (const Cell& c : cells(*sim)) {
      EXPECT_EQ(c.density, 1.0);
      double r = 0;
      for (int d = 0; d < dim; ++d) r += c.centre[static_cast<std::size_t>(d)] * c.centre[static_cast<std::size_t>(d)];
      r = std::sqrt(r);
      for (int d = 0; d < dim; ++d)
        EXPECT_NEAR(c.momentum[static_cast<std::size_t>(d)], -c.centre[static_cast<std::size_t>(d)] / r, 1e-15);
      EXPECT_NEAR(c.energy, 1e-6 / (2.0 / 3.0) + 0.5, 1e-15);
    }
    // The exact upstream state in a ghost cell beyond the outer x face, at t = 0.5.
    const auto gen = problem(*sim);
    ASSERT_TRUE(gen->has_inflow());
    const std::array<double, 3> ghost{1.02, 0.3, three ? 0.4 : 0.5};
    GasState s;
    ASSERT_TRUE(gen->inflow(ghost, 0.5, 0, 1, s));
    const double r = std::sqrt(1.02 * 1.02 + 0.09 + (three ? 0.16 : 0.0));
    EXPECT_NEAR(s.density, std::pow(1.0 + 0.5 / r, dim - 1), 1e-14);
    EXPECT_NEAR(s.velocity[0], -1.02 / r, 1e-15);
    EXPECT_NEAR(s.velocity[1], -0.3 / r, 1e-15);
    EXPECT_NEAR(s.velocity[2], three ? -0.4 / r : 0.0, 1e-15);
    EXPECT_NEAR(s.pressure, 1e-6 * std::pow(s.density, 5.0 / 3.0), 1e-20);
  }
}

// McNally et al. (2012): ∫σ = 1/2 exactly and ∫σ² = 1/2 − 2L(1 − e^(−1/4L)) + (L/2)(1 − e^(−1/2L)),
// so mass 3/2, x momentum 1/4 − ∫σ², dye mass 1/2 + ∫σ², y momentum 0.
TEST_F(ProblemSetup, KelvinHelmholtzTotalsAndDye) {
  const auto sim = simulation("kh2d.toml", {"domain.root_dims=[128, 128, 1]"});
  const double L = 0.025;
  const double sigma2 = 0.5 - 2 * L * (1 - std::exp(-0.25 / L)) + 0.5 * L * (1 - std::exp(-0.5 / L));
  double mass = 0, px = 0, py = 0, dye = 0;
  for (const Cell& c : cells(*sim)) {
    ASSERT_EQ(c.scalars.size(), 1u);
    mass += c.density * cell_volume(*sim);
    px += c.momentum[0] * cell_volume(*sim);
    py += c.momentum[1] * cell_volume(*sim);
    dye += c.scalars[0] * cell_volume(*sim);
    const double concentration = c.scalars[0] / c.density;
    EXPECT_GE(concentration, 0.0);
    EXPECT_LE(concentration, 1.0);
  }
  EXPECT_NEAR(mass, 1.5, 1e-10);
  EXPECT_NEAR(px, 0.25 - sigma2, 1e-10);
  EXPECT_NEAR(py, 0.0, 1e-15);
  EXPECT_NEAR(dye, 0.5 + sigma2, 1e-10);
  EXPECT_EQ(problem(*sim)->scalars(), std::vector<std::string>{"dye"});
}

// Post-shock region at t = 0: x < 1/6 + y/√3 (area 1/6 + 1/(2√3) of the box), ρ = 8,
// ρu = 8 · 8.25 cos 30°; ahead ρ = 1.4 at rest.
TEST_F(ProblemSetup, DoubleMachInitialStateAndBoundaries) {
  for (const std::string dims : {"[96, 24, 1]", "[100, 28, 1]"}) {
    const auto sim = simulation("double_mach.toml", {"domain.root_dims=" + dims});
    const double area = 1.0 / 6.0 + 1.0 / (2.0 * std::sqrt(3.0));
    double mass = 0, px = 0, py = 0;
    for (const Cell& c : cells(*sim)) {
      mass += c.density * cell_volume(*sim);
      px += c.momentum[0] * cell_volume(*sim);
      py += c.momentum[1] * cell_volume(*sim);
    }
    EXPECT_NEAR(mass, 8.0 * area + 1.4 * (4.0 - area), 1e-12) << dims;
    EXPECT_NEAR(px, 8.0 * 8.25 * std::cos(kPi / 6) * area, 1e-12) << dims;
    EXPECT_NEAR(py, -8.0 * 8.25 * std::sin(kPi / 6) * area, 1e-12) << dims;
  }
  const auto sim = simulation("double_mach.toml", {"domain.root_dims=[96, 24, 1]"});
  const auto gen = problem(*sim);
  GasState s;
  // Left face: the post-shock state (ρ 8, p 116.5, v = 8.25 (cos 30°, −sin 30°)).
  ASSERT_TRUE(gen->inflow({-0.02, 0.5, 0.5}, 0.1, 0, 0, s));
  EXPECT_NEAR(s.density, 8.0, 1e-13);
  EXPECT_NEAR(s.pressure, 116.5, 1e-12);
  EXPECT_NEAR(s.velocity[0], 8.25 * std::cos(kPi / 6), 1e-13);
  EXPECT_NEAR(s.velocity[1], -8.25 * std::sin(kPi / 6), 1e-13);
  // Lower face: post-shock before the wall, the wall (reflection) from x = 1/6 on.
  ASSERT_TRUE(gen->inflow({0.1, -0.02, 0.5}, 0.1, 1, 0, s));
  EXPECT_NEAR(s.density, 8.0, 1e-13);
  EXPECT_FALSE(gen->inflow({0.2, -0.02, 0.5}, 0.1, 1, 0, s));
  // Upper face: the incident shock at x = 1/6 + (y + 20 t)/√3.
  const double y = 1.02, t = 0.1, front = 1.0 / 6.0 + (y + 20 * t) / std::sqrt(3.0);
  ASSERT_TRUE(gen->inflow({front - 1e-9, y, 0.5}, t, 1, 1, s));
  EXPECT_NEAR(s.density, 8.0, 1e-13);
  ASSERT_TRUE(gen->inflow({front + 1e-9, y, 0.5}, t, 1, 1, s));
  EXPECT_EQ(s.density, 1.4);
  EXPECT_EQ(s.pressure, 1.0);
  EXPECT_EQ(s.velocity[0], 0.0);
}
