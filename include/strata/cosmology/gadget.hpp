// Reader of GADGET snapshots and initial-condition files, so that Strata starts from exactly the
// state a GADGET run starts from (DESIGN.md §2, Cosmology).
//
// Formats, detected from the content of the first file (never from its name):
//   - HDF5 (SnapFormat 3): the HDF5 signature. Group Header with the attributes NumPart_ThisFile,
//     NumPart_Total (+ NumPart_Total_HighWord when present), MassTable, Time, Redshift, BoxSize,
//     NumFilesPerSnapshot and (GADGET-2/3) Omega0, OmegaLambda, HubbleParam; GADGET-4 keeps the
//     last three in the Parameters group, which is read when the Header lacks them. Groups
//     PartType<t> with the datasets Coordinates, Velocities, ParticleIDs, Masses (needed when
//     MassTable[t] = 0) and InternalEnergy (gas). Units from the Parameters group's
//     UnitLength_in_cm, UnitMass_in_g, UnitVelocity_in_cm_per_s when present. The attribute
//     arrays may be shorter than 6 (a run built with NTYPES = 2): missing types count 0.
//   - Format 1 (SnapFormat 1): Fortran unformatted records, the first one the 256-byte header
//     (int npart[6], double mass[6], double time, redshift, int flag_sfr, flag_feedback,
//     uint npartTotal[6], int flag_cooling, num_files, double BoxSize, Omega0, OmegaLambda,
//     HubbleParam, int flag_stellarage, flag_metals, uint npartTotalHighWord[6],
//     int flag_entropy_instead_u, padding), then the blocks POS, VEL, ID, MASS (only when some
//     type with particles has MassTable 0), U (gas only; optional when the file has no gas);
//     further blocks (RHO, HSML, ...) are ignored.
//   - Format 2 (SnapFormat 2): the same records, each preceded by an 8-byte record holding a
//     4-character label ("HEAD", "POS ", "VEL ", "ID  ", "MASS", "U   ") and the length of what
//     follows; blocks are found by label, in any order, unknown labels skipped.
//   Byte order from the first record marker (256 for format 1, 8 for format 2, either way
//   round); float32 or float64 blocks and 32- or 64-bit IDs from the record lengths.
//   Multi-file sets (NumFilesPerSnapshot > 1): name the set as `base` or `base.0` (HDF5 also
//   `base.0.hdf5`); the files base.0, base.1, ... (base.i.hdf5) are read in order.
//
// Types: 0 is gas; types 1–5 are all collisionless and are merged, in type order, into
// `collisionless` (for a cosmological box the dark matter; stars or boundary particles of a
// GADGET file gravitate just the same). header.count[t] keeps the per-type numbers.
//
// Units: every array is as in the file (GADGET internal units, usually kpc/h, 1e10 Msun/h,
// km/s; velocities in GADGET's convention w = sqrt(a) dx/dt, so the peculiar velocity is
// w sqrt(a)), only widened to double. to_code_units() converts to Strata's cosmological units.
//
// Every failure (a missing file, an unknown format, a truncated record, inconsistent record
// markers, a missing block/dataset/attribute, counts that do not add up) throws strata::InputError
// with one line naming the path and what is wrong.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "strata/cosmology/units.hpp"

namespace strata::cosmology {

enum class GadgetFormat { Format1, Format2, Hdf5 };
const char* to_string(GadgetFormat f);

struct GadgetHeader {
  std::string file;              // the (first) file it was read from: errors after reading name it
  GadgetFormat format = GadgetFormat::Format1;
  bool big_endian = false;       // binary formats: the byte order of the file
  double time = 1.0;             // the scale factor a
  double redshift = 0.0;
  double box_size = 0.0;         // comoving, in UnitLength (kpc/h for the usual units)
  double omega0 = 0.0, omega_lambda = 0.0, hubble_param = 1.0;
  double omega_baryon = -1.0;    // HDF5 Parameters/OmegaBaryon when present, else −1
  // GADGET's unit system: 1 length unit = unit_length_cm / h cm, 1 mass unit = unit_mass_g / h g,
  // 1 velocity unit = unit_velocity_cm_s cm/s; GADGET's defaults when the file does not say.
  double unit_length_cm = 3.085678e21, unit_mass_g = 1.989e43, unit_velocity_cm_s = 1e5;
  bool units_from_file = false;
  int num_files = 1;
  std::array<std::uint64_t, 6> count{};  // NumPart_Total per type, all files
  std::array<double, 6> mass_table{};
  bool entropy_instead_of_u = false;
};

// One species, every array in double as in the file: position and velocity interleaved
// (x0 y0 z0 x1 ...), one mass per particle (from MassTable or the mass block).
struct GadgetSpecies {
  std::vector<double> position, velocity, mass;
  std::vector<std::int64_t> id;
  std::vector<double> internal_energy;  // gas only (specific, UnitVelocity²); empty when absent
  std::size_t size() const { return id.size(); }
};

struct GadgetSnapshot {
  GadgetHeader header;
  GadgetSpecies gas;            // type 0
  GadgetSpecies collisionless;  // types 1–5, merged in type order
};

// The header of a snapshot or IC set (only the first file is read; header.count is the total).
GadgetHeader read_gadget_header(const std::string& path);
// The whole set.
GadgetSnapshot read_gadget(const std::string& path);

// The factors that turn file values into Strata's cosmological code units (units.hpp) for the
// code units `u`. With h = header.hubble_param:
//   position: x / BoxSize (the box is the unit cube; both in the file's length unit);
//   velocity: the peculiar velocity is w sqrt(a) UnitVelocity [cm/s] (GADGET's w = sqrt(a)
//             dx/dt is not a velocity of Strata's convention v = a dx/dt); over u.velocity;
//   mass:     m UnitMass_in_g / h [g] (GADGET's mass unit is 1e10 Msun/h: the /h gives grams),
//             over u.mass (= Ω_m ρ_crit,0 L³ with L = box_mpc_h Mpc/h, which also carries
//             h⁻³ · h² = h⁻¹: the h dependence cancels between the two);
//   energy:   u UnitVelocity² [erg/g] (no h), over u.energy.
struct GadgetConversion {
  double position = 1, velocity = 1, mass = 1, energy = 1;
};
GadgetConversion code_conversion(const GadgetHeader& header, const CodeUnits& u);
// The file's BoxSize in Mpc/h (its length unit's h⁻¹ is the same h⁻¹ as Mpc/h's).
double box_size_mpc_h(const GadgetHeader& header);

// In place: positions wrapped into [0, 1), velocities, masses and energies in code units.
// Throws InputError naming header.file when a value is not finite in code units (a BoxSize of 0
// or a corrupted header can make the factors overflow, and a NaN would reach the deposit).
void to_code_units(GadgetSnapshot& snapshot, const CodeUnits& u);

}  // namespace strata::cosmology
