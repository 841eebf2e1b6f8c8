// The ENZO initial-condition reader (cosmology/enzo_ic.hpp) and the enzo_ic generator:
//  - ENZO's units from their definitions against the numbers of ENZO's own CosmologyGetUnits and
//    against the TimeUnits ENZO wrote into its reference run's output parameter file;
//  - ENZO's reference initial conditions (/work/shared/reference/enzo/amr_cosmology, skipped when
//    absent) against the values of its parameter file amr_cosmology.enzo: the mean of GridDensity is
//    Ω_b/Ω_m, the particles sit at their lattice sites plus a Zel'dovich displacement ψ whose
//    velocity is v = f(a) a H(a) ψ in Strata's code units, and the rms of the gas velocity and
//    density agree with linear theory (Eisenstein & Hu, σ8 = 0.828) over the grid's modes;
//  - the generator gives every root cell the file's converted state and ENZO's particle masses;
//  - synthetic files (HDF5 C API) read back exactly, and hostile ones are refused in one line
//    naming the file and the dataset, attribute or key.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <functional>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "strata/core/error.hpp"
#include "strata/cosmology/enzo_ic.hpp"
#include "strata/cosmology/transfer.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/mesh/level.hpp"
#include "strata/problems/problem.hpp"

using namespace strata;
using namespace strata::cosmology;
namespace fs = std::filesystem;

namespace {

const std::string kReference = std::string(STRATA_SOURCE_DIR) + "/../shared/reference/enzo/amr_cosmology";

// ENZO's amr_cosmology.enzo.
const Cosmology kModel(0.268, 0.732, 0.0441, 0.704);
constexpr double kBox = 32.0, kZi = 50.0;

template <class F>
void expect_input_error(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    for (const auto& p : parts) EXPECT_NE(m.find(p), std::string::npos) << "'" << p << "' not in: " << m;
    return;
  }
  ADD_FAILURE() << "no InputError";
}

TEST(EnzoUnits, AgreeWithEnzosOwnNumbers) {
  // ENZO's CosmologyGetUnits writes the same definitions with rounded constants:
  // VelocityUnits = 1.22475e7 box sqrt(Ω_m) sqrt(1 + z_i) cm/s, TimeUnits = 2.519445e17/sqrt(Ω_m)/h/(1+z_i)^1.5 s.
  const double v = enzo_velocity_unit_cgs(kModel, kBox, kZi);
  const double t = enzo_time_unit_cgs(kModel, kZi);
  EXPECT_NEAR(v / (1.22475e7 * kBox * std::sqrt(0.268) * std::sqrt(1.0 + kZi)), 1.0, 2e-4);
  EXPECT_NEAR(t / (2.519445e17 / std::sqrt(0.268) / 0.704 / std::pow(1.0 + kZi, 1.5)), 1.0, 2e-4);
  // Against Strata's units: ENZO's velocity unit is sqrt(1 + z_i) of Strata's, its time unit (1 + z_i)^-1.5.
  const CodeUnits u = code_units(kModel, kBox);
  EXPECT_NEAR(v / u.velocity, std::sqrt(1.0 + kZi), 1e-12 * std::sqrt(1.0 + kZi));
  EXPECT_NEAR(t / u.time, std::pow(1.0 + kZi, -1.5), 1e-12);
  const EnzoConversion c = enzo_conversion(kModel, kBox, kZi, u, 32768);
  EXPECT_DOUBLE_EQ(c.density, 1.0);
  EXPECT_DOUBLE_EQ(c.position, 1.0);
  EXPECT_DOUBLE_EQ(c.mass, 1.0 / 32768.0);
  // The TimeUnits ENZO printed into its reference run's outputs (a comment line of RD0000).
  const std::string out = kReference + "/RD0000/RD0000";
  if (fs::exists(out)) {
    std::ifstream in(out);
    double enzo_t = 0;
    for (std::string line; std::getline(in, line);)
      if (line.rfind("#TimeUnits", 0) == 0) enzo_t = std::stod(line.substr(line.find('=') + 1));
    ASSERT_GT(enzo_t, 0.0);
    std::printf("time unit: ENZO's output %.10e s, Strata's definition %.10e s\n", enzo_t, t);
    EXPECT_NEAR(t / enzo_t, 1.0, 2e-4);
  }
}

// ---------------------------------------------------------------------------------------------
// The reference initial conditions.

struct Reference : ::testing::Test {
  void SetUp() override {
    if (!fs::exists(kReference + "/GridDensity")) GTEST_SKIP() << "reference data absent: " << kReference;
  }
};

