// The simulation: owns the parameters, the mesh and the operators a problem enables, and runs
// the evolution loop of DESIGN.md §3 with progress lines, outputs and the timing table. Its parts:
// the level stepper (level_step.hpp: the level clock and the gas sweeps; the W-cycle members in
// src/driver/level_step.cpp), the regrid (regrid.hpp), the files (output.hpp), the end-of-run
// report (report.hpp), gravity (src/driver/gravity.cpp) and refluxing (src/driver/reflux.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "strata/core/memory.hpp"
#include "strata/core/params.hpp"
#include "strata/core/sum.hpp"
#include "strata/core/timer.hpp"
#include "strata/driver/level_step.hpp"
#include "strata/driver/output.hpp"
#include "strata/driver/refine.hpp"
#include "strata/driver/regrid.hpp"
#include "strata/gravity/accel.hpp"
#include "strata/gravity/deposit.hpp"
#include "strata/gravity/poisson_fft.hpp"
#include "strata/gravity/poisson_mg.hpp"
#include "strata/hydro/hydro.hpp"
#include "strata/io/snapshot.hpp"
#include "strata/mesh/cluster.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/mesh/interlevel.hpp"
#include "strata/mesh/level.hpp"
#include "strata/parallel/comm.hpp"
#include "strata/particles/particles.hpp"
#include "strata/problems/problem.hpp"

namespace strata {

// Every key Strata knows: the core sections of DESIGN.md §4 and every generator's own keys.
ParamSchema build_schema();

// Load and validate a parameter file (all checks that need more than one key included).
// Throws InputError with file, line and key.
Params load_parameters(const std::string& path, const std::vector<std::string>& overrides);

// Conserved totals over the whole domain (the composite solution: each level's cells not covered by
// a finer level), summed in a fixed level and patch order (decomposition independent).
struct Totals {
  double mass = 0, momentum[3] = {0, 0, 0}, energy = 0;
  std::vector<double> fields;  // every evolved field (ρe and passive scalars included), FieldSet order
};

// What has left through the domain's non-periodic faces since the start of the run (outward
// positive; inflow counts negative): mass, momentum and gas energy E from the faces' fluxes, and
// with gravity the potential energy the crossing mass took with it, the sum of φ dm at the
// boundary cell. The finest flux through each piece of face counts (a coarse face under a finer
// level is superseded by the restriction). With K + U + W the energy on the grid, K + U + W +
// energy + potential is what isolated self-gravity conserves.
struct Outflow {
  double mass = 0, momentum[3] = {0, 0, 0}, energy = 0, potential = 0;
};

// A guard that keeps the state admissible, over the run so far: how often it acted and what it
// changed of the conserved quantities (volume-weighted sums over the composite grid, code units).
// A conservative guard (the first-order flux correction, which replaces a face's flux on both of
// its sides; the coarse-value fallback of the interpolation) changes none of them by
// construction and reports only its count.
struct GuardReport {
  std::string name;
  std::string unit;  // what the count counts
  bool conservative = false;
  long long count = 0;
  double mass = 0, momentum[3] = {0, 0, 0}, energy = 0;
};

// Asks a running simulation to write a checkpoint and stop at the end of its cycle (async-signal
// safe: SIGTERM and SIGUSR1 handlers call it).
void request_stop(int signal_number);

class Simulation {
 public:
  Simulation(const Params& params, const Comm& comm);
  ~Simulation();

  void run();                  // to the stop time / cycle limit, writing outputs
  void step();                 // one root step (with the finer levels' sub-steps: the W-cycle)
  void write_output();         // next snapshot_NNNN.h5 in the output directory
  void write_checkpoint();     // next checkpoint_NNNN.h5: the snapshot plus the full evolved state
  // Continue from a checkpoint written by a run of the same problem (any number of ranks).
  // Throws InputError naming the file for a missing, foreign or incompatible checkpoint.
  void restart(const std::string& checkpoint);
  // Stop (with a checkpoint) when this much wall time has passed, leaving room for the checkpoint.
  void set_walltime(double seconds) { walltime_ = seconds; }
  bool stopped_early() const { return stopped_early_; }
  Totals totals() const;
  Outflow outflow() const;  // collective: summed over ranks
  std::vector<GuardReport> guards() const;  // collective: every guard of the run, summed over ranks
  // hydro.internal_energy_budget: the sum over the composite grid's cells (volume-weighted) of
  // every change of ρe since the start of this run (or restart) that no face flux explains. With
  // refluxing, restriction and regridding conservative for ρe as for every other field,
  // totals().fields[ρe] moves by exactly this. Collective; 0 when off.
  double internal_energy_sources() const;

