// HDF5 snapshots, format version 1 (DESIGN.md §4): one file per snapshot, written collectively
// with parallel HDF5 to a temporary name and renamed when complete; and the reader.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"
#include "strata/mesh/geometry.hpp"
#include "strata/mesh/level.hpp"
#include "strata/parallel/comm.hpp"
#include "strata/particles/particles.hpp"

namespace strata::io {

constexpr int kFormatVersion = 1;

struct SnapshotInfo {
  double time = 0.0;
  std::int64_t cycle = 0;
  double scale_factor = 1.0;
  double redshift = 0.0;
  double gamma = 1.4;
  std::string problem;
  std::string parameters;  // the resolved TOML text
  double length_unit_cm = 1.0, mass_unit_g = 1.0, time_unit_s = 1.0;
  Geometry geometry;
  int refinement_ratio = 2;
  // Comoving runs: root attributes omega_matter, omega_lambda, omega_baryon, hubble (h),
  // box_size_mpc_h and mean_molecular_weight, written and read back only when `cosmology` is set.
  bool cosmology = false;
  double omega_matter = 0, omega_lambda = 0, omega_baryon = 0, hubble = 0, box_size_mpc_h = 0, mean_molecular_weight = 0;
  // Checkpoints only: the evolution's counters (time step parity, output schedule, ...), written
  // as attributes of /checkpoint; the conserved fields are datasets named "conserved_<field>".
  std::map<std::string, double> checkpoint_state;
  // What has crossed the open domain faces so far (mass, energy, potential, momentum_x/y/z; see
  // Simulation::outflow): attributes of /outflow, written when set.
  std::map<std::string, double> outflow;
};

// A named output dataset: fills the interior cells of one patch, C order (x fastest), into out.
// `fill_at`, when set, is used instead of `fill`: for variables held outside the level's own
// fields (the potential, kept by the driver in a field set of its own per patch).
struct OutputVariable {
  std::string name;
  std::function<void(const FieldSet& data, double* out)> fill;
  std::function<void(const Level& level, int patch, double* out)> fill_at = {};
};

// Collective over comm. Throws InputError naming the path if it cannot be written.
// With `particles` (every rank's own), /particles holds id, mass, position [n,3] and velocity
// [n,3] of all of them, sorted by id (the same file on any number of ranks).
void write_snapshot(const std::string& path, const SnapshotInfo& info, const std::vector<const Level*>& levels,
                    const std::vector<OutputVariable>& variables, const Comm& comm,
                    const Particles* particles = nullptr);

// A whole snapshot in memory (for `strata info`, tools and tests).
struct SnapshotLevel {
  std::array<double, 3> dx{};
  std::vector<Box> boxes;
  std::vector<std::int64_t> offsets;
  std::map<std::string, std::vector<double>> fields;
};
struct SnapshotData {
  SnapshotInfo info;
  int format_version = 0;
  int dimensionality = 0;
  std::vector<SnapshotLevel> levels;
  // /particles, when the file has it: n ids and masses, positions and velocities as [n][3].
  bool has_particles = false;
  std::vector<std::int64_t> particle_id;
  std::vector<double> particle_mass, particle_position, particle_velocity;
};

// Copy one dataset of a snapshot level (`values`, as in SnapshotLevel::fields) into field `field`
// of `u` on the cells of `box`, by cell index: the snapshot's patches may be cut differently.
void copy_dataset(const SnapshotLevel& level, const std::vector<double>& values, const Box& box, FieldSet& u,
                  int field);

// Serial read. Throws InputError "PATH: reason" for a missing, truncated, foreign or
// wrong-version file.
SnapshotData read_snapshot(const std::string& path);

// Write the checksum header of a snapshot or checkpoint again (docs/output-format.md), after its
// HDF5 content was changed in place: for tests and fuzzers that make hand-made files which must
// get past the integrity check. False if the file cannot be rewritten.
bool seal_snapshot(const std::string& path);

// Keep the newest `keep` files DIR/checkpoint_NNNN.h5 and delete older ones (rank 0).
void prune_checkpoints(const std::string& dir, int keep, const Comm& comm);

// Check that `dir` exists or can be created and that a file can be written in it
// (InputError naming the path otherwise). Collective: rank 0 checks, all learn the result.
void ensure_output_dir(const std::string& dir, const Comm& comm);

}  // namespace strata::io
