// The evolution loop: time step, ghost fill, split hydro sweeps, state checks, outputs, progress.
#include "strata/driver/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <csignal>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <tuple>

#include "strata/core/error.hpp"
#include "strata/core/sum.hpp"
#include "strata/core/log.hpp"
#include "strata/driver/pipeline.hpp"
#include "strata/io/xdmf.hpp"
#include "strata/parallel/distribution.hpp"

namespace strata {

using namespace hydro;

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;

std::string format_seconds(double s) {
  char buf[64];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.1fs", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1fmin", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1fh", s / 3600);
  return buf;
}
}  // namespace

void request_stop(int signal_number) { g_stop_signal = signal_number; }

Simulation::Simulation(const Params& params, const Comm& comm) : params_(params), comm_(comm) {
  start_wall_ = wall_seconds();
  const auto lo = params_.get_real_list("domain.lo");
  const auto hi = params_.get_real_list("domain.hi");
  const auto dims = params_.get_int_list("domain.root_dims");
  const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    const auto sd = static_cast<std::size_t>(d);
    geometry_.lo[sd] = lo[sd];
    geometry_.hi[sd] = hi[sd];
    geometry_.root_dims[d] = dims[sd];
    const auto b = params_.get_string_list(std::string("domain.boundary.") + axis[d]);
    geometry_.boundary[sd] = {boundary_from_string(b[0]), boundary_from_string(b[1])};
  }

  hydro_config_.gamma = params_.get_real("hydro.gamma");
  hydro_config_.reconstruction = reconstruction_from_string(params_.get_string("hydro.reconstruction"));
  hydro_config_.riemann = riemann_from_string(params_.get_string("hydro.riemann"));
  hydro_config_.limiter = limiter_from_string(params_.get_string("hydro.limiter"));
  hydro_config_.characteristic = params_.get_bool("hydro.characteristic");
  hydro_config_.ppm_flattening = params_.get_bool("hydro.ppm_flattening");
  hydro_config_.fields.dual_energy = params_.get_bool("hydro.dual_energy");
  hydro_config_.dual_energy_eta = params_.get_real("hydro.dual_energy_eta");
  hydro_config_.dual_energy_eta2 = params_.get_real("hydro.dual_energy_eta2");
  hydro_config_.density_floor = params_.get_real("hydro.density_floor");
  hydro_config_.pressure_floor = params_.get_real("hydro.pressure_floor");
  internal_energy_budget_ = params_.get_bool("hydro.internal_energy_budget");

  if (params_.get_bool("cosmology.enabled")) {
    // Code units from the box (cosmology/units.hpp): 4πG = 1, ρ̄_matter = 1, a = 1 today.
    try {
      const cosmology::Cosmology model(params_.get_real("cosmology.omega_matter"), params_.get_real("cosmology.omega_lambda"),
                                       params_.get_real("cosmology.omega_baryon"), params_.get_real("cosmology.hubble"));
      const double box = params_.get_real("cosmology.box_size");
      cosmology_ = std::make_unique<CosmologyContext>(
          CosmologyContext{model, cosmology::code_units(model, box), box, 1.0 / (1.0 + params_.get_real("cosmology.initial_redshift")),
                           params_.get_real("cosmology.mean_molecular_weight")});
    } catch (const InputError& e) {
      params_.fail("cosmology.omega_lambda", e.what());
    }
    max_expansion_ = params_.get_real("cosmology.max_expansion");
  }
  const ProblemInfo* info = ProblemRegistry::instance().find(params_.get_string("problem.name"));
  problem_ = info->create(ProblemContext{params_, geometry_, hydro_config_.gamma, cosmology_.get()});
  hydro_config_.fields.scalars = problem_->scalars();
  // Particles only (hydro.enabled = false): no solver, no gas fields, nothing of the gas runs.
  hydro_enabled_ = params_.get_bool("hydro.enabled");
  if (hydro_enabled_) hydro_ = std::make_unique<HydroSolver>(hydro_config_);
  else if (!hydro_config_.fields.scalars.empty())
    params_.fail("hydro.enabled", "problem " + info->name + " advects passive scalars with the gas, which would not be evolved");
  for (int d = 0; d < 3; ++d)
    for (int side = 0; side < 2; ++side)
      if (geometry_.boundary[static_cast<std::size_t>(d)][static_cast<std::size_t>(side)] == Boundary::Inflow &&
          !problem_->has_inflow())
        params_.fail(std::string("domain.boundary.") + axis[d],
                     "inflow needs a problem that defines its inflow state; " + info->name + " does not");

  stop_time_ = params_.get_real("time.stop_time");
  max_cycles_ = params_.get_int("time.max_cycles");
  cfl_ = params_.get_real("time.cfl");
  output_times_ = params_.get_real_list("output.times");
  if (cosmology_) {
    // Times are code times since the big bang: t = H0 t(a) / H0_code.
    const auto time_at = [this](double z) { return cosmology_->model.age(1.0 / (1.0 + z)) / cosmology_->units.hubble0; };
    time_ = time_at(params_.get_real("cosmology.initial_redshift"));
    stop_time_ = time_at(params_.get_real("time.stop_redshift"));
    for (double z : params_.get_real_list("output.redshifts")) output_times_.push_back(time_at(z));
  }
  std::sort(output_times_.begin(), output_times_.end());
  start_time_ = time_;
  output_interval_ = params_.get_int("output.interval");
  progress_interval_ = params_.get_int("output.progress_interval");
  output_dir_ = params_.get_string("output.dir");
  checkpoint_interval_ = params_.get_int("output.checkpoint_interval");
  checkpoint_seconds_ = 60.0 * params_.get_real("output.checkpoint_minutes");
  max_level_ = static_cast<int>(params_.get_int("amr.max_level"));
  regrid_interval_ = params_.get_int("amr.regrid_interval");
  flag_buffer_ = params_.get_int("amr.flag_buffer");
  efficiency_ = params_.get_real("amr.efficiency");
  criteria_ = refine_criteria_from(params_);
  if (cosmology_) criteria_.gravitational_constant = 0.25 / std::acos(-1.0);  // 4πG = 1
  if (max_level_ > 0 && !criteria_.any())
    params_.fail("amr.max_level", "AMR needs at least one refinement criterion under [amr.criteria]");

  // Everything above can still fail on bad input; only now is anything written.
  io::ensure_output_dir(output_dir_, comm_);
  initialise();
}

Simulation::~Simulation() = default;