  double time() const { return time_; }
  long long cycle() const { return cycle_; }
  double cell_updates() const { return cell_updates_; }  // cells advanced, summed over every level step
  const Level& root() const { return hierarchy_->level(0); }
  Level& root() { return hierarchy_->level(0); }
  const Hierarchy& hierarchy() const { return *hierarchy_; }
  int num_levels() const { return hierarchy_->num_levels(); }
  const Timers& timers() const { return timers_; }
  // Allocated array bytes per kind on this rank (MemoryLedger; the kinds are memory_kinds()).
  const MemoryLedger& memory() const { return memory_; }
  std::string memory_table() const;  // collective: per kind, the peak and allocated bytes
  const Params& params() const { return params_; }
  const Problem& problem() const { return *problem_; }
  bool hydro_enabled() const { return hydro_ != nullptr; }  // false: particles only, no gas fields
  const Geometry& geometry() const { return geometry_; }
  const std::string& last_output() const { return outputs_.last_output(); }
  const std::string& last_checkpoint() const { return outputs_.last_checkpoint(); }
  std::string timing_table() const;
  double wall_seconds_so_far() const { return wall_seconds() - start_wall_; }  // since construction
  std::vector<const Level*> levels() const;  // every level, root first

  // Self-gravity (gravity.enabled): the driver's own fields on the root patches, never part of the
  // hydro state: the potential φ, the Poisson source 4πG(ρ_gas + ρ_particles − ρ_background) and
  // the acceleration g = −∇φ (three fields), all for the current state. Null without gravity
  // (nothing of gravity is allocated or called then); likewise particles() without particles.
  static constexpr int kPotential = 0, kPoissonSource = 1, kAcceleration = 2;
  const Level* gravity_level(int l = 0) const { return gravity_ && l < gravity_->num_levels() ? &gravity_->level(l) : nullptr; }
  const Particles* particles() const { return particles_.get(); }

  // Comoving runs (cosmology.enabled): the background and its code units; null otherwise (then
  // a = 1, ȧ = 0 and no expansion term is computed anywhere).
  const CosmologyContext* cosmology() const { return cosmology_.get(); }
  double scale_factor(double t) const;  // a at code time t (1 without cosmology)
  double hubble_rate(double t) const;   // H = ȧ/a in code units (0 without cosmology)
  double scale_factor() const { return scale_factor(time_); }

 private:
  // Set-up, the state check and the bookkeeping (src/driver/simulation.cpp).
  void initialise();
  void set_initial_state(Level& level);
  void create_particles();  // the problem's particles, assigned to the hierarchy
  void check_state();
  void rebuild_registers(int from);  // the flux registers of levels from, from+1, ...
  // Hierarchy::ProlongFix: coarse values where prolongation left a fine cell unphysical; returns
  // how many fine cells were replaced.
  long long keep_positive(const FieldSet& coarse, FieldSet& fine, const Box& region, const IntVect& ratio) const;
  void fill_inflow(const Level& level, double t, FieldSet& u, int dim, int side, const Box& region) const;
  void set_conserved(FieldSet& u, Index n, const GasState& s) const;  // primitive state -> conserved cell
  // Per cell of patch p of level l: 1 where the next finer level covers it (such a cell's value is
  // replaced by the restriction), 0 elsewhere (its leaf cells).
  std::vector<std::uint8_t> covered_cells(int l, int p) const;
  // hydro.internal_energy_budget: adds to the budget ρe's change in the leaf cells of patch p of
  // level l from `before` to now, less what the faces' fluxes explain when they are given (those
  // of the sweep along dir, all fields on `faces`, times dt_dx = Δt/Δx).
  void tally_internal_energy(int l, const FieldSet& u, const std::vector<std::uint8_t>& covered,
                             const std::vector<double>& before, int dir = -1, const Box* faces = nullptr,
                             const double* flux = nullptr, double dt_dx = 0.0);
  // The fluxes of patch p of level l through non-periodic domain faces, into outflow_ (dt_flux is
  // the sweep's Δt/a); none when no face of the patch is such a face.
  bool touches_open_face(int l, int p) const;
  void count_outflow(int l, int p, int dir, const Box& faces, const std::vector<double>& flux, double dt_flux);