TEST_F(Reference, ParameterFileAndFilesAgree) {
  const std::string file = kReference + "/amr_cosmology.enzo";
  const auto p = read_enzo_parameters(file);
  EXPECT_DOUBLE_EQ(enzo_parameter_numbers(p, file, "CosmologyOmegaMatterNow")[0], 0.268);
  EXPECT_DOUBLE_EQ(enzo_parameter_numbers(p, file, "CosmologyInitialRedshift")[0], kZi);
  EXPECT_DOUBLE_EQ(enzo_parameter_numbers(p, file, "CosmologyComovingBoxSize")[0], kBox);
  const auto top = enzo_parameter_numbers(p, file, "TopGridDimensions");
  ASSERT_EQ(top.size(), 3u);
  const auto dims = read_enzo_grid_dims(kReference);
  for (int d = 0; d < 3; ++d) EXPECT_EQ(double(dims[std::size_t(d)]), top[std::size_t(d)]);
  const double ob = enzo_parameter_numbers(p, file, "CosmologySimulationOmegaBaryonNow")[0];
  const double oc = enzo_parameter_numbers(p, file, "CosmologySimulationOmegaCDMNow")[0];
  EXPECT_NEAR(ob + oc, 0.268, 1e-12);

  EnzoIC ic = read_enzo_ic(kReference, {}, true);
  ASSERT_EQ(ic.grid.cells(), 32768);
  ASSERT_EQ(ic.particles.size(), 32768u);
  EXPECT_TRUE(ic.particles.mass.empty());  // no ParticleMasses: ENZO's rule
  double mean = 0;
  for (double r : ic.grid.density) mean += r;
  mean /= double(ic.grid.cells());
  std::printf("mean of GridDensity %.8f, Omega_b/Omega_m %.8f\n", mean, ob / 0.268);
  EXPECT_NEAR(mean / (ob / 0.268), 1.0, 1e-5);
}

// Particle q sits at its lattice site (i + 1/2)/n (q = i + n (j + n k)) plus ψ; Zel'dovich's
// growing mode has v = a dx/dt = a f H ψ. With Strata's conversion (v × sqrt(1 + z_i)) the
// regression slope of v on ψ over all particles and components must be a f H in code units.
TEST_F(Reference, VelocitiesAreZeldovichOfTheDisplacements) {
  EnzoIC ic = read_enzo_ic(kReference, {}, true);
  const CodeUnits u = code_units(kModel, kBox);
  to_code_units(ic, enzo_conversion(kModel, kBox, kZi, u, ic.grid.cells()), 0.2239 / 0.268);
  const int n = 32;
  double sxx = 0, sxv = 0, svv = 0;
  for (std::size_t q = 0; q < ic.particles.size(); ++q) {
    const std::size_t site[3] = {q % n, (q / n) % n, q / (n * n)};
    for (std::size_t d = 0; d < 3; ++d) {
      double psi = ic.particles.position[3 * q + d] - (double(site[d]) + 0.5) / n;
      psi -= std::round(psi);
      const double v = ic.particles.velocity[3 * q + d];
      sxx += psi * psi;
      sxv += psi * v;
      svv += v * v;
    }
  }
  const double a = 1.0 / (1.0 + kZi);
  const double expected = a * kModel.growth_rate(a) * u.hubble0 * kModel.E(a);
  const double slope = sxv / sxx, r = sxv / std::sqrt(sxx * svv);
  std::printf("v/psi: slope %.6f, a f H %.6f (code units), correlation %.8f; rms psi %.3e box\n", slope, expected, r,
              std::sqrt(sxx / (3.0 * double(ic.particles.size()))));
  EXPECT_NEAR(slope / expected, 1.0, 1e-4);  // measured 1.1e-5 (Zel'dovich exactly, as inits writes it)
  EXPECT_GT(r, 0.99999);
  double mass = 0;
  for (double m : ic.particles.mass) mass += m;
  EXPECT_NEAR(mass, 0.2239 / 0.268, 1e-12);
}

