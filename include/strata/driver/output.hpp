// The run's files, apart from the evolution (as Athena++'s outputs from its task list): when a
// snapshot or a checkpoint is due, their names and variables, and a checkpoint read back and
// checked for a restart. What the evolution keeps in a checkpoint besides the fields (its counters)
// the Simulation lists itself (Simulation::write_checkpoint and restart, src/driver/output.cpp).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "strata/core/params.hpp"
#include "strata/hydro/hydro.hpp"
#include "strata/io/snapshot.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/parallel/comm.hpp"
#include "strata/particles/particles.hpp"

namespace strata {

// A snapshot's variables: density, velocity, pressure, specific internal energy, the passive
// scalars per unit mass and, with gravity (field 0 of its levels), the potential; without the gas
// (gas = false) only the potential.
std::vector<io::OutputVariable> snapshot_variables(const hydro::HydroConfig& config, bool gas, const Hierarchy* gravity);
// A checkpoint's: the snapshot's, every field of the gravity levels (gravity_*: they depend on the
// W-cycle's history, not only on the state) and every evolved field as it is (conserved_*).
std::vector<io::OutputVariable> checkpoint_variables(const hydro::HydroConfig& config, bool gas, const Hierarchy& hierarchy,
                                                     const Hierarchy* gravity);

// When the outputs are due and what they are called: snapshot_NNNN.h5 (with its XDMF sidecar) and
// checkpoint_NNNN.h5 in output.dir, numbered on through restarts.
class Outputs {
 public:
  Outputs() = default;
  // The output.* keys; `times` are the output times in code time (output.times and, comoving,
  // output.redshifts converted).
  Outputs(const Params& params, std::vector<double> times);

  const std::string& dir() const { return dir_; }
  const std::string& last_output() const { return last_output_; }
  const std::string& last_checkpoint() const { return last_checkpoint_; }

  // The first output time after t, if any: pass() moves on past the times written, and a caller
  // stepping by itself (Simulation::step) is not held at an output time already reached.
  std::optional<double> upcoming_time(double t) const;
  // Moves past every output time reached at t; true when there was one.
  bool pass(double t);
  bool interval_due(long long cycle) const { return interval_ > 0 && cycle % interval_ == 0; }
  // output.checkpoint_interval cycles, or output.checkpoint_minutes of wall time on any rank since
  // the last checkpoint (or start_clock). Collective.
  bool checkpoint_due(long long cycle, const Comm& comm) const;
  void start_clock();

  // The next snapshot / checkpoint (pruned to output.keep_checkpoints) / the failure snapshot
  // (snapshot_failure.h5, never numbered); each returns its path. A checkpoint's state gets the
  // output counters (restore reads them back).
  std::string write_snapshot(const io::SnapshotInfo& info, const std::vector<const Level*>& levels,
                             const std::vector<io::OutputVariable>& vars, const Comm& comm, const Particles* particles);
  std::string write_checkpoint(io::SnapshotInfo& info, const std::vector<const Level*>& levels,
                               const std::vector<io::OutputVariable>& vars, const Comm& comm, const Particles* particles);
  std::string write_failure(const io::SnapshotInfo& info, const std::vector<const Level*>& levels,
                            const std::vector<io::OutputVariable>& vars, const Comm& comm, const Particles* particles) const;

  class Checkpoint;
  void restore(const Checkpoint& checkpoint);  // the output counters

 private:
  std::vector<double> times_;
  std::size_t next_time_ = 0;
  long long interval_ = 0;
  std::string dir_;
  int keep_checkpoints_ = 0;
  int output_count_ = 0, checkpoint_count_ = 0;
  long long checkpoint_interval_ = 0;
  double checkpoint_seconds_ = 0.0;
  double last_checkpoint_wall_ = 0.0;
  std::string last_output_, last_checkpoint_;
};

// A checkpoint read back. Throws InputError naming the file for a missing or foreign one, and for
// a state value that is absent, not finite or not a count: a damaged or hand-made checkpoint (its
// checksum header sealed again) stops with the key named, never reaching an undefined conversion.
class Outputs::Checkpoint {
 public:
  explicit Checkpoint(const std::string& path);
  const std::string& path() const { return path_; }
  const io::SnapshotData& data() const { return data_; }
  [[noreturn]] void fail(const std::string& why) const;

  // What the run restarting from it is: its physics must be the checkpoint's (a comoving state
  // continued as a static one, another background, γ, or physics switched off would run on
  // silently wrong), its evolved fields the same, its grid and refinement the same.
  struct Run {
    std::string problem;
    io::SnapshotInfo info;  // of the run's current state (its attributes)
    int max_level = 0;
    long long refinement_ratio = 2;
    bool gravity = false, particles = false;
    std::vector<FieldInfo> fields;  // the evolved fields
  };
  void check(const Run& run) const;
  // The finer levels exactly as they were (same boxes, so the run continues bit for bit) and every
  // level's evolved fields, copied by cell index (this run may cut the patches differently).
  void restore_levels(Hierarchy& hierarchy) const;

  double get(const std::string& key) const;                // present and finite
  double count(const std::string& key, double most) const;  // a whole number from 0 to most
  // A counter held by the root rank: its value there (0 when absent, as in older checkpoints),
  // 0 on the other ranks.
  double counter(const std::string& key, const Comm& comm) const;

 private:
  std::string path_;
  io::SnapshotData data_;
};

}  // namespace strata
