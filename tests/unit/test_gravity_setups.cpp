// The initial states of the isolated gravity problems: the cell integrals of the Evrard (1988)
// sphere's 1/r density against closed forms, and its mass on the grid.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "run_problem.hpp"
#include "strata/core/error.hpp"
#include "strata/core/quadrature.hpp"
#include "strata/problems/evrard.hpp"

using namespace strata;

namespace {
constexpr double kPi = std::numbers::pi;

// ∫ dV / r over a box by a tensor-product Gauss–Legendre rule (for boxes away from the origin).
double brute_force(const std::array<double, 3>& lo, const std::array<double, 3>& hi, int n) {
  const GaussLegendre rule(n);
  double sum = 0;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c) {
        const double x = 0.5 * (lo[0] + hi[0]) + (hi[0] - lo[0]) * rule.node(a);
        const double y = 0.5 * (lo[1] + hi[1]) + (hi[1] - lo[1]) * rule.node(b);
        const double z = 0.5 * (lo[2] + hi[2]) + (hi[2] - lo[2]) * rule.node(c);
        sum += rule.weight(a) * rule.weight(b) * rule.weight(c) / std::sqrt(x * x + y * y + z * z);
      }
  return sum * (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
}
}  // namespace

TEST(EvrardIntegral, GivenABoxAwayFromTheCentre_ThenTheClosedFormMatchesQuadrature) {
  for (const auto& [lo, hi] : std::vector<std::pair<std::array<double, 3>, std::array<double, 3>>>{
           {{0.3, -0.2, 0.1}, {0.5, 0.1, 0.4}}, {{-0.9, -0.8, -0.7}, {-0.6, -0.5, -0.45}}, {{0.05, 0.02, -0.03}, {0.2, 0.1, 0.01}}}) {
    const double exact = evrard_box_integral(lo, hi), quad = brute_force(lo, hi, 24);
    EXPECT_NEAR(exact, quad, 1e-12 * std::fabs(quad));
  }
}

TEST(EvrardIntegral, GivenTheCubeAroundTheSingularity_ThenItIsTheKnownIntegral) {
  // The cube [−h, h]³ holding the singularity, against an independent route: its inscribed ball
  // r < h gives 2π h², and the rest of the cube, where 1/r is smooth, is summed by quadrature.
  const double h = 0.01;
  const double cube = evrard_box_integral({-h, -h, -h}, {h, h, h});
  // The cube minus its inscribed ball, by quadrature over 8^3 sub-cubes with the ball's part of
  // each removed exactly (evrard_sphere_integral's chord rule) — an independent route to the total.
  double outside = 0;
  const int m = 8;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) {
        const std::array<double, 3> lo{-h + 2 * h * a / m, -h + 2 * h * b / m, -h + 2 * h * c / m};
        const std::array<double, 3> hi{lo[0] + 2 * h / m, lo[1] + 2 * h / m, lo[2] + 2 * h / m};
        double near2 = 0;
        for (std::size_t d = 0; d < 3; ++d) {
          const double n = std::max({lo[d], 0.0, -hi[d]});
          near2 += n * n;
        }
        if (near2 >= h * h) outside += brute_force(lo, hi, 16);
        else outside += evrard_box_integral(lo, hi) - evrard_sphere_integral(lo, hi, h, 32);
      }
  EXPECT_NEAR(cube, 2 * kPi * h * h + outside, 1e-5 * cube);
  // And the closed form of the unit cube, ∫_[0,1]³ dV / r = 3 asinh(1/√2) − π/4 (= 1.19004...).
  EXPECT_NEAR(evrard_box_integral({0, 0, 0}, {1, 1, 1}), 3 * std::asinh(1 / std::sqrt(2.0)) - kPi / 4, 1e-14);
}