// The rms of δ and of the gas velocity (km/s, one component) over the grid against linear theory
// summed over the same modes (|k| from 2π/L to the grid's corners): σ_δ² = Σ P(k, a)/V,
// σ_v² = (a f H)² Σ P(k, a)/(3 k² V). One realisation: the velocity is carried by the few largest
// modes.
TEST_F(Reference, RmsMatchesLinearTheory) {
  EnzoIC ic = read_enzo_ic(kReference, {}, true);
  const CodeUnits u = code_units(kModel, kBox);
  to_code_units(ic, enzo_conversion(kModel, kBox, kZi, u, ic.grid.cells()), 0.2239 / 0.268);
  const double mean = 0.0441 / 0.268;
  double s2d = 0, s2v = 0;
  const std::size_t cells = ic.grid.density.size();
  for (std::size_t c = 0; c < cells; ++c) {
    s2d += std::pow(ic.grid.density[c] / mean - 1.0, 2);
    for (int d = 0; d < 3; ++d) s2v += std::pow(ic.grid.velocity[std::size_t(d)][c] * u.velocity / 1e5, 2);
  }
  const double sigma_delta = std::sqrt(s2d / double(cells)), sigma_v = std::sqrt(s2v / (3.0 * double(cells)));
  const LinearPower power(kModel, 0.9632, 0.828);
  const double a = 1.0 / (1.0 + kZi);
  const double pi = std::acos(-1.0), volume = kBox * kBox * kBox;
  const double afh_kms_per_mpch = a * kModel.growth_rate(a) * 100.0 * kModel.E(a);  // km/s per comoving Mpc/h
  double pd = 0, pv = 0;
  const int n = 32;
  for (int i = -n / 2; i < n / 2; ++i)
    for (int j = -n / 2; j < n / 2; ++j)
      for (int k = -n / 2; k < n / 2; ++k) {
        if (i == 0 && j == 0 && k == 0) continue;
        const double kk = 2.0 * pi / kBox * std::sqrt(double(i * i + j * j + k * k));
        const double p = power.at(kk, a);
        pd += p / volume;
        pv += p / (kk * kk) / volume / 3.0;
      }
  const double lin_delta = std::sqrt(pd), lin_v = afh_kms_per_mpch * std::sqrt(pv);
  std::printf("rms delta %.5f (linear theory %.5f, ratio %.3f); rms v %.3f km/s (linear theory %.3f, ratio %.3f)\n",
              sigma_delta, lin_delta, sigma_delta / lin_delta, sigma_v, lin_v, sigma_v / lin_v);
  // Measured: 0.938 and 1.068 (one realisation; inits' own sampling of the spectrum); limit 10%.
  EXPECT_NEAR(sigma_delta / lin_delta, 1.0, 0.10);
  EXPECT_NEAR(sigma_v / lin_v, 1.0, 0.10);
}

// ---------------------------------------------------------------------------------------------
// Synthetic files.

struct Dataset {
  std::vector<hsize_t> shape;
  std::vector<double> data;
  bool attributes = true;
  std::vector<std::int64_t> dimensions_attr;  // overrides Dimensions when set
};

void write(const std::string& path, const std::string& name, const Dataset& d) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t s = H5Screate_simple(int(d.shape.size()), d.shape.data(), nullptr);
  const hid_t ds = H5Dcreate2(f, name.c_str(), H5T_IEEE_F64BE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.data.data());
  auto attr = [&](const char* a, const std::vector<std::int64_t>& v) {
    const hsize_t n = v.size();
    const hid_t as = H5Screate_simple(1, &n, nullptr);
    const hid_t at = H5Acreate2(ds, a, H5T_STD_I64BE, as, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(at, H5T_NATIVE_INT64, v.data());
    H5Aclose(at);
    H5Sclose(as);
  };
  if (d.attributes) {
    const bool grid = d.shape.size() >= 3;
    std::vector<std::int64_t> dims;
    for (std::size_t i = d.shape.size(); i-- > (grid ? d.shape.size() - 3 : d.shape.size() - 1);) dims.push_back(std::int64_t(d.shape[i]));
    std::int64_t size = 1;
    for (auto x : dims) size *= x;
    attr("Component_Rank", {std::int64_t(d.shape.size() == (grid ? 4u : 2u) ? d.shape[0] : 1)});
    attr("Component_Size", {size});
    attr("Rank", {grid ? 3 : 1});
    attr("Dimensions", d.dimensions_attr.empty() ? dims : d.dimensions_attr);
    attr("TopGridStart", {0, 0, 0});
  }
  H5Dclose(ds);
  H5Sclose(s);
  H5Fclose(f);
}