void Simulation::initialise() {
  // "initialise" is the mesh, the initial state and the particles; the first gravity solve is
  // counted under the gravity operators it runs (so no time is counted twice).
  std::optional<ScopedTimer> t;
  t.emplace(timers_, "initialise");
  const Box domain = geometry_.root_box();
  // Tiles of at most mesh.max_patch_size; halved while there are fewer tiles than ranks, so every
  // rank has work (the solution does not depend on the tiling).
  const Index blocking = params_.get_int("mesh.blocking_factor");
  Index max_patch = params_.get_int("mesh.max_patch_size");
  std::vector<Box> tiles = tile_box(domain, max_patch, blocking);
  while (static_cast<int>(tiles.size()) < comm_.size() && max_patch / 2 >= blocking) {
    max_patch /= 2;
    tiles = tile_box(domain, max_patch, blocking);
  }

  // Each field's bytes go to the ledger under its kind (memory_kinds(): the ghost cells under
  // "hydro.ghosts", old states under "hydro.old_state").
  // Without the gas the hierarchy has no fields: only the patches gravity and particles live on.
  std::vector<FieldInfo> fields;
  if (hydro_enabled_) {
    fields = {{"density", -1, "hydro.state"}, {"momentum_x", 0, "hydro.state"}, {"momentum_y", 1, "hydro.state"},
              {"momentum_z", 2, "hydro.state"}, {"energy", -1, "hydro.state"}};
    if (hydro_config_.fields.dual_energy) fields.push_back({"internal_energy_density", -1, "hydro.dual_energy"});
    for (const std::string& name : hydro_config_.fields.scalars) fields.push_back({name + "_density", -1, "hydro.scalars"});
  }
  const Index ratio = params_.get_int("amr.refinement_ratio");
  const Index ghost_width = hydro_ ? hydro_->ghosts() : 0;
  hierarchy_ = std::make_unique<Hierarchy>(geometry_, ratio, std::move(fields), ghost_width, std::move(tiles), comm_,
                                           &memory_);
  // The coarse cells under a fine level's ghost zones and their slope stencil must be interior
  // cells of the parent (Hierarchy::properly_nested).
  nest_buffer_ = (ghost_width + ratio - 1) / ratio + 1;
  if (max_level_ > 0)
    hierarchy_->set_prolong_fix([this](const FieldSet& coarse, FieldSet& fine, const Box& region, const IntVect& r) {
      prolong_fallbacks_ += keep_positive(coarse, fine, region, r);
    });
  problem_->prepare(root(), comm_);
  if (hydro_enabled_) set_initial_state(root());
  level_time_.assign(1, time_);
  step_start_.assign(1, time_);
  step_end_.assign(1, time_);
  level_steps_.assign(1, 0);

  // Particles exist before the first flagging (the particle overdensity criterion reads them).
  if (params_.get_bool("particles.enabled")) create_particles();
  if (max_level_ > 0) {
    // The mean density of the box (the overdensity criterion) from the root level's cells.
    const Totals tot = totals();
    double volume = 1.0;
    for (int d = 0; d < 3; ++d)
      if (geometry_.active(d)) volume *= geometry_.hi[static_cast<std::size_t>(d)] - geometry_.lo[static_cast<std::size_t>(d)];
    mean_density_ = tot.mass / volume;
    if (particles_) {
      // The particle mass from its deposit onto the root, summed per patch in patch order: the
      // same bits on any number of ranks (so are the flags that compare against it).
      const std::unique_ptr<Level> density = particle_density(0);
      const Level& scratch = *density;
      std::vector<double> per(static_cast<std::size_t>(scratch.num_patches()), 0.0);
      for (int p : scratch.local_patches()) {
        CompensatedSum sum;
        const FieldSet& w = scratch.data(p);
        for_each_cell(w.interior(), [&](Index i, Index j, Index k) { sum.add(w(0, i, j, k)); });
        per[static_cast<std::size_t>(p)] = sum.value() * root().dx(0) * root().dx(1) * root().dx(2);
      }
      comm_.gather_per_patch(per, scratch.owner());
      CompensatedSum total;
      for (double m : per) total.add(m);
      mean_particle_density_ = total.value() / volume;
    }
    // The initial hierarchy: flag level k, cluster, set the new level k+1 from the problem (or,
    // for a problem that knows only its root cells, by prolongation from level k), repeat.
    for (int k = 0; k < max_level_; ++k) {
      std::vector<Box> boxes = refined_boxes(k);
      if (boxes.empty()) break;
      if (problem_->samples_refined_levels()) {
        hierarchy_->set_level(k + 1, hierarchy_->make_level(k + 1, std::move(boxes)));
        set_initial_state(hierarchy_->level(k + 1));
      } else {
        hierarchy_->regrid(k + 1, std::move(boxes), {});
      }
      if (particles_) {
        particles_->assign_to_hierarchy(*hierarchy_);
        memory_.set("particles", particles_->bytes());
      }
      level_time_.push_back(time_);
      step_start_.push_back(time_);
      step_end_.push_back(time_);
      level_steps_.push_back(0);
    }
    // The coarse cells under finer ones hold the average of their fine cells.
    for (int k = hierarchy_->num_levels() - 1; k >= 1; --k) hierarchy_->restrict_to_parent(k);
    rebuild_registers(1);
  }
  t.reset();
  if (params_.get_bool("gravity.enabled")) setup_gravity();  // nothing of gravity exists otherwise
  std::string levels;
  for (int l = 0; l < num_levels(); ++l)
    levels += (l ? ", " : "") + std::to_string(hierarchy_->level(l).num_patches()) + " patches / " +
              std::to_string(hierarchy_->level(l).cells()) + " cells";
  log::info(log::format("strata: problem ", params_.get_string("problem.name"), ", ", geometry_.dimensionality(), "D, root ",
                        geometry_.root_dims[0], "x", geometry_.root_dims[1], "x", geometry_.root_dims[2], ", ",
                        num_levels(), " level(s) (", levels, ") on ", comm_.size(), " rank(s), ",
                        hydro_ ? std::string(to_string(hydro_config_.reconstruction)) + "+" + to_string(hydro_config_.riemann)
                               : std::string("particles only (no gas)")));
}

void Simulation::set_initial_state(Level& level) {
  const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    for_each_cell(level.box(p), [&](Index i, Index j, Index k) {
      const std::array<double, 3> c{level.centre(0, i), level.centre(1, j), level.centre(2, k)};
      const GasState s = problem_->state(c, dx);
      set_conserved(u, u.layout().index(i, j, k), s);
    });
  }
}

long long Simulation::keep_positive(const FieldSet& coarse, FieldSet& fine, const Box& region, const IntVect& r) const {
  // The limited linear profiles keep ρ and E within their coarse neighbourhoods but not E − ρv²/2:
  // in cold, fast flow a fine cell can come out with negative internal energy. Its whole coarse
  // cell then takes the coarse value (piecewise constant: conservative, and as valid as the parent).
  const HydroConfig& c = hydro_config_;
  const int ie = c.fields.internal_energy();
  std::vector<IntVect> bad;
  for_each_cell(region, [&](Index i, Index j, Index k) {
    const Index n = fine.layout().index(i, j, k);
    const double rho = fine.field(kDensity)[n];
    const double e = specific_internal_energy(rho, fine.field(kMomentumX)[n], fine.field(kMomentumY)[n],
                                              fine.field(kMomentumZ)[n], fine.field(kEnergy)[n],
                                              ie >= 0 ? fine.field(ie)[n] : 0.0, c.fields.dual_energy, c.dual_energy_eta);
    if (!(rho > 0.0) || !(e > 0.0)) {
      const IntVect cell{floor_div(i, r[0]), floor_div(j, r[1]), floor_div(k, r[2])};
      if (bad.empty() || !(bad.back() == cell)) bad.push_back(cell);
    }
  });
  long long replaced = 0;
  std::sort(bad.begin(), bad.end(), [](const IntVect& a, const IntVect& b) {
    return std::make_tuple(a[2], a[1], a[0]) < std::make_tuple(b[2], b[1], b[0]);
  });
  bad.erase(std::unique(bad.begin(), bad.end(), [](const IntVect& a, const IntVect& b) { return a == b; }), bad.end());
  for (const IntVect& cell : bad) {
    const Box children = intersect(Box{cell, cell}.refined(r), region);
    for (int f = 0; f < fine.num_fields(); ++f) {
      const double v = coarse(f, cell[0], cell[1], cell[2]);
      for_each_cell(children, [&](Index i, Index j, Index k) { fine(f, i, j, k) = v; });
    }
    replaced += children.cells();
  }
  return replaced;
}

double Simulation::level_rate(int l) {
  const Level& level = hierarchy_->level(l);
  const std::array<bool, 3> active{geometry_.active(0), geometry_.active(1), geometry_.active(2)};
  const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
  double rate = 0.0;
  for (int p : level.local_patches()) rate = std::max(rate, hydro_->signal_rate(level.data(p), active, dx));
  rate = comm_.max(rate);
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    check_state();
    throw RuntimeFailure(log::format("time step: no finite signal speed on level ", l, " at t = ", level_time_[static_cast<std::size_t>(l)]));
  }
  return rate;
}

double Simulation::scale_factor(double t) const {
  if (!cosmology_) return 1.0;
  return cosmology_->model.scale_factor(t * cosmology_->units.hubble0);
}

double Simulation::hubble_rate(double t) const {
  if (!cosmology_) return 0.0;
  return cosmology_->units.hubble0 * cosmology_->model.E(scale_factor(t));
}

Simulation::StepBackground Simulation::step_background(double t, double dt) const {
  StepBackground b;
  if (!cosmology_) return b;
  b.a_open = scale_factor(t + 0.25 * dt);
  b.a_mid = scale_factor(t + 0.5 * dt);
  b.a_close = scale_factor(t + 0.75 * dt);
  // The rates of the two halves are their mean rates, ln(a_end / a_start) / (Δt/2): the exact
  // exponential factors of the expansion sources and the particle drag then multiply to exactly
  // a_start/a_end over any run (v ∝ 1/a, T ∝ a^(−3(γ−1)) to round-off where nothing else acts).
  if (dt > 0.0) {
    b.h_open = std::log(b.a_mid / scale_factor(t)) / (0.5 * dt);
    b.h_close = std::log(scale_factor(t + dt) / b.a_mid) / (0.5 * dt);
  } else {
    b.h_open = b.h_close = hubble_rate(t);
  }
  return b;
}

template <class Change>
void Simulation::with_internal_energy_tally(int l, int p, Change&& change) {
  if (!internal_energy_budget_) {
    change();
    return;
  }
  FieldSet& u = hierarchy_->level(l).data(p);
  const double* e = u.field(hydro_config_.fields.internal_energy());
  const std::vector<double> before(e, e + u.field_size());
  change();
  tally_internal_energy(l, u, covered_cells(l, p), before);
}

void Simulation::expand(int l, double dt, double hubble, bool old_state) {
  ScopedTimer t(timers_, "expansion");
  for (int p : hierarchy_->level(l).local_patches()) {
    if (old_state) {
      apply_expansion(hierarchy_->old_data(l, p), hydro_config_, dt, hubble);
      continue;
    }
    FieldSet& u = hierarchy_->level(l).data(p);
    with_internal_energy_tally(l, p, [&] { apply_expansion(u, hydro_config_, dt, hubble); });
  }
}

double Simulation::compute_dt() {
  ScopedTimer t(timers_, "timestep");
  // Comoving: Δt ≤ C a Δx / max(|v| + c) (the fluxes carry 1/a), and Δa/a ≤ max_expansion.
  // Particles only: no gas, no CFL limit from it.
  double dt = hydro_ ? cfl_ * scale_factor(time_) / level_rate(0) : std::numeric_limits<double>::infinity();
  if (gravity_) dt = std::min(dt, gravity_timestep());
  if (cosmology_) dt = std::min(dt, max_expansion_ / hubble_rate(time_));
  if (time_ + dt > stop_time_) dt = stop_time_ - time_;
  const std::size_t next = upcoming_output();
  if (next < output_times_.size() && time_ + dt > output_times_[next]) dt = output_times_[next] - time_;
  return dt;
}