  // The level stepper (src/driver/level_step.cpp).
  double compute_dt();
  double level_rate(int l);  // max signal rate of level l (checks the state when it is not finite)
  // The background over one step of a level from t to t + dt: a at the middle of the opening half
  // (t + dt/4), of the whole step (t + dt/2) and of the closing half (t + 3dt/4), where each split
  // piece of the step takes it (second order), and the mean expansion rates H of the two halves
  // (all 1 and 0 without cosmology).
  struct StepBackground {
    double a_open = 1, a_mid = 1, a_close = 1, h_open = 0, h_close = 0;
  };
  StepBackground step_background(double t, double dt) const;
  void expand(int l, double dt, double hubble, bool old_state = false);  // expansion sources of level l
  // Runs `change` (a piece of the step that is no face flux: expansion, floors) on patch p of
  // level l; with hydro.internal_energy_budget, tallies what it did to ρe.
  template <class Change>
  void with_internal_energy_tally(int l, int p, Change&& change);
  // One step of level l by dt to t_new, then (W-cycle) the finer levels up to t_new, restriction
  // and refluxing, and a regrid of the finer levels when due.
  void level_step(int l, double dt, double t_new);
  void evolve_level(int l, double t_end);  // sub-steps of level l >= 1 until it reaches t_end
  void sweep_gas(int l, double dt_flux);   // the gas sweeps of level l's step, fluxes to their sinks
  void apply_level_floors(int l);          // hydro.density_floor / pressure_floor, counted as a guard
  // Ghost cells of level l within `width` of its patches (all of them by default).
  void fill_level_ghosts(int l, Index width = std::numeric_limits<Index>::max());
  // The inflow boundary of level l at its own time, and of level k at time t (none without inflow).
  InflowFill inflow_of(int l);
  InflowFill parent_inflow(int k, double t);

  // The regrid (src/driver/regrid.cpp): the Regridder's boxes, then what lives on them.
  void regrid(int base);  // rebuild levels base+1 ... from the flags
  Regridder::Hooks regrid_hooks();  // what the regrid reads of the run

  // The files (src/driver/output.cpp).
  io::SnapshotInfo snapshot_info() const;  // the attributes of a snapshot of the current state
  std::vector<io::OutputVariable> output_variables() const;  // snapshot_variables of this run

  // Refluxing (src/driver/reflux.cpp).
  void reflux(int l);  // level l from the register of level l+1 (ρe guarded, see the definition)