// A 4 x 4 x 4 grid (x fastest) with 64 particles, values chosen per index.
struct Synthetic {
  int n = 4;
  Dataset rho, vel, pos, pvel;
  Synthetic() {
    const hsize_t h = hsize_t(n), cells = h * h * h;
    rho.shape = {1, h, h, h};
    vel.shape = {3, h, h, h};
    pos.shape = {3, cells};
    pvel.shape = {3, cells};
    for (hsize_t c = 0; c < cells; ++c) rho.data.push_back(0.1 + 0.001 * double(c));
    for (hsize_t c = 0; c < 3 * cells; ++c) vel.data.push_back(1e-3 * (double(c % 7) - 3.0));
    for (hsize_t c = 0; c < 3 * cells; ++c) pos.data.push_back((double(c % cells) + 0.5) / double(cells));
    pvel.data = vel.data;
  }
  void write_to(const fs::path& dir) const {
    fs::create_directories(dir);
    write((dir / "GridDensity").string(), "GridDensity", rho);
    write((dir / "GridVelocities").string(), "GridVelocities", vel);
    write((dir / "ParticlePositions").string(), "ParticlePositions", pos);
    write((dir / "ParticleVelocities").string(), "ParticleVelocities", pvel);
  }
};

struct Files : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    dir = fs::temp_directory_path() / ("strata_enzo_ic_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string d() const { return dir.string(); }
};

TEST_F(Files, ReadBackExactly) {
  Synthetic s;
  s.write_to(dir);
  const EnzoIC ic = read_enzo_ic(d(), {}, true);
  EXPECT_EQ(ic.grid.dims, (std::array<std::int64_t, 3>{4, 4, 4}));
  for (std::size_t c = 0; c < 64; ++c) {
    EXPECT_EQ(ic.grid.density[c], s.rho.data[c]);
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(ic.grid.velocity[k][c], s.vel.data[k * 64 + c]);
      EXPECT_EQ(ic.particles.position[3 * c + k], s.pos.data[k * 64 + c]);
    }
  }
  // Three velocity files (MUSIC) and a rank-3 density give the same.
  Dataset one;
  one.shape = {4, 4, 4};
  for (int k = 0; k < 3; ++k) {
    one.data.assign(s.vel.data.begin() + 64 * k, s.vel.data.begin() + 64 * (k + 1));
    write((dir / ("GridVelocities_" + std::string(1, "xyz"[k]))).string(), "GridVelocities_" + std::string(1, "xyz"[k]), one);
  }
  EnzoFileNames names;
  names.velocity = {"GridVelocities_x", "GridVelocities_y", "GridVelocities_z"};
  const EnzoIC three = read_enzo_ic(d(), names, false);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(three.grid.velocity[std::size_t(k)], ic.grid.velocity[std::size_t(k)]);
  // ParticleMasses, when present, are read (ENZO's unit: a grid cell's mean mass).
  Dataset m;
  m.shape = {1, 64};
  m.data.assign(64, 0.5);
  write((dir / "ParticleMasses").string(), "ParticleMasses", m);
  EnzoIC with = read_enzo_ic(d(), {}, true);
  ASSERT_EQ(with.particles.mass.size(), 64u);
  to_code_units(with, enzo_conversion(kModel, kBox, kZi, code_units(kModel, kBox), with.grid.cells()), 0.8);
  EXPECT_DOUBLE_EQ(with.particles.mass[3], 0.5 / 64.0);
}