std::size_t Simulation::upcoming_output() const {
  // The first output time after now: run() moves next_output_time_ past the times it has written;
  // a caller stepping by itself (step()) must not be held at an output time already reached.
  std::size_t next = next_output_time_;
  while (next < output_times_.size() && output_times_[next] <= time_) ++next;
  return next;
}

void Simulation::step() {
  const double dt = compute_dt();
  double t_new = time_ + dt;
  // Land exactly on requested output times despite rounding in the sum.
  const std::size_t next = upcoming_output();
  if (next < output_times_.size() && std::fabs(t_new - output_times_[next]) <= 1e-14 * std::max(1.0, std::fabs(t_new)))
    t_new = output_times_[next];
  if (std::fabs(t_new - stop_time_) <= 1e-14 * std::max(1.0, std::fabs(stop_time_))) t_new = stop_time_;
  level_step(0, dt, t_new);
  time_ = t_new;
  ++cycle_;

  if (progress_interval_ > 0 && cycle_ % progress_interval_ == 0) {
    const double elapsed = wall_seconds() - start_wall_;
    const double rate = cell_updates_ / std::max(elapsed, 1e-9);
    const double done = time_ - start_time_;
    const double left_time = stop_time_ > start_time_ ? elapsed * (stop_time_ - time_) / std::max(done, 1e-300) : 0;
    const double left_cycles = elapsed * double(max_cycles_ - cycle_) / double(cycle_);
    char buf[200];
    std::snprintf(buf, sizeof buf, "cycle %6lld  t = %.6e  dt = %.3e  %.3g cells/s  eta %s", cycle_, time_, dt, rate,
                  format_seconds(std::min(left_time, left_cycles)).c_str());
    std::string line = buf;
    if (cosmology_) {
      std::snprintf(buf, sizeof buf, "  z = %.4f", 1.0 / scale_factor(time_) - 1.0);
      line += buf;
    }
    if (num_levels() > 1) {
      line += "  levels";
      for (int l = 0; l < num_levels(); ++l) line += " " + std::to_string(hierarchy_->level(l).cells());
    }
    log::info(line);
  }
}

double Simulation::time_fraction(int l) const {
  if (l == 0) return 1.0;
  const std::size_t p = static_cast<std::size_t>(l - 1);
  const double span = step_end_[p] - step_start_[p];
  if (!(span > 0.0)) return 1.0;
  return std::clamp((level_time_[static_cast<std::size_t>(l)] - step_start_[p]) / span, 0.0, 1.0);
}

InflowFill Simulation::inflow_of(int l) {
  if (!problem_->has_inflow() || l < 0) return {};
  const Level* level = &hierarchy_->level(l);
  return [this, level](FieldSet& u, int dim, int side, const Box& region) {
    fill_inflow(*level, level_time_[static_cast<std::size_t>(level->index())], u, dim, side, region);
  };
}

void Simulation::fill_level_ghosts(int l, Index width) {
  ScopedTimer t(timers_, "ghost_fill");
  if (l == 0) {
    hierarchy_->fill_ghosts(0, 1.0, width, inflow_of(0));
    return;
  }
  // The parent's boundary rule is evaluated at this level's time.
  InflowFill coarse;
  if (problem_->has_inflow()) {
    const Level* parent = &hierarchy_->level(l - 1);
    const double t = level_time_[static_cast<std::size_t>(l)];
    coarse = [this, parent, t](FieldSet& u, int dim, int side, const Box& region) {
      fill_inflow(*parent, t, u, dim, side, region);
    };
  }
  hierarchy_->fill_ghosts(l, time_fraction(l), width, inflow_of(l), coarse);
}

void Simulation::level_step(int l, double dt, double t_new) {
  const std::size_t ul = static_cast<std::size_t>(l);
  Level& level = hierarchy_->level(l);
  const bool has_child = l + 1 < num_levels();
  // Split step (Strang): expansion ½Δt, gravity kick ½Δt, sweeps Δt, kick ½Δt, expansion ½Δt; each
  // piece takes a and H at its own middle (step_background).
  StepBackground bg;
  if (cosmology_) {
    ScopedTimer t(timers_, "expansion_background");
    bg = step_background(level_time_[ul], dt);
  }
  if (cosmology_ && hydro_) expand(l, 0.5 * dt, bg.h_open);
  if (gravity_) {  // opening half-kick with g^n (src/driver/gravity.cpp)
    gravity_kick(l, 0.5 * dt, bg.a_open);
    if (particles_) particle_kick(l, 0.5 * dt, bg.a_open, bg.h_open);  // level l's own particles
  }
  if (hydro_) fill_level_ghosts(l);
  if (flux_energy_) save_step_density(l);  // the energy source's split between the cells of a face
  if (has_child) {
    // The state at t^n for the finer levels' time interpolation: the opening pieces taken back out.
    hierarchy_->save_old_state(l);
    if (gravity_) unkick_old_state(l, 0.5 * dt, bg.a_open);
    if (cosmology_) expand(l, -0.5 * dt, bg.h_open, true);
    registers_[ul + 1]->reset();
    if (flux_energy_) energy_registers_[ul + 1]->reset();
  }
  if (hydro_) {
    ScopedTimer t(timers_, "hydro_sweeps");
    std::array<int, 3> order{};
    int n = 0;
    for (int d = 0; d < 3; ++d)
      if (geometry_.active(d)) order[static_cast<std::size_t>(n++)] = d;
    if (level_steps_[ul] % 2 == 1) std::reverse(order.begin(), order.begin() + n);
    const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
    const double dt_flux = cosmology_ ? dt / bg.a_mid : dt;  // the fluxes' 1/a
    FluxRegister* as_fine = l > 0 ? registers_[ul].get() : nullptr;
    FluxRegister* as_coarse = has_child ? registers_[ul + 1].get() : nullptr;
    // Each direction's sweeps over the level are timed apart (hydro_sweep_x/y/z: one call per
    // level step), and so are the dual-energy passes before and after them (dual_energy);
    // hydro_sweeps holds them all.
    std::array<double, 3> sweep_seconds{0.0, 0.0, 0.0};
    double dual_seconds = 0.0;  // the dual-energy passes (begin_step, end_step), with dual energy
    if (flux_energy_) step_mass_flux_.assign(level.local_patches().size(), {});
    for (int p : level.local_patches()) {
      const bool fine_faces = as_fine && as_fine->has_fine_faces(p);
      const bool coarse_faces = as_coarse && as_coarse->has_coarse_faces(p);
      const bool open_faces = touches_open_face(l, p);
      // The fluxes through coarse-fine faces go to the flux registers (refluxing); those through
      // the domain's open faces are counted (outflow()).
      FieldSet& u = level.data(p);
      // The budget of ρe: its values before each piece of the step, and the cells that count.
      std::vector<double> ie_before;
      std::vector<std::uint8_t> covered;
      if (internal_energy_budget_) covered = covered_cells(l, p);
      auto keep_internal_energy = [&] {
        if (!internal_energy_budget_) return;
        const double* e = u.field(hydro_config_.fields.internal_energy());
        ie_before.assign(e, e + u.field_size());
      };
      HydroSolver::FluxSink sink;
      if (fine_faces || coarse_faces || open_faces || flux_energy_ || internal_energy_budget_)
        sink = [&](int dir, const Box& faces, const std::vector<double>& flux) {
          if (fine_faces) as_fine->add_fine(p, dir, faces, flux.data(), dt_flux);
          if (coarse_faces) as_coarse->add_coarse(p, dir, faces, flux.data(), dt_flux);
          if (open_faces) count_outflow(l, p, dir, faces, flux, dt_flux);
          if (flux_energy_) keep_mass_flux(l, p, dir, faces, flux, dt_flux);
          if (internal_energy_budget_)
            tally_internal_energy(l, u, covered, ie_before, dir, &faces, flux.data(), dt_flux / dx[static_cast<std::size_t>(dir)]);
        };
      double start = wall_seconds();
      hydro_->begin_step(u, order, n, scratch_);
      dual_seconds += wall_seconds() - start;
      for (int s = 0; s < n; ++s) {
        keep_internal_energy();
        start = wall_seconds();
        hydro_->sweep(u, order, s, dt_flux, dx, scratch_, sink);
        sweep_seconds[static_cast<std::size_t>(order[static_cast<std::size_t>(s)])] += wall_seconds() - start;
      }
      keep_internal_energy();
      start = wall_seconds();
      hydro_->end_step(u, scratch_);
      dual_seconds += wall_seconds() - start;
      if (internal_energy_budget_) tally_internal_energy(l, u, covered, ie_before);  // the resets from E
    }
    if (hydro_config_.fields.dual_energy) timers_.add("dual_energy", dual_seconds);
    static const char* sweep_timer[3] = {"hydro_sweep_x", "hydro_sweep_y", "hydro_sweep_z"};
    for (int s = 0; s < n; ++s) {
      const int d = order[static_cast<std::size_t>(s)];
      timers_.add(sweep_timer[d], sweep_seconds[static_cast<std::size_t>(d)]);
    }
    note_sweep_scratch();
  }
  if (hydro_ && (hydro_config_.density_floor > 0.0 || hydro_config_.pressure_floor > 0.0)) {
    ScopedTimer t(timers_, "floors");
    long long raised = 0;
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    for (int p : level.local_patches()) {
      FieldSet& u = level.data(p);
      // What the floors add, over the cells not covered by a finer level (the composite grid).
      std::vector<double> before(static_cast<std::size_t>(hydro::kNumBaseFields * u.field_size()));
      for (int f = 0; f < hydro::kNumBaseFields; ++f)
        std::copy(u.field(f), u.field(f) + u.field_size(), before.begin() + f * u.field_size());
      long long here = 0;
      with_internal_energy_tally(l, p, [&] { here = apply_floors(u, hydro_config_); });
      raised += here;
      if (here == 0) continue;
      const std::vector<std::uint8_t> covered = covered_cells(l, p);
      for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
        const Index n = u.layout().index(i, j, k);
        if (covered[static_cast<std::size_t>(n)]) return;
        double change[hydro::kNumBaseFields];
        for (int f = 0; f < hydro::kNumBaseFields; ++f)
          change[f] = u.field(f)[n] - before[static_cast<std::size_t>(f * u.field_size() + n)];
        floor_change_.add(change, volume);
      });
    }
    raised = comm_.sum(static_cast<std::int64_t>(raised));
    if (raised > 0) {
      floor_cells_ += raised;
      log::warning(log::format("cycle ", cycle_ + 1, ", level ", l, ": floors raised ", raised, " cell(s)"));
    }
  }
  if (gravity_) {  // drift, g^{n+1}, closing half-kick
    if (particles_) drift_particles(l, dt, t_new, bg.a_mid);
    if (has_child) gravity_->save_old_state(l);  // φ at t^n for the finer levels' boundary values
    if (flux_energy_) save_old_potential(l);
    update_gravity(l, l == 0 ? 1.0 : std::clamp((t_new - step_start_[ul - 1]) / (step_end_[ul - 1] - step_start_[ul - 1]), 0.0, 1.0),
                   scale_factor(t_new), t_new);
    gravity_kick(l, 0.5 * dt, bg.a_close);
    if (particles_) {  // level l's particles: g at t^{n+1} from this level, the closing half-kick
      {
        ScopedTimer t(timers_, "particle_accel");
        gravity::interpolate_acceleration(gravity_->level(l), kAcceleration, *particles_, particle_accel_, deposit_kernel_);
      }
      particle_kick(l, 0.5 * dt, bg.a_close, bg.h_close);
    }
    if (flux_energy_) flux_energy_source(l);
  }
  if (cosmology_ && hydro_) expand(l, 0.5 * dt, bg.h_close);
  cell_updates_ += double(level.cells());
  ++level_steps_[ul];
  step_start_[ul] = level_time_[ul];
  step_end_[ul] = t_new;
  if (has_child) {
    evolve_level(l + 1, t_new);
    {
      ScopedTimer t(timers_, "restriction");
      hierarchy_->restrict_to_parent(l + 1);
    }
    {
      ScopedTimer t(timers_, "reflux");
      reflux(l);
    }
  }
  level_time_[ul] = t_new;
  step_start_[ul] = t_new;  // synchronised with the finer levels again
  // Regrid the finer levels when due, unless this was the last sub-step of a parent step after
  // which the parent rebuilds them anyway (one rebuild instead of two at the same time).
  const bool parent_rebuilds = l > 0 && t_new == step_end_[ul - 1] && level_steps_[ul - 1] % regrid_interval_ == 0;
  if (l < max_level_ && level_steps_[ul] % regrid_interval_ == 0 && !parent_rebuilds) regrid(l);
  if (particles_ && gravity_ && l < max_level_) {
    // Levels l and finer are all at t_new: the particles they own go to the finest level holding
    // them (the finer levels may also have been rebuilt), with g from that level at t_new.
    for (std::size_t k = ul + 1; k < particle_time_.size(); ++k) particle_time_[k] = t_new;
    {
      ScopedTimer t(timers_, "particle_migrate");
      migrate_particles(l, Particles::Search::Finest);
    }
    particle_accelerations(l);
  }
}

