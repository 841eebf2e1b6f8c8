// Initial conditions from ENZO-format files (cosmology/enzo_ic.hpp: what ENZO's `inits` and
// MUSIC's ENZO output write), so that Strata starts from exactly the state an ENZO
// CosmologySimulation (ProblemType 30) starts from.
//
// The root grid is the files' grid: cell (i, j, k) of the root level gets GridDensity and
// GridVelocities of file cell (i, j, k) (x fastest in both), converted to code units (density as
// it is, velocity × sqrt(1 + z_i), cosmology/enzo_ic.hpp). A root grid coarser than the files' by a
// whole factor r on every axis (domain.root_dims = dims / r; used by the pipeline test's cheap
// runs) gets the conservative average of each r³ block: mass and momentum summed, so the totals
// are the files' to round-off. Any other root_dims is refused. The dark-matter particles are
// ParticlePositions and ParticleVelocities as they are (ids = their index in the files), with
// ParticleMasses or, as ENZO does, Ω_CDM/Ω_m of the mean density times a file cell's volume.
// The gas starts at problem.enzo_ic.temperature, by default (−1) ENZO's
// CosmologySimulationInitialTemperature default 550 K ((1 + z_i)/201)², with
// cosmology.mean_molecular_weight (ENZO's Mu, 0.6), p = (γ − 1) ρ e.
//
// The run's [cosmology] is checked against the files (the mean of GridDensity is Ω_b/Ω_m, to
// 1e-3) and, when problem.enzo_ic.enzo_parameters names ENZO's parameter file, against its
// CosmologyOmegaMatterNow, CosmologyOmegaLambdaNow, CosmologyHubbleConstantNow,
// CosmologyComovingBoxSize, CosmologyInitialRedshift, CosmologySimulationOmegaBaryonNow,
// CosmologySimulationOmegaCDMNow (1e-4 relative) and TopGridDimensions (the files' dims).
//
// Parallel set-up: every rank reads the files (small boxes); each rank keeps the particles with
// index % ranks == rank (the driver migrates them to their owners) and answers state() for any root
// cell.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <stdexcept>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/cosmology/enzo_ic.hpp"
#include "strata/problems/problem.hpp"