TEST_F(Files, HostileFilesAreRefusedInOneLine) {
  const std::function<void(std::function<void(Synthetic&)>, const std::vector<std::string>&)> refused =
      [&](std::function<void(Synthetic&)> edit, const std::vector<std::string>& parts) {
    fs::remove_all(dir);
    Synthetic s;
    edit(s);
    s.write_to(dir);
    expect_input_error([&] { read_enzo_ic(d(), EnzoFileNames{}, true); }, parts);
  };
  refused([](Synthetic& s) { s.rho.data[5] = std::nan(""); }, {"GridDensity", "value 5", "nan"});
  refused([](Synthetic& s) { s.rho.data[2] = -1.0; }, {"GridDensity", "value 2", "positive"});
  refused([](Synthetic& s) { s.vel.data[9] = INFINITY; }, {"GridVelocities", "value 9"});
  refused([](Synthetic& s) { s.pos.data[1] = 7.5; }, {"ParticlePositions", "box units"});
  refused([](Synthetic& s) { s.vel.shape = {3, 2, 4, 4}, s.vel.data.resize(96); }, {"GridVelocities", "Dimensions 4 4 2", "GridDensity"});
  refused([](Synthetic& s) { s.vel.shape = {2, 4, 4, 4}, s.vel.data.resize(128); }, {"GridVelocities", "3 components"});
  refused([](Synthetic& s) { s.rho.shape = {64}; }, {"GridDensity", "rank 1"});
  refused([](Synthetic& s) { s.rho.dimensions_attr = {4, 4, 5}; }, {"GridDensity", "attribute Dimensions = 4 4 5"});
  refused([](Synthetic& s) { s.pvel.shape = {3, 32}, s.pvel.data.resize(96); }, {"ParticleVelocities", "32 particles", "64"});
  refused([](Synthetic& s) { s.pos.shape = {3, 32}, s.pos.data.resize(96), s.pvel.shape = {3, 32}, s.pvel.data.resize(96); },
          {"ParticlePositions", "32 particles", "64 cells"});
  // A missing file, a missing dataset (the file holds another name), a file that is not HDF5.
  fs::remove_all(dir);
  Synthetic().write_to(dir);
  fs::remove(dir / "ParticleVelocities");
  expect_input_error([&] { read_enzo_ic(d(), {}, true); }, {"ParticleVelocities", "no such file"});
  Synthetic s;
  write((dir / "GridDensity").string(), "Density", s.rho);
  expect_input_error([&] { read_enzo_ic(d(), {}, true); }, {"GridDensity", "no dataset GridDensity"});
  std::ofstream((dir / "GridDensity").string()) << "not hdf5";
  expect_input_error([&] { read_enzo_grid_dims(d()); }, {"GridDensity", "not an HDF5 file"});
  // A nested sub-grid file.
  fs::remove_all(dir);
  s.write_to(dir);
  {
    const hid_t f = H5Fopen((dir / "GridDensity").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t ds = H5Dopen2(f, "GridDensity", H5P_DEFAULT);
    const hid_t a = H5Aopen(ds, "TopGridStart", H5P_DEFAULT);
    const std::int64_t start[3] = {8, 8, 8};
    H5Awrite(a, H5T_NATIVE_INT64, start);
    H5Aclose(a);
    H5Dclose(ds);
    H5Fclose(f);
  }
  expect_input_error([&] { read_enzo_grid_dims(d()); }, {"GridDensity", "TopGridStart", "nested"});
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
}

// ---------------------------------------------------------------------------------------------
// The generator.

std::string toml(const std::string& dir, int n, const std::string& extra_problem = "", const std::string& extra = "") {
  const std::string dims = std::to_string(n);
  return "[problem]\nname = \"enzo_ic\"\n[problem.enzo_ic]\ndir = \"" + dir + "\"\n" + extra_problem +
         "[domain]\nroot_dims = [" + dims + ", " + dims + ", " + dims + "]\n"
         "[particles]\nenabled = true\n[gravity]\nenabled = true\n"
         "[cosmology]\nenabled = true\nomega_matter = 0.268\nomega_lambda = 0.732\nomega_baryon = 0.0441\n"
         "hubble = 0.704\nbox_size = 32.0\ninitial_redshift = 50.0\n" + extra;
}

struct Generator {
  Params params;
  Geometry geometry;
  CosmologyContext cosmology;
  std::unique_ptr<Problem> problem;
};

std::unique_ptr<Generator> make_generator(const std::string& text, const std::string& source) {
  static const ParamSchema schema = build_schema();
  auto g = std::make_unique<Generator>(Generator{Params::parse(text, source, schema), {}, {Cosmology(0.3, 0.7, 0.04, 0.7), {}, 1, 1, 0.6}, nullptr});
  const auto dims = g->params.get_int_list("domain.root_dims");
  g->geometry.root_dims = {dims[0], dims[1], dims[2]};
  for (auto& f : g->geometry.boundary) f = {Boundary::Periodic, Boundary::Periodic};
  const Params& p = g->params;
  g->cosmology = {Cosmology(p.get_real("cosmology.omega_matter"), p.get_real("cosmology.omega_lambda"),
                            p.get_real("cosmology.omega_baryon"), p.get_real("cosmology.hubble")),
                  {}, p.get_real("cosmology.box_size"), 1.0 / (1.0 + p.get_real("cosmology.initial_redshift")),
                  p.get_real("cosmology.mean_molecular_weight")};
  g->cosmology.units = code_units(g->cosmology.model, g->cosmology.box_mpc_h);
  const ProblemContext ctx{g->params, g->geometry, 5.0 / 3.0, &g->cosmology};
  g->problem = ProblemRegistry::instance().find("enzo_ic")->create(ctx);
  return g;
}

void prepare(Generator& g) {
  const Comm comm = Comm::world();
  const std::vector<Box> tiles = {g.geometry.root_box()};
  const std::vector<int> owner = {0};
  Level root(g.geometry, 0, {1, 1, 1}, tiles, owner, g.geometry.ghosts(2), {{"q", -1}}, comm);
  g.problem->prepare(root, comm);
}

TEST_F(Reference, GeneratorGivesEveryCellTheFilesState) {
  auto g = make_generator(toml(kReference, 32, "enzo_parameters = \"amr_cosmology.enzo\"\n"), "x.toml");
  prepare(*g);
  EnzoIC ic = read_enzo_ic(kReference, {}, true);
  const double conv = std::sqrt(51.0);
  const double e = g->cosmology.units.internal_energy(550.0 * std::pow(51.0 / 201.0, 2), 5.0 / 3.0, 0.6);
  for (std::size_t c = 0; c < 32768; c += 97) {
    const std::array<double, 3> centre = {(double(c % 32) + 0.5) / 32, (double((c / 32) % 32) + 0.5) / 32, (double(c / 1024) + 0.5) / 32};
    const GasState s = g->problem->state(centre, {1.0 / 32, 1.0 / 32, 1.0 / 32});
    EXPECT_EQ(s.density, ic.grid.density[c]);
    for (std::size_t d = 0; d < 3; ++d) EXPECT_NEAR(s.velocity[d], ic.grid.velocity[d][c] * conv, 1e-12);
    EXPECT_NEAR(s.pressure, (2.0 / 3.0) * s.density * e, 1e-12 * s.pressure);
  }
  std::vector<ParticleInit> mine;
  g->problem->local_particles(mine);
  EXPECT_EQ(Comm::world().sum(std::int64_t(mine.size())), 32768);
  EXPECT_NEAR(mine[0].mass, 0.2239 / 0.268 / 32768.0, 1e-15);
  // Coarsened by 2: mass and momentum summed over each 2^3 block.
  auto half = make_generator(toml(kReference, 16), "x.toml");
  prepare(*half);
  double mass = 0, px = 0, fine_mass = 0, fine_px = 0;
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) {
        const GasState s = half->problem->state({(i + 0.5) / 16, (j + 0.5) / 16, (k + 0.5) / 16}, {});
        mass += s.density / 4096.0;
        px += s.density * s.velocity[0] / 4096.0;
      }
  for (std::size_t c = 0; c < 32768; ++c) {
    fine_mass += ic.grid.density[c] / 32768.0;
    fine_px += ic.grid.density[c] * ic.grid.velocity[0][c] * conv / 32768.0;
  }
  EXPECT_NEAR(mass, fine_mass, 1e-13);
  EXPECT_NEAR(px, fine_px, 1e-15);
}