void Simulation::evolve_level(int l, double t_end) {
  const std::size_t ul = static_cast<std::size_t>(l);
  while (level_time_[ul] < t_end) {
    double rate;
    {
      ScopedTimer t(timers_, "timestep");
      rate = level_rate(l) / scale_factor(level_time_[ul]);
      if (gravity_) rate = std::max(rate, cfl_ / gravity_timestep(l));
    }
    // Equal sub-steps to the parent's time, each within the CFL limit.
    const double remaining = t_end - level_time_[ul];
    const double steps = std::max(1.0, std::ceil(remaining * rate / cfl_ * (1.0 - 1e-12)));
    const double dt = remaining / steps;
    const bool last = steps == 1.0;
    level_step(l, dt, last ? t_end : level_time_[ul] + dt);
  }
}

void Simulation::rebuild_registers(int from) {
  // A register holds the sums of its coarse level's current step: only those of changed levels
  // may be rebuilt (a regrid of the levels above `base` happens while level base-1 is mid-step).
  registers_.resize(static_cast<std::size_t>(num_levels()));
  registers_[0].reset();
  for (int l = std::max(1, from); l < num_levels(); ++l) {
    registers_[static_cast<std::size_t>(l)] =
        std::make_unique<FluxRegister>(hierarchy_->level(l - 1), hierarchy_->level(l), hierarchy_->num_fields());
    registers_[static_cast<std::size_t>(l)]->claim_memory(&memory_, "hydro.flux_registers");
  }
  rebuild_energy_registers(from);
}

void Simulation::note_sweep_scratch() {
  // The sweep's reused buffers grow to the largest patch and stay: their size after a step.
  std::size_t bytes = (scratch_.pencil_energy.capacity() + scratch_.neighbour_energy.capacity() +
                       scratch_.captured.capacity()) * sizeof(double) + scratch_.face_ok.capacity();
  for (hydro::PencilBuffer* b : {&scratch_.cells, &scratch_.left, &scratch_.right, &scratch_.flux})
    bytes += static_cast<std::size_t>(b->view().num_vars) * static_cast<std::size_t>(b->length()) * sizeof(double);
  memory_.set("hydro.sweep_scratch", bytes);
}

std::unique_ptr<Level> Simulation::particle_density(int k) const {
  const Level& level = hierarchy_->level(k);
  auto density = std::make_unique<Level>(geometry_, k, level.ratio_to_root(), level.boxes(), level.owner(), IntVect{0, 0, 0},
                                         std::vector<FieldInfo>{{"particle_density", -1, "particles.density_scratch"}}, comm_,
                                         &memory_);
  gravity::deposit(*density, 0, *particles_, gravity::DepositKernel::CIC, gravity::DepositMode::Replace);
  return density;
}