namespace strata {
namespace {

namespace fs = std::filesystem;

std::string resolve(const std::string& file, const std::string& source) {
  fs::path p(file);
  if (p.is_absolute() || source.empty()) return p.lexically_normal().string();
  return (fs::path(source).parent_path() / p).lexically_normal().string();
}

std::string number(double v) { return log::format(std::setprecision(10), v); }
bool close(double a, double b, double rel) { return std::fabs(a - b) <= rel * std::max(std::fabs(a), std::fabs(b)); }

const CosmologyContext& require_cosmology(const ProblemContext& c) {
  if (!c.cosmology) c.params.fail("cosmology.enabled", "enzo_ic starts a comoving run: set cosmology.enabled = true");
  return *c.cosmology;
}

// Particle q of the files, in code units, as the set-up takes it (its index is its id).
ParticleInit particle_of(const cosmology::EnzoIC& ic, std::size_t q) {
  ParticleInit p;
  p.id = std::int64_t(q);
  p.mass = ic.particles.mass[q];
  for (std::size_t d = 0; d < 3; ++d) {
    p.position[d] = ic.particles.position[3 * q + d];
    p.velocity[d] = ic.particles.velocity[3 * q + d];
  }
  return p;
}

class EnzoIC final : public Problem {
 public:
  explicit EnzoIC(const ProblemContext& c) : gamma_(c.gamma), cosmo_(require_cosmology(c)) {
    const Params& P = c.params;
    const std::string p = "problem.enzo_ic.";
    if (c.geometry.dimensionality() != 3) P.fail("domain.root_dims", "enzo_ic needs a 3D domain");
    for (int d = 0; d < 3; ++d)
      if (!c.geometry.periodic(d)) P.fail(std::string("domain.boundary.") + "xyz"[d], "enzo_ic needs a periodic box");
    for (std::size_t d = 0; d < 3; ++d)
      if (c.geometry.lo[d] != 0.0 || c.geometry.hi[d] != 1.0)
        P.fail("domain.lo", "enzo_ic needs the unit box [0, 1)^3 (ENZO's box units are Strata's code lengths)");
    if (!P.get_bool("particles.enabled"))
      P.fail("particles.enabled", "enzo_ic reads ENZO's dark-matter particles: set particles.enabled = true");
    const std::string given = P.get_string(p + "dir");
    if (given.empty()) P.fail(p + "dir", "name the directory of the ENZO initial-condition files");
    dir_ = resolve(given, P.source());
    if (!fs::is_directory(dir_)) P.fail(p + "dir", dir_ + " is not a directory");
    names_.density = P.get_string(p + "density");
    names_.velocity = P.get_string_list(p + "velocities");
    if (names_.velocity.size() != 1 && names_.velocity.size() != 3)
      P.fail(p + "velocities", "one file of 3 components or 3 files (x, y, z), not " + std::to_string(names_.velocity.size()));
    names_.particle_positions = P.get_string(p + "particle_positions");
    names_.particle_velocities = P.get_string(p + "particle_velocities");
    names_.particle_masses = P.get_string(p + "particle_masses");
    omega_m_ = P.get_real("cosmology.omega_matter");
    omega_b_ = P.get_real("cosmology.omega_baryon");
    zi_ = P.get_real("cosmology.initial_redshift");
    baryon_where_ = P.where("cosmology.omega_baryon");
    const double t = P.get_real(p + "temperature");
    temperature_ = t >= 0.0 ? t : 550.0 * std::pow((1.0 + zi_) / 201.0, 2);

    // The files' grid against the root grid.
    file_dims_ = cosmology::read_enzo_grid_dims(dir_, names_);
    const std::string density_file = (fs::path(dir_) / names_.density).string();
    auto dims_text = [](const auto& d) {
      return std::to_string(d[0]) + " " + std::to_string(d[1]) + " " + std::to_string(d[2]);
    };
    const std::array<Index, 3> root = {c.geometry.root_dims[0], c.geometry.root_dims[1], c.geometry.root_dims[2]};
    ratio_ = root[0] > 0 ? file_dims_[0] / root[0] : 0;
    for (int d = 0; d < 3; ++d)
      if (ratio_ < 1 || root[std::size_t(d)] * ratio_ != file_dims_[std::size_t(d)])
        P.fail("domain.root_dims", "[" + dims_text(root) + "] disagrees with " + density_file + "'s Dimensions " +
                                       dims_text(file_dims_) + " (equal, or smaller by one whole factor on every axis)");
    if (ratio_ > 1)
      log::info(log::format("enzo_ic: the ", dims_text(file_dims_), " grid of ", dir_, " averaged onto a ",
                            dims_text(root), " root grid (factor ", ratio_, ")"));

    const std::string parameters = P.get_string(p + "enzo_parameters");
    if (!parameters.empty()) check_enzo_parameters(P, (fs::path(dir_) / parameters).string());
  }

  // The run's cosmology against ENZO's parameter file for these initial conditions.
  void check_enzo_parameters(const Params& P, const std::string& file) const {
    const auto enzo = cosmology::read_enzo_parameters(file);
    auto value = [&](const std::string& name) { return cosmology::enzo_parameter_numbers(enzo, file, name)[0]; };
    auto check = [&](const std::string& key, double mine, const std::string& name, double theirs) {
      if (!close(mine, theirs, 1e-4)) P.fail(key, number(mine) + " differs from " + file + "'s " + name + " = " + number(theirs));
    };
    check("cosmology.omega_matter", omega_m_, "CosmologyOmegaMatterNow", value("CosmologyOmegaMatterNow"));
    check("cosmology.omega_lambda", P.get_real("cosmology.omega_lambda"), "CosmologyOmegaLambdaNow",
          value("CosmologyOmegaLambdaNow"));
    check("cosmology.hubble", P.get_real("cosmology.hubble"), "CosmologyHubbleConstantNow", value("CosmologyHubbleConstantNow"));
    check("cosmology.box_size", P.get_real("cosmology.box_size"), "CosmologyComovingBoxSize", value("CosmologyComovingBoxSize"));
    check("cosmology.initial_redshift", 1.0 + zi_, "1 + CosmologyInitialRedshift", 1.0 + value("CosmologyInitialRedshift"));
    if (enzo.count("CosmologySimulationOmegaBaryonNow"))
      check("cosmology.omega_baryon", omega_b_, "CosmologySimulationOmegaBaryonNow", value("CosmologySimulationOmegaBaryonNow"));
    if (enzo.count("CosmologySimulationOmegaCDMNow"))
      check("cosmology.omega_baryon", omega_m_ - omega_b_, "CosmologySimulationOmegaCDMNow (omega_matter - omega_baryon)",
            value("CosmologySimulationOmegaCDMNow"));
    if (enzo.count("TopGridDimensions")) {
      const auto top = cosmology::enzo_parameter_numbers(enzo, file, "TopGridDimensions");
      for (std::size_t d = 0; d < 3; ++d)
        if (top.size() != 3 || top[d] != double(file_dims_[d]))
          throw InputError(file + ": TopGridDimensions = " + enzo.at("TopGridDimensions") + " differs from the Dimensions of " +
                           (fs::path(dir_) / names_.density).string());
    }
  }

