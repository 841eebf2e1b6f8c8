// The level stepper: the root step and the W-cycle of DESIGN.md §3 (a level's split step, then its
// finer levels' sub-steps to the same time, restriction, refluxing and the regrid when due), the
// time-step limits, the gas sweeps of a level, expansion and floors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "strata/core/error.hpp"
#include "strata/core/log.hpp"
#include "strata/driver/simulation.hpp"

namespace strata {

using namespace hydro;

namespace {
std::string format_seconds(double s) {
  char buf[64];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.1fs", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1fmin", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1fh", s / 3600);
  return buf;
}
}  // namespace

// ---- LevelClock ----------------------------------------------------------------------------------

void LevelClock::reset(std::size_t levels, double t) {
  time_.assign(levels, t);
  step_start_.assign(levels, t);
  step_end_.assign(levels, t);
  steps_.assign(levels, 0);
}

void LevelClock::add_level(double t) {
  time_.push_back(t);
  step_start_.push_back(t);
  step_end_.push_back(t);
  steps_.push_back(0);
}

void LevelClock::fit(std::size_t levels) {
  while (time_.size() < levels) add_level(time_.back());
  time_.resize(levels);
  step_start_.resize(levels);
  step_end_.resize(levels);
  steps_.resize(levels);
}

double LevelClock::fraction(int l) const {
  if (l == 0) return 1.0;
  const std::size_t p = static_cast<std::size_t>(l - 1);
  const double span = step_end_[p] - step_start_[p];
  if (!(span > 0.0)) return 1.0;
  return std::clamp((time_[static_cast<std::size_t>(l)] - step_start_[p]) / span, 0.0, 1.0);
}

double LevelClock::parent_fraction(int l, double t) const {
  if (l == 0) return 1.0;
  const std::size_t p = static_cast<std::size_t>(l - 1);
  return std::clamp((t - step_start_[p]) / (step_end_[p] - step_start_[p]), 0.0, 1.0);
}

void LevelClock::stepped(int l, double t_new) {
  const std::size_t ul = static_cast<std::size_t>(l);
  ++steps_[ul];
  step_start_[ul] = time_[ul];
  step_end_[ul] = t_new;
}

void LevelClock::synchronised(int l, double t_new) {
  const std::size_t ul = static_cast<std::size_t>(l);
  time_[ul] = t_new;
  step_start_[ul] = t_new;
}

// ---- The gas sweeps of a level ---------------------------------------------------------------------

int sweep_order(const Geometry& geometry, long long step, std::array<int, 3>& order) {
  order = {};
  int n = 0;
  for (int d = 0; d < 3; ++d)
    if (geometry.active(d)) order[static_cast<std::size_t>(n++)] = d;
  if (step % 2 == 1) std::reverse(order.begin(), order.begin() + n);
  return n;
}

void sweep_level(const HydroSolver& solver, bool dual_energy, Level& level, const std::array<int, 3>& order, int ndirs,
                 double dt_flux, SweepScratch& scratch, const std::function<PatchSweepHooks(int p)>& hooks, Timers& timers) {
  const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
  std::array<double, 3> sweep_seconds{0.0, 0.0, 0.0};
  double dual_seconds = 0.0;  // the dual-energy passes (begin_step, end_step), with dual energy
  for (int p : level.local_patches()) {
    FieldSet& u = level.data(p);
    const PatchSweepHooks h = hooks(p);
    double start = wall_seconds();
    solver.begin_step(u, order, ndirs, scratch);
    dual_seconds += wall_seconds() - start;
    for (int s = 0; s < ndirs; ++s) {
      if (h.before_piece) h.before_piece();
      start = wall_seconds();
      solver.sweep(u, order, s, dt_flux, dx, scratch, h.fluxes);
      sweep_seconds[static_cast<std::size_t>(order[static_cast<std::size_t>(s)])] += wall_seconds() - start;
    }
    if (h.before_piece) h.before_piece();
    start = wall_seconds();
    solver.end_step(u, scratch);
    dual_seconds += wall_seconds() - start;
    if (h.after) h.after();
  }
  if (dual_energy) timers.add("dual_energy", dual_seconds);
  static const char* sweep_timer[3] = {"hydro_sweep_x", "hydro_sweep_y", "hydro_sweep_z"};
  for (int s = 0; s < ndirs; ++s) {
    const int d = order[static_cast<std::size_t>(s)];
    timers.add(sweep_timer[d], sweep_seconds[static_cast<std::size_t>(d)]);
  }
}

std::size_t sweep_scratch_bytes(SweepScratch& scratch) {
  std::size_t bytes = (scratch.pencil_energy.capacity() + scratch.neighbour_energy.capacity() + scratch.captured.capacity()) *
                          sizeof(double) +
                      scratch.face_ok.capacity();
  for (PencilBuffer* b : {&scratch.cells, &scratch.left, &scratch.right, &scratch.flux})
    bytes += static_cast<std::size_t>(b->view().num_vars) * static_cast<std::size_t>(b->length()) * sizeof(double);
  return bytes;
}

// ---- The Simulation's steps ------------------------------------------------------------------------
// These stay Simulation members: they compose the operators the Simulation owns (the flux
// registers that reflux() shares, the gravity and particle members of gravity.cpp, the outflow and
// ρe counters that reflux() also writes), which a separate class could reach only through an
// interface as wide as the Simulation.

double Simulation::level_rate(int l) {
  const Level& level = hierarchy_->level(l);
  const std::array<bool, 3> active{geometry_.active(0), geometry_.active(1), geometry_.active(2)};
  const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
  double rate = 0.0;
  for (int p : level.local_patches()) rate = std::max(rate, hydro_->signal_rate(level.data(p), active, dx));
  rate = comm_.max(rate);
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    check_state();
    throw RuntimeFailure(log::format("time step: no finite signal speed on level ", l, " at t = ", clock_.time(l)));
  }
  return rate;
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
  const std::optional<double> next = outputs_.upcoming_time(time_);
  if (next && time_ + dt > *next) dt = *next - time_;
  return dt;
}

