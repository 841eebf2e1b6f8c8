// The level stepper's parts (src/driver/level_step.cpp): the W-cycle's clock of the levels and
// the gas sweeps of one level step. The step itself (Simulation::level_step, in the same file)
// composes these with the operators the run enables, DESIGN.md §3's evolve_level.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include "strata/core/field.hpp"
#include "strata/core/timer.hpp"
#include "strata/hydro/hydro.hpp"
#include "strata/mesh/level.hpp"

namespace strata {

// Per level: its time, the start and end of its current step, and the steps it has taken. A level
// steps (stepped) to its new time, its finer levels follow to the same time, then it is
// synchronised with them again (synchronised); between the two its time is still the step's start.
class LevelClock {
 public:
  std::size_t size() const { return time_.size(); }
  void reset(std::size_t levels, double t);  // every level at t, no steps taken
  void add_level(double t);                  // a new finest level at t
  // The clock of a hierarchy of `levels` levels: drops the levels above, and a level that is new
  // takes its parent's time.
  void fit(std::size_t levels);

  double time(int l) const { return time_[static_cast<std::size_t>(l)]; }
  double step_start(int l) const { return step_start_[static_cast<std::size_t>(l)]; }
  double step_end(int l) const { return step_end_[static_cast<std::size_t>(l)]; }
  long long steps(int l) const { return steps_[static_cast<std::size_t>(l)]; }
  void set_steps(int l, long long n) { steps_[static_cast<std::size_t>(l)] = n; }

  // Where level l's time lies in its parent's current step, in [0, 1] (1 for the root and for a
  // parent whose step has no length).
  double fraction(int l) const;
  // Where t lies in level l's parent's current step, clamped to [0, 1] (1 for the root).
  double parent_fraction(int l, double t) const;
  // Level l has taken its step to t_new (its time stays at the step's start until synchronised).
  void stepped(int l, double t_new);
  // Level l and its finer levels are at t_new.
  void synchronised(int l, double t_new);
  // Whether a step of level l >= 1 to t_new ends its parent's current step.
  bool ends_parent_step(int l, double t_new) const { return t_new == step_end_[static_cast<std::size_t>(l - 1)]; }

 private:
  std::vector<double> time_, step_start_, step_end_;
  std::vector<long long> steps_;
};

// The directions a level's sweeps take in its step number `step`: the active ones in order, reversed
// on odd steps (Strang splitting over two steps). Returns how many there are.
int sweep_order(const Geometry& geometry, long long step, std::array<int, 3>& order);

// What the step of one patch does besides its sweeps (an empty member: nothing).
struct PatchSweepHooks {
  hydro::HydroSolver::FluxSink fluxes;  // the face fluxes of each sweep (registers, outflow, ...)
  std::function<void()> before_piece;   // before each sweep and before the closing dual-energy pass
  std::function<void()> after;          // after the closing pass
};

// The split sweeps (HydroSolver::begin_step, sweep per direction, end_step) of every local patch
// of `level` by dt_flux (the step's Δt/a). hooks(p) is asked once per patch. Each direction's
// sweeps over the level are timed apart (hydro_sweep_x/y/z: one call per level step), and so are the
// dual-energy passes before and after them (dual_energy, with dual energy).
void sweep_level(const hydro::HydroSolver& solver, bool dual_energy, Level& level, const std::array<int, 3>& order, int ndirs,
                 double dt_flux, hydro::SweepScratch& scratch, const std::function<PatchSweepHooks(int p)>& hooks,
                 Timers& timers);

// The bytes the sweep's reused buffers hold (they grow to the largest patch and stay).
std::size_t sweep_scratch_bytes(hydro::SweepScratch& scratch);  // (PencilBuffer::view is not const)

}  // namespace strata
