// The end-of-run report: the timing and memory tables and the summary lines (conservation, the
// ρe budget, the refined-level multigrid, every guard that acted). Tests and tools/profile_table.py
// read these lines: their names and wording are part of the interface.
#pragma once

#include <string>
#include <vector>

#include "strata/core/memory.hpp"
#include "strata/core/timer.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/parallel/comm.hpp"

namespace strata {

// Collective. Per operator: the largest time over the ranks (what the run waited for), the mean,
// the share of total_seconds and the calls; then the run's totals and rates (the evolution rate
// leaves out set-up and output, which do not scale with the cycle count).
std::string timing_table(const Timers& timers, const Comm& comm, double total_seconds, long long cycles, double cell_updates);

// Collective. Per kind of memory_kinds(): the most bytes held at once on the busiest rank, the bytes
// it held when the rank with the largest total peaked (its mix at that moment) and every claim
// summed over ranks; the peak of all kinds together, per cell of the final hierarchy (`cells`),
// and when it came; the kinds never allocated. Warns of a kind not in memory_kinds().
std::string memory_table(const MemoryLedger& memory, const Comm& comm, Index cells);

// Collective: the rank whose total over all kinds peaked highest (the lowest such rank on a tie).
int busiest_memory_rank(const MemoryLedger& memory, const Comm& comm);

// What a finished run reports besides its tables (every value already summed over ranks).
struct RunSummary {
  bool gas = true;
  Totals start, end;
  int internal_energy = -1;  // ρe's field with hydro.internal_energy_budget, else -1
  double internal_energy_sources = 0.0;
  long long mg_solves = 0, mg_iterations = 0;
  double mg_worst_residual = 0.0;
  std::vector<GuardReport> guards;
  long long reflux_skips = 0;
};

// Logs the summary lines: conservation (with the gas), the ρe budget, the multigrid solves, and
// every guard that acted with what it changed (never silent).
void log_run_summary(const RunSummary& summary);

}  // namespace strata
