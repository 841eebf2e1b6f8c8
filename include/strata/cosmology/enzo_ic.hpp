// Reader of ENZO-format initial conditions: the HDF5 files that ENZO's `inits` and MUSIC's ENZO
// output write, so that Strata starts from exactly the state an ENZO run starts from (DESIGN.md
// §2, Cosmology; issue 18).
//
// Layout (one directory, one HDF5 file per quantity, each holding one dataset named like the file):
//   GridDensity         float [1][nz][ny][nx] or [nz][ny][nx]: the baryon density in units of the
//                       mean matter density (its mean is Ω_b/Ω_m);
//   GridVelocities      float [3][nz][ny][nx] (components x, y, z), or three files (MUSIC:
//                       GridVelocities_x, _y, _z), each [1][nz][ny][nx] or [nz][ny][nx]: the gas
//                       peculiar velocity in ENZO's velocity unit at the initial redshift;
//   ParticlePositions   float [3][N]: box units, [0, 1) (x fastest, one particle per lattice site
//                       i + nx (j + ny k) in inits files);
//   ParticleVelocities  float [3][N]: as the gas velocities;
//   ParticleMasses      float [1][N] or [N], optional: ENZO's particle-mass unit, the mean matter
//                       density times the volume of one cell of the file's grid. Without it
//                       every particle gets Ω_CDM/Ω_m of that (ENZO's rule), and N must then be
//                       the grid's cell count.
// x is the fastest index (ENZO's Fortran order; HDF5's dims are reversed). ENZO's attributes,
// where present, must agree with the dataset: Component_Rank (the leading dimension: 1 or 3),
// Component_Size (cells or particles per component), Rank (3 for grids, 1 for particles),
// Dimensions (nx ny nz, or N), TopGridStart (0 0 0: a nested sub-grid file is refused).
//
// ENZO's units (Bryan et al. 2014; ENZO's CosmologyGetUnits, "Enzo Internal Unit System"), with
// a = 1 at the initial redshift z_i in ENZO and ρ̄_m0 = Ω_m ρ_crit,0:
//   length   L_enzo(z) = L_comoving / (1 + z)            (box units: positions are comoving/L)
//   density  ρ_enzo(z) = ρ̄_m0 (1 + z)³                  (the proper mean matter density)
//   time     t_enzo    = 1 / sqrt(4πG ρ̄_m0 (1 + z_i)³)
//   velocity v_enzo    = L_enzo(z_i) / t_enzo = L_comoving sqrt(4πG ρ̄_m0) sqrt(1 + z_i)
//                        (constant in time; peculiar, proper: u = a dx/dt)
// Strata's units (units.hpp) are the same with a = 1 today: L = L_comoving, ρ_u = ρ̄_m0 comoving,
// t_u = 1/sqrt(4πG ρ̄_m0), v_u = L/t_u. Hence, in Strata's code units:
//   density   ρ = GridDensity                        (comoving mean matter density is 1 in both)
//   velocity  v = v_file · v_enzo / v_u = v_file · sqrt(1 + z_i)
//   position  x = x_file                             (the box is the unit cube in both)
//   mass      m = m_file / (nx ny nz)                (the box holds mass 1; a grid cell 1/(nx ny nz))
// ENZO writes no cosmology into these files: the run's [cosmology] is checked against what the
// files do carry (the mean of GridDensity = Ω_b/Ω_m) and, when named, against ENZO's own
// parameter file (read_enzo_parameters).
//
// Every failure (a missing file or dataset, a dataset of the wrong rank or shape, an attribute
// that disagrees, a non-finite or out-of-range value, counts that do not add up) throws
// strata::InputError with one line naming the file and the dataset or attribute.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "strata/cosmology/units.hpp"

namespace strata::cosmology {

// The file names, relative to the directory (ENZO's CosmologySimulation*Name parameters).
struct EnzoFileNames {
  std::string density = "GridDensity";
  std::vector<std::string> velocity = {"GridVelocities"};  // one file of 3 components, or 3 files
  std::string particle_positions = "ParticlePositions";
  std::string particle_velocities = "ParticleVelocities";
  std::string particle_masses = "ParticleMasses";  // read when the file exists
};

struct EnzoGrid {
  std::array<std::int64_t, 3> dims{0, 0, 0};  // nx, ny, nz
  std::vector<double> density;                // nx ny nz values, x fastest
  std::array<std::vector<double>, 3> velocity;
  std::int64_t cells() const { return dims[0] * dims[1] * dims[2]; }
};

struct EnzoParticles {
  std::vector<double> position, velocity;  // interleaved x0 y0 z0 x1 ...
  std::vector<double> mass;                // empty when there is no ParticleMasses file
  std::size_t size() const { return position.size() / 3; }
};

struct EnzoIC {
  std::string dir;
  EnzoGrid grid;
  EnzoParticles particles;
  bool has_particles = false;
};

// The grid's dimensions (nx, ny, nz) from GridDensity's shape, its attributes checked; no data read.
std::array<std::int64_t, 3> read_enzo_grid_dims(const std::string& dir, const EnzoFileNames& names = {});
// Everything, as in the files (ENZO's units), every value and count checked. Particles only when
// `particles` is true (then their files must exist).
EnzoIC read_enzo_ic(const std::string& dir, const EnzoFileNames& names, bool particles);

// ENZO's velocity unit [cm/s] for this cosmology, comoving box (Mpc/h) and initial redshift,
// from its definition L_comoving sqrt(4πG Ω_m ρ_crit,0) sqrt(1 + z_i) with Strata's constants.
double enzo_velocity_unit_cgs(const Cosmology& cosmology, double box_mpc_h, double initial_redshift);
// ENZO's time unit [s]: 1/sqrt(4πG Ω_m ρ_crit,0 (1 + z_i)³).
double enzo_time_unit_cgs(const Cosmology& cosmology, double initial_redshift);

// The factors from ENZO's units to Strata's code units `u` (see above).
struct EnzoConversion {
  double density = 1, velocity = 1, position = 1, mass = 1;
};
EnzoConversion enzo_conversion(const Cosmology& cosmology, double box_mpc_h, double initial_redshift, const CodeUnits& u,
                               std::int64_t grid_cells);

// In place: every array to Strata's code units (positions wrapped into [0, 1)); particles without
// masses get ENZO's Ω_CDM/Ω_m of a grid cell's mean mass (omega_cdm_fraction = Ω_CDM/Ω_m).
void to_code_units(EnzoIC& ic, const EnzoConversion& c, double omega_cdm_fraction);

// An ENZO parameter file ("Name = value ... // comment", '#' comments): every name to its value
// text (trimmed, comments dropped). Throws InputError naming the file when it cannot be read.
std::map<std::string, std::string> read_enzo_parameters(const std::string& path);
// The numbers of one entry ("32 32 32" gives 3); throws InputError naming the file and the name
// when it is absent or not numbers.
std::vector<double> enzo_parameter_numbers(const std::map<std::string, std::string>& parameters,
                                           const std::string& file, const std::string& name);

}  // namespace strata::cosmology