  void prepare(const Level& /*root*/, const Comm& comm) override {
    cosmology::EnzoIC ic = cosmology::read_enzo_ic(dir_, names_, true);
    const cosmology::EnzoConversion conv = cosmology::enzo_conversion(
        cosmo_.model, cosmo_.box_mpc_h, zi_, cosmo_.units, ic.grid.cells());
    cosmology::to_code_units(ic, conv, (omega_m_ - omega_b_) / omega_m_);
    // The gas mass the files hold against the run's Ω_b/Ω_m.
    double mass = 0.0;
    for (double r : ic.grid.density) mass += r;
    const double mean = mass / double(ic.grid.cells());
    if (!close(mean, omega_b_ / omega_m_, 1e-3))
      throw InputError(baryon_where_ + ": cosmology.omega_baryon: omega_baryon/omega_matter = " + number(omega_b_ / omega_m_) +
                       " but the mean of " + (fs::path(dir_) / names_.density).string() + " is " + number(mean));
    double dm = 0.0;
    for (double m : ic.particles.mass) dm += m;
    log::info(log::format("enzo_ic: ", dir_, ": ", ic.grid.dims[0], "x", ic.grid.dims[1], "x", ic.grid.dims[2],
                          " gas cells (mean density ", std::setprecision(8), mean, "), ", ic.particles.size(),
                          " particles of total mass ", dm, " (code units); velocities x ", conv.velocity, ", T = ",
                          temperature_, " K"));

    // The root grid: the files' cells, or their r³-block averages (mass and momentum summed).
    const std::int64_t r = ratio_;
    for (int d = 0; d < 3; ++d) dims_[std::size_t(d)] = ic.grid.dims[std::size_t(d)] / r;
    const std::size_t n = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
    density_.assign(n, 0.0);
    for (auto& v : velocity_) v.assign(n, 0.0);
    for (std::int64_t k = 0; k < ic.grid.dims[2]; ++k)
      for (std::int64_t j = 0; j < ic.grid.dims[1]; ++j)
        for (std::int64_t i = 0; i < ic.grid.dims[0]; ++i) {
          const std::size_t f = static_cast<std::size_t>(i + ic.grid.dims[0] * (j + ic.grid.dims[1] * k));
          const std::size_t c = static_cast<std::size_t>(i / r + dims_[0] * (j / r + dims_[1] * (k / r)));
          const double rho = ic.grid.density[f];
          density_[c] += rho;
          for (std::size_t d = 0; d < 3; ++d) velocity_[d][c] += rho * ic.grid.velocity[d][f];
        }
    const double block = double(r * r * r);
    for (std::size_t c = 0; c < n; ++c) {
      for (auto& v : velocity_) v[c] /= density_[c];
      density_[c] /= block;
    }
    energy_ = cosmo_.units.internal_energy(temperature_, gamma_, cosmo_.mean_molecular_weight);

    const std::size_t ranks = static_cast<std::size_t>(comm.size()), rank = static_cast<std::size_t>(comm.rank());
    share_.clear();
    for (std::size_t q = rank; q < ic.particles.size(); q += ranks) {
      share_.push_back(particle_of(ic, q));
    }
  }