std::vector<Box> Simulation::refined_boxes(int k) {
  Level& level = hierarchy_->level(k);
  std::optional<ScopedTimer> flag_timer(std::in_place, timers_, "regrid_flag");
  // The criteria read one neighbour on each side: only that layer of ghost cells is filled.
  if (criteria_.stencil() > 0) fill_level_ghosts(k, criteria_.stencil());
  const IntVect ratio = hierarchy_->refinement_ratio();
  // Flag every local patch; every rank then sees every flagged cell (the clustering runs on all
  // ranks alike, so the new boxes do not depend on the decomposition).
  FlagContext ctx;
  ctx.level = k;
  for (int d = 0; d < 3; ++d) {
    const std::size_t ud = static_cast<std::size_t>(d);
    ctx.active[ud] = geometry_.active(d);
    ctx.dx[ud] = level.dx(d);
    ctx.lo[ud] = geometry_.lo[ud];
  }
  ctx.mean_density = mean_density_;
  ctx.root_cell_volume = 1.0;
  for (int d = 0; d < 3; ++d)
    if (geometry_.active(d)) ctx.root_cell_volume *= root().dx(d);
  ctx.ratio = double(ratio[0] > 1 ? ratio[0] : (ratio[1] > 1 ? ratio[1] : ratio[2]));
  ctx.mean_particle_density = mean_particle_density_;
  // The particle criterion reads the particles' CIC density on this level's cells (ENZO's).
  const std::unique_ptr<Level> particles_on_level =
      particles_ && !criteria_.particle_overdensity.empty() ? particle_density(k) : nullptr;
  std::vector<std::int64_t> mine;
  for (int p : level.local_patches()) {
    FlagField flags(level.box(p));
    flag_cells(level.data(p), level.box(p), hydro_config_, criteria_, ctx, flags,
               particles_on_level ? &particles_on_level->data(p) : nullptr);
    const std::uint8_t* f = flags.data();
    Index at = 0;
    for_each_cell(level.box(p), [&](Index i, Index j, Index kk) {
      if (f[at++]) {
        mine.push_back(i);
        mine.push_back(j);
        mine.push_back(kk);
      }
    });
  }
  const std::vector<std::int64_t> all = comm_.all_gather(mine);
  // Cells under the existing level k+2 stay flagged (grown by the nesting buffer), so that the
  // finer levels keep nesting in the new level k+1.
  std::vector<Box> keep;
  if (k + 2 < num_levels()) {
    IntVect r2;
    for (int d = 0; d < 3; ++d) r2[d] = ratio[d] * ratio[d];
    for (const Box& b : hierarchy_->level(k + 2).boxes())
      keep.push_back(intersect(b.coarsened(r2).grown(geometry_.ghosts(static_cast<int>(nest_buffer_))), level.domain()));
  }
  if (all.empty() && keep.empty()) return {};
  Box bound;
  bool first = true;
  auto extend = [&](const Box& b) {
    if (first) {
      bound = b;
      first = false;
      return;
    }
    for (int d = 0; d < 3; ++d) {
      bound.lo[d] = std::min(bound.lo[d], b.lo[d]);
      bound.hi[d] = std::max(bound.hi[d], b.hi[d]);
    }
  };
  for (std::size_t n = 0; n < all.size(); n += 3) extend(Box{{all[n], all[n + 1], all[n + 2]}, {all[n], all[n + 1], all[n + 2]}});
  for (const Box& b : keep) extend(b);
  const IntVect buffer = geometry_.ghosts(static_cast<int>(flag_buffer_));
  FlagField flags(intersect(bound.grown(buffer), level.domain()));
  for (std::size_t n = 0; n < all.size(); n += 3) flags.set(all[n], all[n + 1], all[n + 2]);
  flags.grow(flag_buffer_, level.domain());
  for (const Box& b : keep) flags.set(b);
  flag_timer.reset();

  // The boxes are a function of the flags and of level k's boxes (the nesting) alone: when
  // neither changed since the last clustering of this level, its boxes are the answer.
  const std::size_t uk = static_cast<std::size_t>(k);
  if (cluster_memo_.size() <= uk) cluster_memo_.resize(uk + 1);
  ClusterMemo& memo = cluster_memo_[uk];
  if (memo.valid && memo.flags == flags && memo.parent_boxes == level.boxes()) {
    timers_.add("regrid_reuse", 0.0);
    return memo.boxes;
  }
  ScopedTimer cluster_timer(timers_, "regrid_cluster");
  // Cluster in level k's index space with the blocking factor of level k+1 coarsened, so that the
  // refined boxes are multiples of mesh.blocking_factor and at most mesh.max_patch_size.
  const Index r = ratio[0] > 1 ? ratio[0] : (ratio[1] > 1 ? ratio[1] : ratio[2]);
  const Index blocking = std::max<Index>(1, params_.get_int("mesh.blocking_factor") / r);
  ClusterOptions opt;
  opt.domain = level.domain();
  opt.efficiency = efficiency_;
  opt.blocking = blocking;
  opt.max_size = std::max<Index>(blocking, params_.get_int("mesh.max_patch_size") / r);
  std::vector<Box> boxes = cluster_flags(flags, opt);
  const std::array<bool, 3> periodic{geometry_.active(0) && geometry_.periodic(0), geometry_.active(1) && geometry_.periodic(1),
                                     geometry_.active(2) && geometry_.periodic(2)};
  if (k > 0) boxes = enforce_nesting(std::move(boxes), level.boxes(), nest_buffer_, level.domain(), blocking, periodic);
  for (Box& b : boxes) b = b.refined(ratio);
  memo.valid = true;
  memo.flags = std::move(flags);
  memo.parent_boxes = level.boxes();
  memo.boxes = boxes;
  std::size_t bytes = 0;
  for (const ClusterMemo& m : cluster_memo_)
    bytes += m.flags.bytes() + (m.parent_boxes.capacity() + m.boxes.capacity()) * sizeof(Box);
  memory_.set("amr.cluster_memo", bytes);
  return boxes;
}

void Simulation::regrid(int base) {
  ScopedTimer t(timers_, "regrid");
  bool changed = false;
  for (int k = base; k < max_level_ && k < num_levels(); ++k) {
    std::vector<Box> boxes = refined_boxes(k);
    if (boxes.empty()) {
      if (k + 1 < num_levels()) {
        hierarchy_->truncate(k + 1);
        changed = true;
      }
      break;
    }
    // Skip the rebuild when the level would come out the same.
    if (k + 1 < num_levels() && boxes == hierarchy_->level(k + 1).boxes()) continue;
    const std::size_t uk = static_cast<std::size_t>(k);
    InflowFill coarse;
    if (problem_->has_inflow()) {
      const Level* parent = &hierarchy_->level(k);
      const double tk = level_time_[uk];
      coarse = [this, parent, tk](FieldSet& u, int dim, int side, const Box& region) {
        fill_inflow(*parent, tk, u, dim, side, region);
      };
    }
    const bool added = k + 1 == num_levels();
    {
      ScopedTimer rebuild(timers_, "regrid_rebuild");
      hierarchy_->regrid(k + 1, std::move(boxes), coarse);
    }
    if (added) {
      level_time_.push_back(level_time_[uk]);
      step_start_.push_back(level_time_[uk]);
      step_end_.push_back(level_time_[uk]);
      level_steps_.push_back(0);
    }
    changed = true;
  }
  const std::size_t n = static_cast<std::size_t>(num_levels());
  level_time_.resize(n);
  step_start_.resize(n);
  step_end_.resize(n);
  level_steps_.resize(n);
  if (changed) {
    ++regrids_;
    ScopedTimer rebuild(timers_, "regrid_rebuild");
    rebuild_registers(base + 1);
    if (gravity_) sync_gravity_levels(base + 1);
  }
}

void Simulation::set_conserved(FieldSet& u, Index n, const GasState& s) const {
  const double gm1 = hydro_config_.gamma - 1.0;
  u.field(kDensity)[n] = s.density;
  double kinetic = 0;
  for (int d = 0; d < 3; ++d) {
    const double v = s.velocity[static_cast<std::size_t>(d)];
    u.field(momentum(d))[n] = s.density * v;
    kinetic += 0.5 * s.density * v * v;
  }
  u.field(kEnergy)[n] = s.pressure / gm1 + kinetic;
  if (hydro_config_.fields.dual_energy) u.field(hydro_config_.fields.internal_energy())[n] = s.pressure / gm1;
  for (std::size_t q = 0; q < hydro_config_.fields.scalars.size(); ++q)
    u.field(hydro_config_.fields.first_scalar() + static_cast<int>(q))[n] = s.density * s.scalars[q];
}

void Simulation::fill_inflow(const Level& level, double t, FieldSet& u, int dim, int side, const Box& region) const {
  const Box& domain = level.domain();
  for_each_cell(region, [&](Index i, Index j, Index k) {
    const std::array<double, 3> c{level.centre(0, i), level.centre(1, j), level.centre(2, k)};
    const Index n = u.layout().index(i, j, k);
    GasState s;
    if (problem_->inflow(c, t, dim, side, s)) {
      set_conserved(u, n, s);
      return;
    }
    IntVect m{i, j, k};
    m[dim] = side == 0 ? 2 * domain.lo[dim] - 1 - m[dim] : 2 * domain.hi[dim] + 1 - m[dim];
    const Index src = u.layout().index(m[0], m[1], m[2]);
    for (int f = 0; f < u.num_fields(); ++f) u.field(f)[n] = (f == momentum(dim) ? -1.0 : 1.0) * u.field(f)[src];
  });
}

void Simulation::check_state() {
  if (!hydro_) return;  // particles only: no gas state to check
  std::string message;
  for (int l = 0; l < num_levels() && message.empty(); ++l) {
    const Level& level = hierarchy_->level(l);
    for (int p : level.local_patches()) {
      const BadCell bad = find_bad_cell(level.data(p), hydro_config_);
      if (bad.found) {
        char buf[400];
        std::snprintf(buf, sizeof buf,
                      "bad state at t = %.9g (cycle %lld), level %d, patch %d, cell (%lld,%lld,%lld): density %.6g, "
                      "pressure %.6g, velocity (%.6g, %.6g, %.6g)",
                      level_time_.empty() ? time_ : level_time_[static_cast<std::size_t>(l)], cycle_, l, p,
                      (long long)bad.cell[0], (long long)bad.cell[1], (long long)bad.cell[2], bad.density, bad.pressure,
                      bad.velocity[0], bad.velocity[1], bad.velocity[2]);
        message = buf;
        break;
      }
    }
  }
  if (comm_.any(!message.empty())) {
    if (!message.empty()) log::error(message);
    // Keep what there is for the post-mortem, under a name that cannot be mistaken for a result.
    const std::string path = (std::filesystem::path(output_dir_) / "snapshot_failure.h5").string();
    const io::SnapshotInfo info = snapshot_info();
    io::write_snapshot(path, info, levels(), output_variables(), comm_, particles_.get());
    throw RuntimeFailure(message.empty() ? "bad state on another rank (see its message); wrote " + path
                                         : message + "; wrote " + path);
  }
}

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
  std::vector<io::OutputVariable> vars;
  const HydroConfig cfg = hydro_config_;
  if (!hydro_) {  // particles only: no gas fields; the potential below
    if (gravity_) {
      const Hierarchy* g = gravity_.get();
      vars.push_back({"potential", {}, [g](const Level& level, int p, double* out) {
                        const FieldSet& w = g->level(level.index()).data(p);
                        Index at = 0;
                        for_each_cell(w.interior(), [&](Index i, Index j, Index k) { out[at++] = w(kPotential, i, j, k); });
                      }});
    }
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
  if (gravity_) {
    const Hierarchy* g = gravity_.get();
    vars.push_back({"potential", {}, [g, each](const Level& level, int p, double* out) {
                      const FieldSet& w = g->level(level.index()).data(p);
                      each(w, out, [&](Index n) { return w.field(kPotential)[n]; });
                    }});
  }
  return vars;
}

