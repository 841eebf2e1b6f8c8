// Snapshots, checkpoints and restarts: the Outputs schedule and files, a checkpoint read back and
// checked, and the Simulation's side of them (a snapshot's attributes, the evolution's counters a
// checkpoint keeps and a restart restores).
#include "strata/driver/output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <utility>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/io/xdmf.hpp"

namespace strata {

using namespace hydro;

// ---- Variables -------------------------------------------------------------------------------------

namespace {
// Field f of the gravity hierarchy's patch over the gas patch (same boxes), interior cells in order.
io::OutputVariable gravity_variable(std::string name, const Hierarchy* gravity, int f) {
  return {std::move(name), {}, [gravity, f](const Level& level, int p, double* out) {
            const FieldSet& w = gravity->level(level.index()).data(p);
            Index at = 0;
            for_each_cell(w.interior(), [&](Index i, Index j, Index k) { out[at++] = w(f, i, j, k); });
          }};
}
}  // namespace

std::vector<io::OutputVariable> snapshot_variables(const HydroConfig& config, bool gas, const Hierarchy* gravity) {
  std::vector<io::OutputVariable> vars;
  const HydroConfig cfg = config;
  if (!gas) {  // particles only: no gas fields
    if (gravity) vars.push_back(gravity_variable("potential", gravity, Simulation::kPotential));
    return vars;
  }
  auto each = [](const FieldSet& u, double* out, auto&& f) {
    Index at = 0;
    for_each_cell(u.interior(), [&](Index i, Index j, Index k) { out[at++] = f(u.layout().index(i, j, k)); });
  };
  vars.push_back({"density", [each](const FieldSet& u, double* out) {
                    each(u, out, [&](Index n) { return u.field(kDensity)[n]; });
                  }});
  const char* names[3] = {"velocity_x", "velocity_y", "velocity_z"};
  for (int d = 0; d < 3; ++d)
    vars.push_back({names[d], [each, d](const FieldSet& u, double* out) {
                      each(u, out, [&](Index n) { return u.field(momentum(d))[n] / u.field(kDensity)[n]; });
                    }});
  // With dual energy the thermal state written is the separately evolved ρe (as ENZO's gas energy
  // field): where E was trusted it equals E − ρv²/2 (synchronised each step), elsewhere it is the
  // adiabatic value that E's kinetic part would swamp.
  const int ie = cfg.fields.dual_energy ? cfg.fields.internal_energy() : -1;
  vars.push_back({"pressure", [each, cfg, ie](const FieldSet& u, double* out) {
                    each(u, out, [&](Index n) { return ie >= 0 ? (cfg.gamma - 1.0) * u.field(ie)[n] : pressure_of(u, cfg, n); });
                  }});
  vars.push_back({"internal_energy", [each, cfg, ie](const FieldSet& u, double* out) {
                    each(u, out, [&](Index n) {
                      return ie >= 0 ? u.field(ie)[n] / u.field(kDensity)[n]
                                     : pressure_of(u, cfg, n) / ((cfg.gamma - 1.0) * u.field(kDensity)[n]);
                    });
                  }});
  for (std::size_t q = 0; q < cfg.fields.scalars.size(); ++q) {
    const int f = cfg.fields.first_scalar() + static_cast<int>(q);
    vars.push_back({cfg.fields.scalars[q], [each, f](const FieldSet& u, double* out) {
                      each(u, out, [&](Index n) { return u.field(f)[n] / u.field(kDensity)[n]; });
                    }});
  }
  if (gravity) vars.push_back(gravity_variable("potential", gravity, Simulation::kPotential));
  return vars;
}

std::vector<io::OutputVariable> checkpoint_variables(const HydroConfig& config, bool gas, const Hierarchy& hierarchy,
                                                     const Hierarchy* gravity) {
  std::vector<io::OutputVariable> vars = snapshot_variables(config, gas, gravity);
  if (gravity)
    for (int f = 0; f < gravity->num_fields(); ++f)
      vars.push_back(gravity_variable("gravity_" + gravity->fields()[static_cast<std::size_t>(f)].name, gravity, f));
  for (int f = 0; f < hierarchy.num_fields(); ++f)
    vars.push_back({"conserved_" + hierarchy.fields()[static_cast<std::size_t>(f)].name, [f](const FieldSet& u, double* out) {
                      Index at = 0;
                      for_each_cell(u.interior(), [&](Index i, Index j, Index k) { out[at++] = u(f, i, j, k); });
                    }});
  return vars;
}

// ---- Outputs ---------------------------------------------------------------------------------------

Outputs::Outputs(const Params& params, std::vector<double> times) : times_(std::move(times)) {
  std::sort(times_.begin(), times_.end());
  interval_ = params.get_int("output.interval");
  dir_ = params.get_string("output.dir");
  checkpoint_interval_ = params.get_int("output.checkpoint_interval");
  checkpoint_seconds_ = 60.0 * params.get_real("output.checkpoint_minutes");
  keep_checkpoints_ = static_cast<int>(params.get_int("output.keep_checkpoints"));
}

std::optional<double> Outputs::upcoming_time(double t) const {
  std::size_t next = next_time_;
  while (next < times_.size() && times_[next] <= t) ++next;
  if (next < times_.size()) return times_[next];
  return std::nullopt;
}

bool Outputs::pass(double t) {
  bool reached = false;
  while (next_time_ < times_.size() && times_[next_time_] <= t) {
    ++next_time_;
    reached = true;
  }
  return reached;
}

bool Outputs::checkpoint_due(long long cycle, const Comm& comm) const {
  return (checkpoint_interval_ > 0 && cycle % checkpoint_interval_ == 0) ||
         (checkpoint_seconds_ > 0 && comm.any(wall_seconds() - last_checkpoint_wall_ >= checkpoint_seconds_));
}

void Outputs::start_clock() { last_checkpoint_wall_ = wall_seconds(); }

std::string Outputs::write_snapshot(const io::SnapshotInfo& info, const std::vector<const Level*>& levels,
                                    const std::vector<io::OutputVariable>& vars, const Comm& comm, const Particles* particles) {
  char name[64];
  std::snprintf(name, sizeof name, "snapshot_%04d.h5", output_count_++);
  const std::string path = (std::filesystem::path(dir_) / name).string();
  io::write_snapshot(path, info, levels, vars, comm, particles);
  if (comm.root()) io::write_xdmf(path, info, levels, vars);
  last_output_ = path;
  log::info("wrote " + path);
  return path;
}

std::string Outputs::write_checkpoint(io::SnapshotInfo& info, const std::vector<const Level*>& levels,
                                      const std::vector<io::OutputVariable>& vars, const Comm& comm, const Particles* particles) {
  char name[64];
  std::snprintf(name, sizeof name, "checkpoint_%04d.h5", checkpoint_count_++);
  const std::string path = (std::filesystem::path(dir_) / name).string();
  info.checkpoint_state["output_count"] = double(output_count_);
  info.checkpoint_state["checkpoint_count"] = double(checkpoint_count_);
  info.checkpoint_state["next_output_time"] = double(next_time_);
  io::write_snapshot(path, info, levels, vars, comm, particles);
  io::prune_checkpoints(dir_, keep_checkpoints_, comm);
  last_checkpoint_ = path;
  last_checkpoint_wall_ = wall_seconds();
  log::info("wrote " + path);
  return path;
}

std::string Outputs::write_failure(const io::SnapshotInfo& info, const std::vector<const Level*>& levels,
                                   const std::vector<io::OutputVariable>& vars, const Comm& comm, const Particles* particles) const {
  // A name that cannot be mistaken for a result.
  const std::string path = (std::filesystem::path(dir_) / "snapshot_failure.h5").string();
  io::write_snapshot(path, info, levels, vars, comm, particles);
  return path;
}

void Outputs::restore(const Checkpoint& checkpoint) {
  constexpr double kMaxInt = std::numeric_limits<int>::max(), kMaxCount = 0x1p53;
  output_count_ = static_cast<int>(checkpoint.count("output_count", kMaxInt));
  checkpoint_count_ = static_cast<int>(checkpoint.count("checkpoint_count", kMaxInt));
  next_time_ = static_cast<std::size_t>(checkpoint.count("next_output_time", kMaxCount));
}

// ---- A checkpoint read back ------------------------------------------------------------------------

Outputs::Checkpoint::Checkpoint(const std::string& path) : path_(path), data_(io::read_snapshot(path)) {}

void Outputs::Checkpoint::fail(const std::string& why) const { throw InputError(path_ + ": " + why); }

void Outputs::Checkpoint::check(const Run& run) const {
  const io::SnapshotData& data = data_;
  if (data.info.checkpoint_state.empty()) fail("a snapshot, not a checkpoint (no /checkpoint group)");
  if (data.info.problem != run.problem) fail("written by problem " + data.info.problem + ", not " + run.problem);
  const Geometry& geometry = run.info.geometry;
  if (!(data.info.geometry.root_dims == geometry.root_dims) || data.info.geometry.lo != geometry.lo ||
      data.info.geometry.hi != geometry.hi)
    fail("its domain or root grid differs from the parameter file's");
  if (data.levels.empty() || static_cast<int>(data.levels.size()) > run.max_level + 1)
    fail("has " + std::to_string(data.levels.size()) + " levels; this run allows " + std::to_string(run.max_level + 1) +
         " (amr.max_level)");
  if (data.levels.size() > 1 && data.info.refinement_ratio != run.refinement_ratio)
    fail("its refinement ratio differs from the parameter file's");
  const io::SnapshotInfo& mine = run.info;
  auto on_off = [](bool b) { return b ? "on" : "off"; };
  if (data.info.cosmology != mine.cosmology)
    fail(std::string("written by a run with cosmology ") + on_off(data.info.cosmology) +
         "; the parameter file has cosmology.enabled = " + (mine.cosmology ? "true" : "false"));
  if (mine.cosmology) {
    const std::pair<const char*, double io::SnapshotInfo::*> background[] = {
        {"cosmology.omega_matter", &io::SnapshotInfo::omega_matter}, {"cosmology.omega_lambda", &io::SnapshotInfo::omega_lambda},
        {"cosmology.omega_baryon", &io::SnapshotInfo::omega_baryon}, {"cosmology.hubble", &io::SnapshotInfo::hubble},
        {"cosmology.box_size", &io::SnapshotInfo::box_size_mpc_h},
        {"cosmology.mean_molecular_weight", &io::SnapshotInfo::mean_molecular_weight}};
    for (const auto& [key, member] : background)
      if (data.info.*member != mine.*member)
        fail(log::format(std::setprecision(17), "written with ", key, " = ", data.info.*member, "; the parameter file has ",
                         mine.*member));
  }
  if (data.info.gamma != mine.gamma)
    fail(log::format(std::setprecision(17), "written with hydro.gamma = ", data.info.gamma, "; the parameter file has ", mine.gamma));
  const bool has_gravity = data.levels[0].fields.count("gravity_potential") > 0;
  if (has_gravity != run.gravity)
    fail(std::string("written by a run with gravity ") + on_off(has_gravity) + "; the parameter file has gravity.enabled = " +
         (run.gravity ? "true" : "false"));
  if (data.has_particles != run.particles)
    fail(std::string("written by a run with particles ") + on_off(data.has_particles) +
         "; the parameter file has particles.enabled = " + (run.particles ? "true" : "false"));
  // The evolved fields (dual energy, passive scalars) must be this run's, no more and no fewer.
  for (const auto& [name, values] : data.levels[0].fields) {
    if (name.rfind("conserved_", 0) != 0) continue;
    const std::string field = name.substr(10);
    bool known = false;
    for (const FieldInfo& f : run.fields) known = known || f.name == field;
    if (!known) fail("evolves the field " + field + ", which this run does not (hydro.dual_energy or the problem's scalars differ)");
  }
}

void Outputs::Checkpoint::restore_levels(Hierarchy& hierarchy) const {
  hierarchy.truncate(1);
  for (std::size_t l = 1; l < data_.levels.size(); ++l) {
    try {
      hierarchy.set_level(static_cast<int>(l), hierarchy.make_level(static_cast<int>(l), data_.levels[l].boxes));
    } catch (const std::invalid_argument& e) {
      fail("level " + std::to_string(l) + ": " + e.what());
    }
  }
  for (std::size_t l = 0; l < data_.levels.size(); ++l) {
    const io::SnapshotLevel& level = data_.levels[l];
    Level& target = hierarchy.level(static_cast<int>(l));
    for (int f = 0; f < hierarchy.num_fields(); ++f) {
      const std::string name = "conserved_" + hierarchy.fields()[static_cast<std::size_t>(f)].name;
      auto it = level.fields.find(name);
      if (it == level.fields.end()) fail("has no dataset " + name + " (a run with other fields?)");
      const std::vector<double>& values = it->second;
      for (int p : target.local_patches()) io::copy_dataset(level, values, target.box(p), target.data(p), f);
    }
  }
}

double Outputs::Checkpoint::get(const std::string& key) const {
  const auto& st = data_.info.checkpoint_state;
  auto it = st.find(key);
  if (it == st.end()) fail("checkpoint state lacks " + key);
  if (!std::isfinite(it->second)) fail(log::format("checkpoint state ", key, " = ", it->second, " is not finite"));
  return it->second;
}

double Outputs::Checkpoint::count(const std::string& key, double most) const {
  const double v = get(key);
  if (v < 0.0 || v > most || v != std::floor(v))
    fail(log::format(std::setprecision(17), "checkpoint state ", key, " = ", v, " is not a whole number from 0 to ", most));
  return v;
}

double Outputs::Checkpoint::counter(const std::string& key, const Comm& comm) const {
  const auto& st = data_.info.checkpoint_state;
  auto it = st.find(key);
  return it == st.end() || !comm.root() ? 0.0 : it->second;
}

// ---- The Simulation's snapshots, checkpoints and restart -------------------------------------------

io::SnapshotInfo Simulation::snapshot_info() const {
  io::SnapshotInfo info;
  info.time = time_;
  info.cycle = cycle_;
  info.gamma = hydro_config_.gamma;
  info.problem = params_.get_string("problem.name");
  info.parameters = params_.resolved_toml();
  info.length_unit_cm = params_.get_real("units.length_cm");
  info.mass_unit_g = params_.get_real("units.mass_g");
  info.time_unit_s = params_.get_real("units.time_s");
  if (cosmology_) {
    const CosmologyContext& c = *cosmology_;
    info.scale_factor = scale_factor(time_);
    info.redshift = 1.0 / info.scale_factor - 1.0;
    info.length_unit_cm = c.units.length;
    info.mass_unit_g = c.units.mass;
    info.time_unit_s = c.units.time;
    info.cosmology = true;
    info.omega_matter = c.model.omega_m();
    info.omega_lambda = c.model.omega_lambda();
    info.omega_baryon = c.model.omega_b();
    info.hubble = c.model.h();
    info.box_size_mpc_h = c.box_mpc_h;
    info.mean_molecular_weight = c.mean_molecular_weight;
  }
  bool open = false;
  for (int d = 0; d < 3; ++d) open = open || (geometry_.active(d) && !geometry_.periodic(d));
  if (open) {
    const Outflow out = outflow();
    info.outflow = {{"mass", out.mass}, {"energy", out.energy}, {"potential", out.potential},
                    {"momentum_x", out.momentum[0]}, {"momentum_y", out.momentum[1]}, {"momentum_z", out.momentum[2]}};
  }
  info.geometry = geometry_;
  info.refinement_ratio = static_cast<int>(params_.get_int("amr.refinement_ratio"));
  return info;
}

std::vector<io::OutputVariable> Simulation::output_variables() const {
  return snapshot_variables(hydro_config_, hydro_ != nullptr, gravity_.get());
}

void Simulation::write_output() {
  ScopedTimer t(timers_, "output");
  outputs_.write_snapshot(snapshot_info(), levels(), output_variables(), comm_, particles_.get());
}

void Simulation::write_checkpoint() {
  ScopedTimer t(timers_, "checkpoint");
  io::SnapshotInfo info = snapshot_info();
  // Everything the evolution reads besides the fields: then a restart continues bit for bit (the
  // output counters are added by Outputs).
  info.checkpoint_state = {{"time", time_},
                           {"cycle", double(cycle_)},
                           {"floor_cells", double(floor_cells_)},
                           {"fallback_faces", double(comm_.sum(static_cast<std::int64_t>(scratch_.fallback_faces)))},
                           {"internal_energy_fixes",
                            double(comm_.sum(static_cast<std::int64_t>(scratch_.internal_energy_fixes)))},
                           {"reflux_moves", double(comm_.sum(static_cast<std::int64_t>(reflux_moves_)))},
                           {"cell_updates", cell_updates_},
                           {"regrids", double(regridder_.regrids())},
                           {"mean_density", regridder_.mean_density()},
                           {"mean_particle_density", regridder_.mean_particle_density()}};
  {
    const Outflow out = outflow();
    info.checkpoint_state["outflow_mass"] = out.mass;
    info.checkpoint_state["outflow_energy"] = out.energy;
    info.checkpoint_state["outflow_potential"] = out.potential;
    for (int d = 0; d < 3; ++d) info.checkpoint_state["outflow_momentum_" + std::to_string(d)] = out.momentum[d];
    // What the non-conservative guards changed so far (counted on, by the root rank, after a restart).
    for (const GuardReport& g : guards()) {
      if (g.conservative) continue;
      info.checkpoint_state["guard_" + g.name + "_mass"] = g.mass;
      info.checkpoint_state["guard_" + g.name + "_energy"] = g.energy;
      for (int d = 0; d < 3; ++d) info.checkpoint_state["guard_" + g.name + "_momentum_" + std::to_string(d)] = g.momentum[d];
    }
    info.checkpoint_state["reflux_reverts"] = double(comm_.sum(static_cast<std::int64_t>(reflux_reverts_)));
  }
  for (int l = 0; l < num_levels(); ++l)
    info.checkpoint_state["level_steps_" + std::to_string(l)] = double(clock_.steps(l));
  outputs_.write_checkpoint(info, levels(), checkpoint_variables(hydro_config_, hydro_ != nullptr, *hierarchy_, gravity_.get()),
                            comm_, particles_.get());
}

void Simulation::restart(const std::string& checkpoint) {
  ScopedTimer t(timers_, "restart");
  const Outputs::Checkpoint cp(checkpoint);
  Outputs::Checkpoint::Run run;
  run.problem = params_.get_string("problem.name");
  run.info = snapshot_info();
  run.max_level = regridder_.max_level();
  run.refinement_ratio = params_.get_int("amr.refinement_ratio");
  run.gravity = gravity_ != nullptr;
  run.particles = particles_ != nullptr;
  run.fields = hierarchy_->fields();
  cp.check(run);
  cp.restore_levels(*hierarchy_);
  constexpr double kMaxCount = 0x1p53;
  time_ = cp.get("time");
  cycle_ = static_cast<long long>(cp.count("cycle", kMaxCount));
  outputs_.restore(cp);
  floor_cells_ = static_cast<long long>(cp.count("floor_cells", kMaxCount));
  // Checked on every rank (each holds the same state), so a damaged value stops all of them alike;
  // the root alone carries the count on.
  const long long fallback_faces = static_cast<long long>(cp.count("fallback_faces", kMaxCount));
  scratch_.fallback_faces = comm_.root() ? fallback_faces : 0;
  cell_updates_ = cp.get("cell_updates");  // a sum of cell counts, used only for the rate printed
  regridder_.set_regrids(static_cast<long long>(cp.count("regrids", kMaxCount)));
  const double mean_density = cp.get("mean_density");
  regridder_.set_means(mean_density, cp.get("mean_particle_density"));
  // The outflow counters (absent from checkpoints of older versions: 0), held by the root rank.
  outflow_ = Outflow{};
  outflow_.mass = cp.counter("outflow_mass", comm_);
  outflow_.energy = cp.counter("outflow_energy", comm_);
  outflow_.potential = cp.counter("outflow_potential", comm_);
  for (int d = 0; d < 3; ++d) outflow_.momentum[d] = cp.counter("outflow_momentum_" + std::to_string(d), comm_);
  const auto restore_guard = [&](const std::string& name, GuardChange& c) {
    c = GuardChange{};
    c.mass.add(cp.counter("guard_" + name + "_mass", comm_));
    c.energy.add(cp.counter("guard_" + name + "_energy", comm_));
    for (int d = 0; d < 3; ++d) c.momentum[d].add(cp.counter("guard_" + name + "_momentum_" + std::to_string(d), comm_));
  };
  restore_guard("floors", floor_change_);
  restore_guard("reflux_reverts", reflux_revert_change_);
  reflux_reverts_ = static_cast<long long>(cp.counter("reflux_reverts", comm_));
  scratch_.internal_energy_fixes = static_cast<long long>(cp.counter("internal_energy_fixes", comm_));
  reflux_moves_ = static_cast<long long>(cp.counter("reflux_moves", comm_));
  const std::size_t n = static_cast<std::size_t>(num_levels());
  clock_.reset(n, time_);
  for (std::size_t l = 0; l < n; ++l)
    clock_.set_steps(static_cast<int>(l), static_cast<long long>(cp.count("level_steps_" + std::to_string(l), kMaxCount)));
  rebuild_registers(1);
  if (gravity_) restore_gravity(cp.data(), checkpoint);
  start_time_ = time_;
  log::info(log::format("restarted from ", checkpoint, " at t = ", time_, ", cycle ", cycle_));
}

}  // namespace strata