TEST(EvrardIntegral, GivenCellsTilingTheSphere_ThenTheyHoldItsWholeIntegral) {
  // ∫ over r < R of 1/r = 2π R²: the cells of a grid (the centre on a cell corner, then inside a
  // cell) sum to it, cut cells included.
  const double R = 1.0;
  for (double offset : {0.0, 0.37}) {
    const double h = 0.125;
    double sum = 0;
    for (int a = -10; a < 10; ++a)
      for (int b = -10; b < 10; ++b)
        for (int c = -10; c < 10; ++c) {
          const std::array<double, 3> lo{(a + offset) * h, (b + offset) * h, (c + offset) * h};
          sum += evrard_sphere_integral(lo, {lo[0] + h, lo[1] + h, lo[2] + h}, R);
        }
    EXPECT_NEAR(sum / (2 * kPi * R * R), 1.0, 2e-5) << "offset " << offset;
  }
}

TEST(EvrardSetup, GivenTheProblemFile_ThenTheGravitatingMassOnTheHierarchyIsM) {
  // The composite solution (each level's cells not under a finer level) of the initial hierarchy.
  Params params = load_parameters(test::problem_path("problems/gravity/evrard.toml"),
                                  {"output.dir=\"" + test::temp_output("evrard_setup") + "\"", "output.progress_interval=0",
                                   "domain.root_dims=[16,16,16]", "amr.max_level=2", "gravity.enabled=false"});
  Simulation sim(params, Comm::world());
  EXPECT_EQ(sim.num_levels(), 3);
  double mass = 0, thermal = 0;
  const double ambient = 1e-5;
  test::for_each_composite_cell(sim, [&](const Level& level, const FieldSet& u, Index i, Index j, Index k, double) {
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    mass += (u(hydro::kDensity, i, j, k) - ambient) * volume;
    thermal += u(hydro::kEnergy, i, j, k) * volume;
    EXPECT_NEAR(u(hydro::kEnergy, i, j, k) / u(hydro::kDensity, i, j, k), 0.05, 1e-12);  // u = 0.05 at rest
  });
  mass = Comm::world().sum(mass);
  thermal = Comm::world().sum(thermal);
  std::printf("evrard set-up, 16^3 + 2 levels: gravitating mass %.12f, thermal energy %.8f (ambient included)\n", mass,
              thermal);
  EXPECT_NEAR(mass, 1.0, 1e-5);
  EXPECT_NEAR(thermal, 0.05 * (1.0 + ambient * 64.0), 1e-6);
}

TEST(GravitySetupInput, GivenBadEvrardOrPlummerKeys_ThenTheErrorNamesTheFileAndTheKey) {
  auto error = [](const std::string& file, std::vector<std::string> sets) {
    sets.push_back("output.dir=\"" + test::temp_output("bad_gravity_input") + "\"");
    try {
      Params params = load_parameters(test::problem_path(file), sets);
      Simulation sim(params, Comm::world());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // A bad value in a file names the file, its line and the key (an override names --set).
  const std::filesystem::path dir = test::temp_dir("bad_evrard");
  {
    std::ifstream in(test::problem_path("problems/gravity/evrard.toml"));
    std::ofstream out(dir / "evrard_bad.toml");
    for (std::string line; std::getline(in, line);)
      out << (line.rfind("ambient_density", 0) == 0 ? "ambient_density = -1e-5" : line) << "\n";
  }
  std::string ambient;
  try {
    load_parameters((dir / "evrard_bad.toml").string(), {});
  } catch (const InputError& e) {
    ambient = e.what();
  }
  EXPECT_NE(ambient.find("evrard_bad.toml"), std::string::npos) << ambient;
  EXPECT_NE(ambient.find("problem.evrard.ambient_density"), std::string::npos) << ambient;
  const std::string flat = error("problems/gravity/evrard.toml", {"domain.root_dims=[32,32,1]", "amr.max_level=0"});
  EXPECT_NE(flat.find("domain.root_dims"), std::string::npos) << flat;
  const std::string source = error("problems/gravity/evrard.toml", {"gravity.energy_source=\"momentum\""});
  EXPECT_NE(source.find("gravity.energy_source"), std::string::npos) << source;
  const std::string scale = error("problems/gravity/plummer.toml", {"problem.plummer.scale_radius=0"});
  EXPECT_NE(scale.find("problem.plummer.scale_radius"), std::string::npos) << scale;
  for (const std::string* e : std::vector<const std::string*>{&ambient, &flat, &source, &scale})
    EXPECT_EQ(e->find('\n'), std::string::npos) << *e;  // one line
}