void Simulation::write_output() {
  ScopedTimer t(timers_, "output");
  char name[64];
  std::snprintf(name, sizeof name, "snapshot_%04d.h5", output_count_++);
  const std::string path = (std::filesystem::path(output_dir_) / name).string();
  io::SnapshotInfo info = snapshot_info();
  io::write_snapshot(path, info, levels(), output_variables(), comm_, particles_.get());
  if (comm_.root()) io::write_xdmf(path, info, levels(), output_variables());
  last_output_ = path;
  log::info("wrote " + path);
}

void Simulation::write_checkpoint() {
  ScopedTimer t(timers_, "checkpoint");
  char name[64];
  std::snprintf(name, sizeof name, "checkpoint_%04d.h5", checkpoint_count_++);
  const std::string path = (std::filesystem::path(output_dir_) / name).string();
  io::SnapshotInfo info = snapshot_info();
  // Everything the evolution reads besides the fields: then a restart continues bit for bit.
  info.checkpoint_state = {{"time", time_},
                           {"cycle", double(cycle_)},
                           {"output_count", double(output_count_)},
                           {"checkpoint_count", double(checkpoint_count_)},
                           {"next_output_time", double(next_output_time_)},
                           {"floor_cells", double(floor_cells_)},
                           {"fallback_faces", double(comm_.sum(static_cast<std::int64_t>(scratch_.fallback_faces)))},
                           {"internal_energy_fixes",
                            double(comm_.sum(static_cast<std::int64_t>(scratch_.internal_energy_fixes)))},
                           {"reflux_moves", double(comm_.sum(static_cast<std::int64_t>(reflux_moves_)))},
                           {"cell_updates", cell_updates_},
                           {"regrids", double(regrids_)},
                           {"mean_density", mean_density_},
                           {"mean_particle_density", mean_particle_density_}};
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
    info.checkpoint_state["level_steps_" + std::to_string(l)] = double(level_steps_[static_cast<std::size_t>(l)]);
  std::vector<io::OutputVariable> vars = output_variables();
  // The gravity fields too: they depend on the W-cycle's history (refined levels), not only on
  // the state, so a restart reads them back rather than recomputing them.
  if (gravity_)
    for (int f = 0; f < gravity_->num_fields(); ++f)
      vars.push_back({"gravity_" + gravity_->fields()[static_cast<std::size_t>(f)].name, {},
                      [this, f](const Level& level, int p, double* out) {
                        const FieldSet& w = gravity_->level(level.index()).data(p);
                        Index at = 0;
                        for_each_cell(w.interior(), [&](Index i, Index j, Index k) { out[at++] = w(f, i, j, k); });
                      }});
  for (int f = 0; f < hierarchy_->num_fields(); ++f)
    vars.push_back({"conserved_" + hierarchy_->fields()[static_cast<std::size_t>(f)].name, [f](const FieldSet& u, double* out) {
                      Index at = 0;
                      for_each_cell(u.interior(), [&](Index i, Index j, Index k) { out[at++] = u(f, i, j, k); });
                    }});
  io::write_snapshot(path, info, levels(), vars, comm_, particles_.get());
  io::prune_checkpoints(output_dir_, static_cast<int>(params_.get_int("output.keep_checkpoints")), comm_);
  last_checkpoint_ = path;
  last_checkpoint_wall_ = wall_seconds();
  log::info("wrote " + path);
}

void Simulation::restart(const std::string& checkpoint) {
  ScopedTimer t(timers_, "restart");
  const io::SnapshotData data = io::read_snapshot(checkpoint);
  auto fail = [&](const std::string& why) { throw InputError(checkpoint + ": " + why); };
  if (data.info.checkpoint_state.empty()) fail("a snapshot, not a checkpoint (no /checkpoint group)");
  if (data.info.problem != params_.get_string("problem.name"))
    fail("written by problem " + data.info.problem + ", not " + params_.get_string("problem.name"));
  if (!(data.info.geometry.root_dims == geometry_.root_dims) || data.info.geometry.lo != geometry_.lo ||
      data.info.geometry.hi != geometry_.hi)
    fail("its domain or root grid differs from the parameter file's");
  if (data.levels.empty() || static_cast<int>(data.levels.size()) > max_level_ + 1)
    fail("has " + std::to_string(data.levels.size()) + " levels; this run allows " + std::to_string(max_level_ + 1) +
         " (amr.max_level)");
  if (data.levels.size() > 1 && data.info.refinement_ratio != params_.get_int("amr.refinement_ratio"))
    fail("its refinement ratio differs from the parameter file's");
  // The physics must be the checkpoint's: a comoving state continued as a static one (or the
  // reverse), another background, γ, or physics switched off would run on silently wrong.
  const io::SnapshotInfo mine = snapshot_info();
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
  if (has_gravity != (gravity_ != nullptr))
    fail(std::string("written by a run with gravity ") + on_off(has_gravity) + "; the parameter file has gravity.enabled = " +
         (gravity_ ? "true" : "false"));
  if (data.has_particles != (particles_ != nullptr))
    fail(std::string("written by a run with particles ") + on_off(data.has_particles) +
         "; the parameter file has particles.enabled = " + (particles_ ? "true" : "false"));
  // The evolved fields (dual energy, passive scalars) must be this run's, no more and no fewer.
  for (const auto& [name, values] : data.levels[0].fields) {
    if (name.rfind("conserved_", 0) != 0) continue;
    const std::string field = name.substr(10);
    bool known = false;
    for (const FieldInfo& f : hierarchy_->fields()) known = known || f.name == field;
    if (!known) fail("evolves the field " + field + ", which this run does not (hydro.dual_energy or the problem's scalars differ)");
  }
  // The finer levels exactly as they were (same boxes, so the run continues bit for bit).
  hierarchy_->truncate(1);
  for (std::size_t l = 1; l < data.levels.size(); ++l) {
    try {
      hierarchy_->set_level(static_cast<int>(l), hierarchy_->make_level(static_cast<int>(l), data.levels[l].boxes));
    } catch (const std::invalid_argument& e) {
      fail("level " + std::to_string(l) + ": " + e.what());
    }
  }
  for (std::size_t l = 0; l < data.levels.size(); ++l) {
    const io::SnapshotLevel& level = data.levels[l];
    Level& target = hierarchy_->level(static_cast<int>(l));
    for (int f = 0; f < hierarchy_->num_fields(); ++f) {
      const std::string name = "conserved_" + hierarchy_->fields()[static_cast<std::size_t>(f)].name;
      auto it = level.fields.find(name);
      if (it == level.fields.end()) fail("has no dataset " + name + " (a run with other fields?)");
      const std::vector<double>& values = it->second;
      // The checkpoint's patches may be cut differently from this run's: copy by cell index.
      for (int p : target.local_patches()) io::copy_dataset(level, values, target.box(p), target.data(p), f);
    }
  }
  const auto& st = data.info.checkpoint_state;
  // Every value is checked before it is used: a damaged or hand-made checkpoint (its checksum
  // header sealed again) stops with the key named, never reaching an undefined conversion.
  auto get = [&](const char* key) {
    auto it = st.find(key);
    if (it == st.end()) fail(std::string("checkpoint state lacks ") + key);
    if (!std::isfinite(it->second)) fail(log::format("checkpoint state ", key, " = ", it->second, " is not finite"));
    return it->second;
  };
  // Counters: whole numbers from 0 to `most` (2^53 for 64-bit ones: every such double is exact).
  auto count = [&](const char* key, double most) {
    const double v = get(key);
    if (v < 0.0 || v > most || v != std::floor(v))
      fail(log::format(std::setprecision(17), "checkpoint state ", key, " = ", v, " is not a whole number from 0 to ",
                       most));
    return v;
  };
  constexpr double kMaxInt = std::numeric_limits<int>::max(), kMaxCount = 0x1p53;
  time_ = get("time");
  cycle_ = static_cast<long long>(count("cycle", kMaxCount));
  output_count_ = static_cast<int>(count("output_count", kMaxInt));
  checkpoint_count_ = static_cast<int>(count("checkpoint_count", kMaxInt));
  next_output_time_ = static_cast<std::size_t>(count("next_output_time", kMaxCount));
  floor_cells_ = static_cast<long long>(count("floor_cells", kMaxCount));
  scratch_.fallback_faces = comm_.root() ? static_cast<long long>(count("fallback_faces", kMaxCount)) : 0;
  cell_updates_ = get("cell_updates");  // a sum of cell counts, used only for the rate printed
  regrids_ = static_cast<long long>(count("regrids", kMaxCount));
  mean_density_ = get("mean_density");
  mean_particle_density_ = get("mean_particle_density");
  // The outflow counters (absent from checkpoints of older versions: 0), held by the root rank.
  auto counter = [&](const std::string& key) {
    auto it = st.find(key);
    return it == st.end() || !comm_.root() ? 0.0 : it->second;
  };
  outflow_ = Outflow{};
  outflow_.mass = counter("outflow_mass");
  outflow_.energy = counter("outflow_energy");
  outflow_.potential = counter("outflow_potential");
  for (int d = 0; d < 3; ++d) outflow_.momentum[d] = counter("outflow_momentum_" + std::to_string(d));
  const auto restore_guard = [&](const std::string& name, GuardChange& c) {
    c = GuardChange{};
    c.mass.add(counter("guard_" + name + "_mass"));
    c.energy.add(counter("guard_" + name + "_energy"));
    for (int d = 0; d < 3; ++d) c.momentum[d].add(counter("guard_" + name + "_momentum_" + std::to_string(d)));
  };
  restore_guard("floors", floor_change_);
  restore_guard("reflux_reverts", reflux_revert_change_);
  reflux_reverts_ = static_cast<long long>(counter("reflux_reverts"));
  scratch_.internal_energy_fixes = static_cast<long long>(counter("internal_energy_fixes"));
  reflux_moves_ = static_cast<long long>(counter("reflux_moves"));
  const std::size_t n = static_cast<std::size_t>(num_levels());
  level_time_.assign(n, time_);
  step_start_.assign(n, time_);
  step_end_.assign(n, time_);
  level_steps_.assign(n, 0);
  for (std::size_t l = 0; l < n; ++l)
    level_steps_[l] = static_cast<long long>(count(("level_steps_" + std::to_string(l)).c_str(), kMaxCount));
  rebuild_registers(1);
  if (gravity_) restore_gravity(data, checkpoint);
  start_time_ = time_;
  log::info(log::format("restarted from ", checkpoint, " at t = ", time_, ", cycle ", cycle_));
}