void Simulation::step() {
  const double dt = compute_dt();
  double t_new = time_ + dt;
  // Land exactly on requested output times despite rounding in the sum.
  const std::optional<double> next = outputs_.upcoming_time(time_);
  if (next && std::fabs(t_new - *next) <= 1e-14 * std::max(1.0, std::fabs(t_new))) t_new = *next;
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
      for (int l = 0; l < num_levels(); ++l) {
        line += ' ';  // (appended apart: " " + std::to_string(...) trips GCC 12's -Wrestrict here)
        line += std::to_string(hierarchy_->level(l).cells());
      }
    }
    log::info(line);
  }
}

InflowFill Simulation::inflow_of(int l) {
  if (!problem_->has_inflow() || l < 0) return {};
  const Level* level = &hierarchy_->level(l);
  return [this, level](FieldSet& u, int dim, int side, const Box& region) {
    fill_inflow(*level, clock_.time(level->index()), u, dim, side, region);
  };
}

InflowFill Simulation::parent_inflow(int k, double t) {
  if (!problem_->has_inflow()) return {};
  const Level* parent = &hierarchy_->level(k);
  return [this, parent, t](FieldSet& u, int dim, int side, const Box& region) { fill_inflow(*parent, t, u, dim, side, region); };
}

void Simulation::fill_level_ghosts(int l, Index width) {
  ScopedTimer t(timers_, "ghost_fill");
  if (l == 0) {
    hierarchy_->fill_ghosts(0, 1.0, width, inflow_of(0));
    return;
  }
  // The parent's boundary rule is evaluated at this level's time.
  hierarchy_->fill_ghosts(l, clock_.fraction(l), width, inflow_of(l), parent_inflow(l - 1, clock_.time(l)));
}