  // Gravity and particles (src/driver/gravity.cpp).
  void setup_gravity();                 // the fields, solvers and particles, then update_gravity
  void sync_gravity_levels(int from);   // gravity levels from, from+1, ... on the hydro levels' boxes
  // Deposit, Poisson solve, accelerations of level l at its current state; a refined level takes
  // its Dirichlet values from the parent potential at time fraction alpha of the parent's step.
  // With particles, each is deposited at its position extrapolated to t_solve from the time its
  // level's particles are at (particle_time_); NaN: at the stored positions. Afterwards the ghost
  // cells of the level's fields (the acceleration included) are filled, so the level's particles
  // can read g at any later point of the W-cycle.
  void update_gravity(int l = 0, double alpha = 1.0, double a = 1.0,
                      double t_solve = std::numeric_limits<double>::quiet_NaN());
  void coarse_fine_second_order(const Level& level, int p, const std::array<double, 3>& dx, const std::array<bool, 3>& active);
  void gravity_kick(int l, double dt, double a = 1.0);  // gas momentum and energy of level l by g·dt/a
  void unkick_old_state(int l, double dt, double a = 1.0);  // the same, backwards, on level l's saved old state
  // gravity.energy_source = "mass_flux": the step's mass fluxes of level l's patches (per local
  // patch, per direction, on the patch's faces, times Δt/a) and its potential at t^n, then the
  // energy source −F·∇φ̄ at every face with φ̄ = (φⁿ + φⁿ⁺¹)/2, split between the two
  // cells of a face by their masses at the step's start.
  void keep_mass_flux(int l, int p, int dir, const Box& faces, const std::vector<double>& flux, double dt_flux);
  void save_old_potential(int l);
  void save_step_density(int l);  // ρⁿ of level l's patches with their ghosts (filled)
  void flux_energy_source(int l);
  // The same source across the coarse–fine faces of level l's children, after refluxing: the
  // uncovered coarse cell next to a finer level takes, instead of its share of the coarse face's
  // source, the whole −Σ F (φ̄_out − φ̄_in) of the fine fluxes that crossed it, with the fine
  // cells' φ̄ inside and its own φ̄ outside, less what the fine cells already took.
  void flux_energy_reflux(int l);
  void rebuild_energy_registers(int from);
  // g at every particle owned by a level ≥ from, from the level that owns it (fill: the levels'
  // ghost cells first, parents first, all at alpha = 1: set-up and restart).
  void particle_accelerations(int from = 0, bool fill = false);
  // Velocities of level l's particles by g·dt/a, with the drag −Hv.
  void particle_kick(int l, double dt, double a = 1.0, double hubble = 0.0);
  // Level l's particles by v·dt/a to t_new, then the level-local migration: a particle that left
  // every patch of level l (l > 0) is carried to the time of the finest coarser level holding it
  // (catch_up_particle) and handed to it; see the comment at the top of gravity.cpp.
  void drift_particles(int l, double dt, double t_new, double a = 1.0);
  void catch_up_particle(std::size_t i, int l, double dt, double t_new, const std::vector<const PatchLocator*>& locators,
                         const std::vector<CellMap>& maps);
  // assign_to_hierarchy with the stored accelerations carried along (lent as particle attributes).
  // A Search::Finest migration from level l that cannot move any particle on any rank is skipped
  // (no collective): see placed_.
  void migrate_particles(int min_level, Particles::Search search);
  double gravity_timestep(int l = 0) const;  // gravity and particle limits of a step of level l
  void restore_gravity(const io::SnapshotData& data, const std::string& checkpoint);

