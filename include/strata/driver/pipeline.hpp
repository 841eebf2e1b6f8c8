// What a run will do and what it skips (DESIGN.md §3: the driver composes only the operators a
// problem enables), and the per-operator profile of a finished run as JSON.
#pragma once

#include <string>
#include <vector>

#include "strata/core/params.hpp"

namespace strata {

class Simulation;

// Every operator the driver can time, in pipeline order (the names of the timing table).
const std::vector<std::string>& known_operators();

// Every kind of array bytes the driver files in its MemoryLedger (Simulation::memory()), in the
// order of the memory table: hydro.state (ρ, ρv, E interiors), hydro.dual_energy (ρe),
// hydro.scalars (passive scalars), hydro.ghosts (the ghost zones of all of them), hydro.old_state
// (AMR: a level's state at the start of its step), hydro.flux_registers, hydro.sweep_scratch
// (pencil buffers), gravity.potential / density / acceleration (their interiors), gravity.ghosts,
// gravity.old_state, gravity.fft (FFTW's slab and the Green's function), particles (the
// per-particle arrays), particles.acceleration (g at the particles), particles.density_scratch
// (the particle overdensity criterion's deposit).
const std::vector<std::string>& memory_kinds();

struct Pipeline {
  std::vector<std::string> runs;   // "hydro: ppm+hllc sweeps along x", ...
  std::vector<std::string> skips;  // "gravity: off — no deposit, no Poisson solve", ...
  std::vector<std::string> idle;   // operators of known_operators() this run never calls
  std::vector<std::string> unallocated;  // kinds of memory_kinds() this run never allocates
};

// From validated parameters alone (as `strata check` sees them).
Pipeline describe_pipeline(const Params& params);

// Collective: every known operator with its call count (largest over ranks) and time (largest and
// mean over ranks), every memory kind with its peak bytes (largest over ranks) and its allocated
// bytes (summed over ranks), the largest per-rank peak of all kinds together, plus the run's
// totals, as one JSON object.
std::string profile_json(const Simulation& sim);

}  // namespace strata