void Simulation::sweep_gas(int l, double dt_flux) {
  ScopedTimer t(timers_, "hydro_sweeps");
  const std::size_t ul = static_cast<std::size_t>(l);
  Level& level = hierarchy_->level(l);
  const bool has_child = l + 1 < num_levels();
  std::array<int, 3> order{};
  const int n = sweep_order(geometry_, clock_.steps(l), order);
  const std::array<double, 3> dx{level.dx(0), level.dx(1), level.dx(2)};
  FluxRegister* as_fine = l > 0 ? registers_[ul].get() : nullptr;
  FluxRegister* as_coarse = has_child ? registers_[ul + 1].get() : nullptr;
  if (flux_energy_) step_mass_flux_.assign(level.local_patches().size(), {});
  // The budget of ρe: its values before each piece of the step, and the cells that count.
  std::vector<double> ie_before;
  std::vector<std::uint8_t> covered;
  sweep_level(*hydro_, hydro_config_.fields.dual_energy, level, order, n, dt_flux, scratch_, [&](int p) {
    const bool fine_faces = as_fine && as_fine->has_fine_faces(p);
    const bool coarse_faces = as_coarse && as_coarse->has_coarse_faces(p);
    const bool open_faces = touches_open_face(l, p);
    // The fluxes through coarse-fine faces go to the flux registers (refluxing); those through
    // the domain's open faces are counted (outflow()).
    PatchSweepHooks h;
    if (fine_faces || coarse_faces || open_faces || flux_energy_ || internal_energy_budget_) {
      FieldSet* u = &level.data(p);
      h.fluxes = [&, u, p, fine_faces, coarse_faces, open_faces](int dir, const Box& faces, const std::vector<double>& flux) {
        if (fine_faces) as_fine->add_fine(p, dir, faces, flux.data(), dt_flux);
        if (coarse_faces) as_coarse->add_coarse(p, dir, faces, flux.data(), dt_flux);
        if (open_faces) count_outflow(l, p, dir, faces, flux, dt_flux);
        if (flux_energy_) keep_mass_flux(l, p, dir, faces, flux, dt_flux);
        if (internal_energy_budget_)
          tally_internal_energy(l, *u, covered, ie_before, dir, &faces, flux.data(), dt_flux / dx[static_cast<std::size_t>(dir)]);
      };
    }
    if (internal_energy_budget_) {
      FieldSet* u = &level.data(p);
      covered = covered_cells(l, p);
      h.before_piece = [&, u] {
        const double* e = u->field(hydro_config_.fields.internal_energy());
        ie_before.assign(e, e + u->field_size());
      };
      h.after = [&, u] { tally_internal_energy(l, *u, covered, ie_before); };  // the resets from E
    }
    return h;
  }, timers_);
  memory_.set("hydro.sweep_scratch", sweep_scratch_bytes(scratch_));
}