  mutable MemoryLedger memory_;  // bookkeeping, also of const methods' scratch; first: destroyed after everything that claims bytes in it
  Params params_;
  Comm comm_;
  Geometry geometry_;
  hydro::HydroConfig hydro_config_;
  std::unique_ptr<hydro::HydroSolver> hydro_;  // null with hydro.enabled = false (particles only)
  bool hydro_enabled_ = true;
  std::unique_ptr<CosmologyContext> cosmology_;  // before problem_: the problem keeps a pointer to it
  double max_expansion_ = 0.01;
  std::unique_ptr<Problem> problem_;
  std::unique_ptr<Hierarchy> hierarchy_;
  std::vector<std::unique_ptr<FluxRegister>> registers_;  // [l]: between levels l-1 and l (l >= 1)
  hydro::SweepScratch scratch_;
  LevelClock clock_;     // AMR: per level, its time, the start and end of its current step, its steps
  Regridder regridder_;  // amr.max_level, the criteria and their means, the clustering memo
  Outputs outputs_;      // the output schedule, counters and file names
  long long prolong_fallbacks_ = 0;
  long long reflux_skips_ = 0;
  long long reflux_reverts_ = 0;
  long long reflux_moves_ = 0;  // refused corrections the fine side took (conservative)
  // What the non-conservative guards changed, this rank's share (see GuardReport).
  struct GuardChange {
    CompensatedSum mass, energy, momentum[3];
    void add(const double* fields, double volume) {  // density, momenta, energy (FieldSet order)
      mass.add(fields[0] * volume);
      for (int d = 0; d < 3; ++d) momentum[d].add(fields[1 + d] * volume);
      energy.add(fields[4] * volume);
    }
  };
  GuardChange floor_change_, reflux_revert_change_;
  bool internal_energy_budget_ = false;  // hydro.internal_energy_budget
  CompensatedSum internal_energy_sources_;  // this rank's share of internal_energy_sources()
  Outflow outflow_;  // this rank's share
  long long mg_solves_ = 0, mg_iterations_ = 0;  // refined-level Poisson solves (reported at the end)
  double mg_worst_residual_ = 0.0;
  Timers timers_;
  std::unique_ptr<Hierarchy> gravity_;  // null without gravity; its levels have the hydro levels' patches
  std::unique_ptr<PoissonFFT> poisson_;
  std::vector<std::unique_ptr<PoissonMG>> level_poisson_;  // [l], l >= 1
  PoissonMGOptions mg_options_;
  bool mg_warm_start_ = true;  // gravity.multigrid_guess = "previous" or "extrapolated"
  double mean_source_ = 0.0;  // periodic: the root's mean density, removed on refined levels too
  std::unique_ptr<gravity::DepositPlan> deposit_plan_;
  // [l], l >= 1: each refined level's deposit plan, built again only when its patches change.
  std::vector<std::unique_ptr<gravity::DepositPlan>> level_deposit_plans_;
  std::unique_ptr<Particles> particles_;  // null without particles
  std::array<std::vector<double>, 3> particle_accel_;  // g per particle (its level's field at its time)
  std::array<int, 3> accel_attribute_{-1, -1, -1};      // the attributes g travels in through migration
  int catch_up_attribute_ = -1;                          // 1: owes its closing kick from its new level
  // The hierarchy's layout (every level's boxes and owners) when the drift migration of level
  // `level` (the finest) last placed every particle, the positions unchanged since (level −1:
  // not so). The end-of-step migration of that level (Search::Finest from it) would then find
  // every particle in the patch it has, on the rank it is on: it is skipped while the layout is
  // still this one. Any drift or other assignment clears it.
  struct Placed {
    int level = -1;
    std::vector<std::vector<Box>> boxes;
    std::vector<std::vector<int>> owner;
  };
  Placed placed_;
  // Per level k (max_level + 1 entries): the time the positions and velocities of the particles
  // owned by level k refer to (the end of level k's current or last step).
  std::vector<double> particle_time_;
  gravity::DepositKernel deposit_kernel_ = gravity::DepositKernel::TSC;
  GradientOrder gradient_order_ = GradientOrder::Second;
  double gravitational_constant_ = 1.0, gravity_courant_ = 0.3, particle_courant_ = 0.5;
  bool particle_level_steps_ = false;  // particles.timestep = "levels"
  bool gas_gravity_ = true;
  bool flux_energy_ = false;  // gravity.energy_source = "mass_flux"
  std::vector<std::array<std::vector<double>, 3>> step_mass_flux_;  // [local slot][dir], level being stepped
  std::vector<std::vector<double>> old_potential_;                  // [local slot]: φⁿ with its ghosts
  std::vector<std::vector<double>> step_density_;                   // [local slot]: ρⁿ with its ghosts
  // mass_flux on AMR, [l] between levels l-1 and l: per interface face the shares of the coarse
  // source of the cells below and above it (fields 0, 1) and, from the fine side, Σ F, Σ F φ̄_fine
  // and the fine cells' share (fields 2-4), as energy or mass (the register's A·dt weights; F
  // already holds Δt/a).
  std::vector<std::unique_ptr<FluxRegister>> energy_registers_;

  double time_ = 0.0;
  double start_time_ = 0.0;  // where this run (or restart) began: the progress line's estimate
  long long cycle_ = 0;
  double stop_time_ = 0.0;
  long long max_cycles_ = 0;
  double cfl_ = 0.8;
  long long progress_interval_ = 1;
  double start_wall_ = 0.0;
  double cell_updates_ = 0.0;
  long long floor_cells_ = 0;
  double walltime_ = 0.0;
  bool stopped_early_ = false;
};

}  // namespace strata