  GasState state(const std::array<double, 3>& centre, const std::array<double, 3>&) const override {
    if (density_.empty()) throw std::logic_error("enzo_ic: state() before prepare()");
    std::int64_t c[3];
    for (std::size_t d = 0; d < 3; ++d)
      c[d] = std::clamp<std::int64_t>(std::int64_t(std::floor(centre[d] * double(dims_[d]))), 0, dims_[d] - 1);
    const std::size_t at = static_cast<std::size_t>(c[0] + dims_[0] * (c[1] + dims_[1] * c[2]));
    GasState g;
    g.density = density_[at];
    g.velocity = {velocity_[0][at], velocity_[1][at], velocity_[2][at]};
    g.pressure = (gamma_ - 1.0) * g.density * energy_;
    return g;
  }

  bool samples_refined_levels() const override { return false; }
  bool distributed_particles() const override { return true; }
  void local_particles(std::vector<ParticleInit>& out) const override { out.insert(out.end(), share_.begin(), share_.end()); }
  void particles(std::vector<ParticleInit>& out) const override {
    cosmology::EnzoIC ic = cosmology::read_enzo_ic(dir_, names_, true);
    cosmology::to_code_units(ic, cosmology::enzo_conversion(cosmo_.model, cosmo_.box_mpc_h, zi_, cosmo_.units, ic.grid.cells()),
                             (omega_m_ - omega_b_) / omega_m_);
    for (std::size_t q = 0; q < ic.particles.size(); ++q) {
      out.push_back(particle_of(ic, q));
    }
  }

 private:
  double gamma_;
  std::string dir_;
  cosmology::EnzoFileNames names_;
  CosmologyContext cosmo_;
  double omega_m_ = 0.3, omega_b_ = 0.04, zi_ = 0, temperature_ = 0, energy_ = 0;
  std::string baryon_where_;
  std::array<std::int64_t, 3> file_dims_{0, 0, 0}, dims_{0, 0, 0};
  std::int64_t ratio_ = 1;
  std::vector<double> density_;
  std::array<std::vector<double>, 3> velocity_;
  std::vector<ParticleInit> share_;
};

const RegisterProblem registration({
    "enzo_ic",
    "a cosmological box from ENZO-format initial conditions (inits / MUSIC HDF5 files GridDensity, GridVelocities, "
    "ParticlePositions, ParticleVelocities, ParticleMasses), in ENZO's units",
    [](ParamSchema& s, const std::string& p) {
      s.declare({p + "dir", ParamType::String, ParamValue{std::string()},
                 "the directory of the ENZO files; relative to the parameter file's directory", -1, {}, {}});
      s.declare({p + "density", ParamType::String, ParamValue{std::string("GridDensity")},
                 "the baryon density file (ENZO's CosmologySimulationDensityName), in the directory", -1, {}, {}});
      s.declare({p + "velocities", ParamType::StringList, ParamValue{std::vector<std::string>{"GridVelocities"}},
                 "the gas velocity file of 3 components, or 3 files x, y, z (MUSIC: GridVelocities_x, _y, _z)", -1, {}, {}});
      s.declare({p + "particle_positions", ParamType::String, ParamValue{std::string("ParticlePositions")},
                 "the particle position file (box units)", -1, {}, {}});
      s.declare({p + "particle_velocities", ParamType::String, ParamValue{std::string("ParticleVelocities")},
                 "the particle velocity file", -1, {}, {}});
      s.declare({p + "particle_masses", ParamType::String, ParamValue{std::string("ParticleMasses")},
                 "the particle mass file, read when it exists (else each particle has Omega_CDM/Omega_m of a cell's mean "
                 "mass, as in ENZO)", -1, {}, {}});
      s.declare({p + "enzo_parameters", ParamType::String, ParamValue{std::string()},
                 "ENZO's parameter file in the directory, whose cosmology and TopGridDimensions must agree with this "
                 "file's; empty: not checked", -1, {}, {}});
      s.declare({p + "temperature", ParamType::Real, ParamValue{-1.0},
                 "initial gas temperature in K (with cosmology.mean_molecular_weight); -1: ENZO's default "
                 "550 ((1+z_i)/201)^2", -1, {},
                 [](const ParamValue& v) -> std::string {
                   const double t = std::holds_alternative<double>(v) ? std::get<double>(v) : double(std::get<std::int64_t>(v));
                   return (t == -1.0 || t >= 0.0) ? "" : "must be -1 (ENZO's default) or >= 0";
                 }});
    },
    [](const ProblemContext& c) -> std::unique_ptr<Problem> { return std::make_unique<EnzoIC>(c); },
});

}  // namespace
}  // namespace strata