bool Simulation::touches_open_face(int l, int p) const {
  const Level& level = hierarchy_->level(l);
  const Box& box = level.box(p);
  for (int d = 0; d < 3; ++d) {
    if (!geometry_.active(d) || geometry_.periodic(d)) continue;
    if (box.lo[d] == level.domain().lo[d] || box.hi[d] == level.domain().hi[d]) return true;
  }
  return false;
}

void Simulation::count_outflow(int l, int p, int dir, const Box& faces, const std::vector<double>& flux, double dt_flux) {
  if (geometry_.periodic(dir)) return;
  const Level& level = hierarchy_->level(l);
  const Box& box = level.box(p);
  const ArrayLayout fl(faces, {0, 0, 0});
  const Index stride = faces.cells();
  double area = dt_flux;
  for (int d = 0; d < 3; ++d)
    if (d != dir && geometry_.active(d)) area *= level.dx(d);
  const FieldSet* phi = gravity_ ? &gravity_->level(l).data(p) : nullptr;
  for (int side = 0; side < 2; ++side) {
    const Index edge = side == 0 ? level.domain().lo[dir] : level.domain().hi[dir];
    if ((side == 0 ? box.lo[dir] : box.hi[dir]) != edge) continue;
    Box cells = box;  // the boundary layer of cells; the face is on its outer side
    cells.lo[dir] = cells.hi[dir] = edge;
    // The finer level's boxes over this layer (the finer level counts those faces itself).
    std::vector<Box> covers;
    if (l + 1 < num_levels())
      for (const Box& b : hierarchy_->level(l + 1).boxes()) {
        const Box c = b.coarsened(hierarchy_->refinement_ratio());
        if (c.intersects(cells)) covers.push_back(c);
      }
    const double sign = side == 0 ? -1.0 : 1.0;
    const Index to_face = side == 0 ? 0 : 1;
    for_each_cell(cells, [&](Index i, Index j, Index k) {
      for (const Box& b : covers)
        if (b.contains(IntVect{i, j, k})) return;
      IntVect f{i, j, k};
      f[dir] += to_face;
      const Index n = fl.index(f[0], f[1], f[2]);
      const double w = sign * area;
      const double dm = w * flux[static_cast<std::size_t>(hydro::kDensity * stride + n)];
      outflow_.mass += dm;
      for (int d = 0; d < 3; ++d) outflow_.momentum[d] += w * flux[static_cast<std::size_t>(hydro::momentum(d) * stride + n)];
      outflow_.energy += w * flux[static_cast<std::size_t>(hydro::kEnergy * stride + n)];
      if (phi) outflow_.potential += dm * (*phi)(kPotential, i, j, k);
    });
  }
}

Outflow Simulation::outflow() const {
  std::vector<double> v{outflow_.mass, outflow_.momentum[0], outflow_.momentum[1], outflow_.momentum[2], outflow_.energy,
                        outflow_.potential};
  comm_.sum(v);
  Outflow o;
  o.mass = v[0];
  for (std::size_t d = 0; d < 3; ++d) o.momentum[d] = v[1 + d];
  o.energy = v[4];
  o.potential = v[5];
  return o;
}

std::vector<GuardReport> Simulation::guards() const {
  std::vector<GuardReport> out;
  const auto changed = [&](const char* name, const char* unit, long long count, const GuardChange& c) {
    GuardReport g{name, unit, false, count};
    std::vector<double> v{c.mass.value(), c.momentum[0].value(), c.momentum[1].value(), c.momentum[2].value(),
                          c.energy.value()};
    comm_.sum(v);
    g.mass = v[0];
    for (std::size_t d = 0; d < 3; ++d) g.momentum[d] = v[1 + d];
    g.energy = v[4];
    out.push_back(g);
  };
  const auto conservative = [&](const char* name, const char* unit, long long count) {
    out.push_back(GuardReport{name, unit, true, count});
  };
  changed("floors", "cell updates", floor_cells_, floor_change_);
  changed("reflux_reverts", "coarse face corrections", comm_.sum(static_cast<std::int64_t>(reflux_reverts_)),
          reflux_revert_change_);
  conservative("reflux_moves", "coarse cells", comm_.sum(static_cast<std::int64_t>(reflux_moves_)));
  conservative("flux_correction", "faces", comm_.sum(static_cast<std::int64_t>(scratch_.fallback_faces)));
  conservative("prolong_fallbacks", "fine cells", comm_.sum(static_cast<std::int64_t>(prolong_fallbacks_)));
  conservative("internal_energy_fixes", "cell updates",
               comm_.sum(static_cast<std::int64_t>(scratch_.internal_energy_fixes)));
  return out;
}

Totals Simulation::totals() const {
  // Per patch, the sum over its cells not covered by the next finer level, in cell order; gathered
  // per patch and summed in level and patch order (the same on any number of ranks).
  const int nf = hierarchy_->num_fields();
  if (nf == 0) return Totals{};  // particles only: no gas
  std::vector<CompensatedSum> total(static_cast<std::size_t>(nf));
  for (int l = 0; l < num_levels(); ++l) {
    const Level& level = hierarchy_->level(l);
    const int np = level.num_patches();
    std::vector<std::vector<double>> per(static_cast<std::size_t>(nf), std::vector<double>(static_cast<std::size_t>(np), 0.0));
    const double volume = level.dx(0) * level.dx(1) * level.dx(2);
    for (int p : level.local_patches()) {
      const FieldSet& u = level.data(p);
      const std::vector<std::uint8_t> skip = covered_cells(l, p);
      for (int f = 0; f < nf; ++f) {
        CompensatedSum s;
        const double* v = u.field(f);
        for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
          const Index n = u.layout().index(i, j, k);
          if (!skip[static_cast<std::size_t>(n)]) s.add(v[n]);
        });
        per[static_cast<std::size_t>(f)][static_cast<std::size_t>(p)] = s.value() * volume;
      }
    }
    for (int f = 0; f < nf; ++f) {
      comm_.gather_per_patch(per[static_cast<std::size_t>(f)], level.owner());
      for (double v : per[static_cast<std::size_t>(f)]) total[static_cast<std::size_t>(f)].add(v);
    }
  }
  Totals t;
  for (int f = 0; f < nf; ++f) t.fields.push_back(total[static_cast<std::size_t>(f)].value());
  t.mass = t.fields[0];
  for (int d = 0; d < 3; ++d) t.momentum[d] = t.fields[static_cast<std::size_t>(1 + d)];
  t.energy = t.fields[4];
  return t;
}

std::vector<std::uint8_t> Simulation::covered_cells(int l, int p) const {
  const Level& level = hierarchy_->level(l);
  const FieldSet& u = level.data(p);
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(u.field_size()), 0);
  if (l + 1 >= num_levels()) return mask;
  for (const Box& fine : hierarchy_->level(l + 1).boxes()) {
    const Box b = fine.coarsened(hierarchy_->refinement_ratio());
    if (!b.intersects(level.box(p))) continue;
    for_each_cell(intersect(b, level.box(p)),
                  [&](Index i, Index j, Index k) { mask[static_cast<std::size_t>(u.layout().index(i, j, k))] = 1; });
  }
  return mask;
}

void Simulation::tally_internal_energy(int l, const FieldSet& u, const std::vector<std::uint8_t>& covered,
                                       const std::vector<double>& before, int dir, const Box* faces, const double* flux,
                                       double dt_dx) {
  const Level& level = hierarchy_->level(l);
  const int ie = hydro_config_.fields.internal_energy();
  const double* e = u.field(ie);
  // The flux of ρe on the faces (FieldSet order, x fastest: HydroSolver's capture layout).
  const double* f = flux ? flux + static_cast<Index>(ie) * faces->cells() : nullptr;
  const ArrayLayout fl = faces ? ArrayLayout(*faces, {0, 0, 0}) : ArrayLayout(u.interior(), {0, 0, 0});
  const Index up = faces ? fl.stride[dir] : 0;
  CompensatedSum sum;
  for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
    const Index n = u.layout().index(i, j, k);
    if (covered[static_cast<std::size_t>(n)]) return;
    double change = e[n] - before[static_cast<std::size_t>(n)];
    if (f) {
      const Index m = fl.index(i, j, k);
      change += dt_dx * (f[m + up] - f[m]);
    }
    sum.add(change);
  });
  internal_energy_sources_.add(sum.value() * level.dx(0) * level.dx(1) * level.dx(2));
}