void Simulation::apply_level_floors(int l) {
  ScopedTimer t(timers_, "floors");
  Level& level = hierarchy_->level(l);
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

void Simulation::level_step(int l, double dt, double t_new) {
  memory_.set_moment("a level step", cycle_ + 1, l);  // the ledger's peak says which piece of the run it came in
  Level& level = hierarchy_->level(l);
  const std::size_t ul = static_cast<std::size_t>(l);
  const bool has_child = l + 1 < num_levels();
  // Split step (Strang): expansion ½Δt, gravity kick ½Δt, sweeps Δt, kick ½Δt, expansion ½Δt; each
  // piece takes a and H at its own middle (step_background).
  StepBackground bg;
  if (cosmology_) {
    ScopedTimer t(timers_, "expansion_background");
    bg = step_background(clock_.time(l), dt);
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
  if (hydro_) sweep_gas(l, cosmology_ ? dt / bg.a_mid : dt);  // the fluxes' 1/a
  if (hydro_ && (hydro_config_.density_floor > 0.0 || hydro_config_.pressure_floor > 0.0)) apply_level_floors(l);
  if (gravity_) {  // drift, g^{n+1}, closing half-kick
    if (particles_) drift_particles(l, dt, t_new, bg.a_mid);
    if (has_child) gravity_->save_old_state(l);  // φ at t^n for the finer levels' boundary values
    if (flux_energy_) save_old_potential(l);
    update_gravity(l, clock_.parent_fraction(l, t_new), scale_factor(t_new), t_new);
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
  if (has_child && hydro_) {
    // The finer levels' coarse-fine fills read this level's ghost cells where its interior does not
    // reach (Hierarchy::fill_ghosts); at a time fraction > 0 they must hold the state at t_new, not
    // the start-of-step fill, which the sweeps have since advanced in part (their transverse rows).
    // They read ceil(ghosts / ratio) + 1 cells beyond a finer box, nest_buffer of them interior:
    // only the ghost cells within the rest are filled again (the next step fills them all).
    ScopedTimer t(timers_, "ghost_refill");
    const Index r = std::max({hierarchy_->refinement_ratio()[0], hierarchy_->refinement_ratio()[1],
                              hierarchy_->refinement_ratio()[2]});
    const Index g = hierarchy_->ghost_width();
    const Index reach = std::max<Index>(1, (g + r - 1) / r + 1 - regridder_.nest_buffer());
    // Whole cells of the parent, so that the interpolation's positivity fix sees the same fine
    // cells of each as in the full fill (Simulation::keep_positive), and the same values result.
    const Index depth = std::min(g, (reach + r - 1) / r * r);
    hierarchy_->fill_ghosts(l, l == 0 ? 1.0 : clock_.parent_fraction(l, t_new), depth, parent_inflow(l, t_new),
                            l == 0 ? InflowFill{} : parent_inflow(l - 1, t_new));
  }
  cell_updates_ += double(level.cells());
  clock_.stepped(l, t_new);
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
    // Level l+1 has caught up: nothing reads level l's state at t^n until its next step saves it
    // again (the regrid below fills the new levels at time fraction 1).
    hierarchy_->release_old_state(l);
    if (gravity_) gravity_->release_old_state(l);
  }
  clock_.synchronised(l, t_new);  // with the finer levels again
  // Regrid the finer levels when due, unless this was the last sub-step of a parent step after
  // which the parent rebuilds them anyway (one rebuild instead of two at the same time).
  const bool parent_rebuilds = l > 0 && clock_.ends_parent_step(l, t_new) && regridder_.due(clock_.steps(l - 1));
  if (l < regridder_.max_level() && regridder_.due(clock_.steps(l)) && !parent_rebuilds) {
    memory_.set_moment("a regrid of the finer levels", cycle_ + 1, l);
    regrid(l);
  }
  if (particles_ && gravity_ && l < regridder_.max_level()) {
    // Levels l and finer are all at t_new: the particles they own go to the finest level holding
    // them (the finer levels may also have been rebuilt), with g from that level at t_new.
    for (std::size_t k = ul + 1; k < particle_time_.size(); ++k) particle_time_[k] = t_new;
    memory_.set_moment("a particle migration", cycle_ + 1, l);
    {
      ScopedTimer t(timers_, "particle_migrate");
      migrate_particles(l, Particles::Search::Finest);
    }
    particle_accelerations(l);
  }
}

void Simulation::evolve_level(int l, double t_end) {
  while (clock_.time(l) < t_end) {
    double rate;
    {
      ScopedTimer t(timers_, "timestep");
      rate = level_rate(l) / scale_factor(clock_.time(l));
      if (gravity_) rate = std::max(rate, cfl_ / gravity_timestep(l));
    }
    // Equal sub-steps to the parent's time, each within the CFL limit.
    const double remaining = t_end - clock_.time(l);
    const double steps = std::max(1.0, std::ceil(remaining * rate / cfl_ * (1.0 - 1e-12)));
    const double dt = remaining / steps;
    const bool last = steps == 1.0;
    level_step(l, dt, last ? t_end : clock_.time(l) + dt);
  }
}

}  // namespace strata