TEST_F(Reference, GeneratorRefusesWhatDisagrees) {
  expect_input_error([&] { make_generator(toml(kReference, 24), "run.toml"); },
                     {"run.toml", "domain.root_dims", "GridDensity", "Dimensions 32 32 32"});
  expect_input_error([&] { make_generator(toml(kReference, 64), "run.toml"); }, {"domain.root_dims", "GridDensity"});
  std::string t = toml(kReference, 32, "enzo_parameters = \"amr_cosmology.enzo\"\n");
  t.replace(t.find("hubble = 0.704"), 14, "hubble = 0.7");
  expect_input_error([&] { make_generator(t, "run.toml"); }, {"cosmology.hubble", "amr_cosmology.enzo", "CosmologyHubbleConstantNow"});
  t = toml(kReference, 32, "enzo_parameters = \"amr_cosmology.enzo\"\n");
  t.replace(t.find("initial_redshift = 50.0"), 23, "initial_redshift = 49.0");
  expect_input_error([&] { make_generator(t, "run.toml"); }, {"cosmology.initial_redshift", "CosmologyInitialRedshift"});
  // Without ENZO's parameter file, the baryon fraction is still checked against GridDensity's mean.
  t = toml(kReference, 32);
  t.replace(t.find("omega_baryon = 0.0441"), 21, "omega_baryon = 0.0500");
  auto g = make_generator(t, "run.toml");
  expect_input_error([&] { prepare(*g); }, {"cosmology.omega_baryon", "GridDensity"});
  expect_input_error([&] { make_generator(toml(kReference + "/nowhere", 32), "run.toml"); }, {"problem.enzo_ic.dir", "not a directory"});
}

}  // namespace