double Simulation::internal_energy_sources() const { return comm_.sum(internal_energy_sources_.value()); }

std::vector<const Level*> Simulation::levels() const {
  std::vector<const Level*> v;
  for (int l = 0; l < num_levels(); ++l) v.push_back(&hierarchy_->level(l));
  return v;
}

void Simulation::run() {
  const Totals start = totals();
  if (next_output_time_ < output_times_.size() && output_times_[next_output_time_] <= time_) {
    while (next_output_time_ < output_times_.size() && output_times_[next_output_time_] <= time_) ++next_output_time_;
    write_output();
  }
  last_checkpoint_wall_ = wall_seconds();
  double slowest_cycle = 0.0;
  while (time_ < stop_time_ && cycle_ < max_cycles_) {
    // The time step of each cycle checks the state the previous one left (see signal_rate).
    const double cycle_start = wall_seconds();
    step();
    slowest_cycle = std::max(slowest_cycle, wall_seconds() - cycle_start);
    // A signal, or a wall-time limit too close for two more cycles and a checkpoint: stop cleanly.
    const bool out_of_time = walltime_ > 0 && wall_seconds() - start_wall_ + 3.0 * slowest_cycle + 5.0 > walltime_;
    if (comm_.any(g_stop_signal != 0 || out_of_time)) {
      if (time_ < stop_time_ && cycle_ < max_cycles_) {
        check_state();
        write_checkpoint();
        log::warning(log::format("stopped at cycle ", cycle_, " (", out_of_time ? "wall-time limit" : "signal",
                                 "); continue with: strata run ", params_.source(), " --restart ", last_checkpoint_));
        stopped_early_ = true;
        log::info(timing_table());
        return;
      }
    }
    const bool checkpoint_due =
        (checkpoint_interval_ > 0 && cycle_ % checkpoint_interval_ == 0) ||
        (checkpoint_seconds_ > 0 && comm_.any(wall_seconds() - last_checkpoint_wall_ >= checkpoint_seconds_));
    if (checkpoint_due && time_ < stop_time_ && cycle_ < max_cycles_) {
      check_state();
      write_checkpoint();
    }
    bool write = false;
    while (next_output_time_ < output_times_.size() && output_times_[next_output_time_] <= time_) {
      ++next_output_time_;
      write = true;
    }
    if (output_interval_ > 0 && cycle_ % output_interval_ == 0) write = true;
    if (write && !(time_ >= stop_time_ || cycle_ >= max_cycles_)) {
      check_state();
      write_output();
    }
  }
  if (hydro_) {
    ScopedTimer t(timers_, "state_check");
    check_state();
  }
  write_output();
  const Totals end = totals();
  auto rel = [](double a, double b) { return std::fabs(b - a) / std::max(std::fabs(a), 1e-300); };
  char buf[300];
  std::snprintf(buf, sizeof buf, "conservation: mass %.3e, energy %.3e (relative change over the run)",
                rel(start.mass, end.mass), rel(start.energy, end.energy));
  if (hydro_) log::info(buf);
  if (internal_energy_budget_) {
    const int ie = hydro_config_.fields.internal_energy();
    const double change = end.fields[static_cast<std::size_t>(ie)] - start.fields[static_cast<std::size_t>(ie)];
    const double sources = internal_energy_sources();
    std::snprintf(buf, sizeof buf, "internal energy budget: ρe changed by %.6e, sources (no flux) %.6e, unexplained %.3e "
                  "of the total", change, sources, std::fabs(change - sources) / std::max(std::fabs(start.fields[static_cast<std::size_t>(ie)]), 1e-300));
    log::info(buf);
  }
  if (mg_solves_ > 0) {
    char mg[200];
    std::snprintf(mg, sizeof mg, "multigrid: %lld level solves, %.1f iterations on average, largest final relative "
                  "residual %.2e", mg_solves_, double(mg_iterations_) / double(mg_solves_), mg_worst_residual_);
    log::info(mg);
  }
  // Every guard that acted, with what it changed of the conserved quantities (never silent).
  for (const GuardReport& g : guards()) {
    if (g.count == 0) continue;
    if (g.conservative) {
      const char* what =
          g.name == "flux_correction"
              ? "first-order flux correction replaced %lld face fluxes (HLL or closed, the same on both sides of each "
                "face: conservative)"
          : g.name == "reflux_moves"
              ? "refluxing would have left %lld coarse cells non-positive: each took the largest admissible part of "
                "its correction and the fine cells behind its faces the rest (conservative)"
          : g.name == "internal_energy_fixes"
              ? "the advected internal energy density would have been non-positive in %lld cell updates; they kept "
                "their specific internal energy (ρe is not conserved; mass, momentum and energy are untouched)"
              : "interpolation from the parent fell back to the coarse value in %lld fine cells (the linear profile "
                "would have left them with non-positive internal energy; conservative)";
      std::snprintf(buf, sizeof buf, what, g.count);
    } else {
      const double m0 = std::max(std::fabs(start.mass), 1e-300), e0 = std::max(std::fabs(start.energy), 1e-300);
      std::snprintf(buf, sizeof buf, "%s %lld %s and changed mass by %+.3e, momentum by (%+.3e, %+.3e, %+.3e), "
                    "energy by %+.3e (mass and momentum relative to the start mass, energy to the start energy)",
                    g.name == "floors" ? "floors acted on" : "refluxing dropped what neither side could take of",
                    g.count, g.unit.c_str(), g.mass / m0,
                    g.momentum[0] / m0, g.momentum[1] / m0, g.momentum[2] / m0, g.energy / e0);
    }
    log::warning(buf);
  }
  const long long skipped = comm_.sum(static_cast<std::int64_t>(reflux_skips_));
  if (skipped > 0)
    log::warning(log::format("refluxing left the internal energy density of ", skipped,
                             " coarse cell updates unchanged (the correction would have made it non-positive)"));
  log::info(timing_table());
  log::info(memory_table());
}

std::string Simulation::memory_table() const {
  // Per kind: the most bytes held at once on the busiest rank, and every claim summed over ranks.
  std::string s = "memory kind                   peak MB    allocated MB\n";
  std::string never;
  for (const std::string& kind : memory_kinds()) {
    const double peak = comm_.max(static_cast<double>(memory_.peak(kind)));
    const double allocated = comm_.sum(static_cast<double>(memory_.allocated(kind)));
    if (allocated == 0.0) {
      never += (never.empty() ? "" : ", ") + kind;
      continue;
    }
    char buf[160];
    std::snprintf(buf, sizeof buf, "%-26s %10.3f %15.3f\n", kind.c_str(), peak / 1e6, allocated / 1e6);
    s += buf;
  }
  for (const auto& [kind, k] : memory_.kinds())
    if (std::find(memory_kinds().begin(), memory_kinds().end(), kind) == memory_kinds().end())
      log::warning("memory kind " + kind + " is not in memory_kinds()");
  Index cells = 0;
  for (int l = 0; l < num_levels(); ++l) cells += hierarchy_->level(l).cells();
  const double peak_sum = comm_.sum(static_cast<double>(memory_.peak()));
  char buf[300];
  std::snprintf(buf, sizeof buf, "peak of all kinds together %.3f MB on the busiest rank; %.1f bytes per cell (the ranks' "
                "peaks over the %lld cells of the final hierarchy)",
                comm_.max(static_cast<double>(memory_.peak())) / 1e6, peak_sum / double(std::max<Index>(cells, 1)),
                (long long)cells);
  s += buf;
  if (!never.empty()) s += "\nnever allocated: " + never;
  return s;
}

std::string Simulation::timing_table() const {
  // Per operator: the largest time over the ranks (what the run waited for) and the mean.
  const double total = wall_seconds() - start_wall_;
  std::string names;
  for (const auto& [name, e] : timers_.entries()) names += name + "\n";
  names = comm_.broadcast(names);
  std::string s = "operator              max s     mean s      share      calls\n";
  std::size_t at = 0;
  while (at < names.size()) {
    const std::size_t end = names.find('\n', at);
    const std::string name = names.substr(at, end - at);
    at = end + 1;
    const double mine = timers_.seconds(name);
    const double worst = comm_.max(mine), mean = comm_.sum(mine) / comm_.size();
    const long long calls = static_cast<long long>(comm_.max(static_cast<std::int64_t>(timers_.calls(name))));
    char buf[160];
    std::snprintf(buf, sizeof buf, "%-20s %9.3f %9.3f %9.1f%% %10lld\n", name.c_str(), worst, mean,
                  100.0 * worst / total, calls);
    s += buf;
  }
  // The evolution rate leaves out set-up and output, which do not scale with the cycle count.
  const double evolve = total - timers_.seconds("initialise") - timers_.seconds("output");
  char buf[300];
  std::snprintf(buf, sizeof buf,
                "total wall time %.3f s, %lld cycles, %.4g cell updates/s (%d ranks); evolution %.4g cell updates/s, "
                "%.4g per rank",
                total, cycle_, cell_updates_ / std::max(total, 1e-9), comm_.size(), cell_updates_ / std::max(evolve, 1e-9),
                cell_updates_ / std::max(evolve, 1e-9) / comm_.size());
  s += buf;
  return s;
}

}  // namespace strata
