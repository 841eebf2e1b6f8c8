// The end-of-run tables and summary lines.
#include "strata/driver/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "strata/core/log.hpp"
#include "strata/driver/pipeline.hpp"

namespace strata {

std::string timing_table(const Timers& timers, const Comm& comm, double total_seconds, long long cycles, double cell_updates) {
  const double total = total_seconds;
  std::string names;
  for (const auto& [name, e] : timers.entries()) names += name + "\n";
  names = comm.broadcast(names);
  std::string s = "operator              max s     mean s      share      calls\n";
  std::size_t at = 0;
  while (at < names.size()) {
    const std::size_t end = names.find('\n', at);
    const std::string name = names.substr(at, end - at);
    at = end + 1;
    const double mine = timers.seconds(name);
    const double worst = comm.max(mine), mean = comm.sum(mine) / comm.size();
    const long long calls = static_cast<long long>(comm.max(static_cast<std::int64_t>(timers.calls(name))));
    char buf[160];
    std::snprintf(buf, sizeof buf, "%-20s %9.3f %9.3f %9.1f%% %10lld\n", name.c_str(), worst, mean,
                  100.0 * worst / total, calls);
    s += buf;
  }
  const double evolve = total - timers.seconds("initialise") - timers.seconds("output");
  char buf[300];
  std::snprintf(buf, sizeof buf,
                "total wall time %.3f s, %lld cycles, %.4g cell updates/s (%d ranks); evolution %.4g cell updates/s, "
                "%.4g per rank",
                total, cycles, cell_updates / std::max(total, 1e-9), comm.size(), cell_updates / std::max(evolve, 1e-9),
                cell_updates / std::max(evolve, 1e-9) / comm.size());
  s += buf;
  return s;
}

int busiest_memory_rank(const MemoryLedger& memory, const Comm& comm) {
  const double mine = static_cast<double>(memory.peak());
  const double top = comm.max(mine);
  return static_cast<int>(comm.min(mine == top ? double(comm.rank()) : double(comm.size())));
}

std::string memory_table(const MemoryLedger& memory, const Comm& comm, Index cells) {
  const int busiest = busiest_memory_rank(memory, comm);
  const bool here = comm.rank() == busiest;
  std::string s = "memory kind                   peak MB  at the peak MB    allocated MB\n";
  std::string never;
  for (const std::string& kind : memory_kinds()) {
    const double peak = comm.max(static_cast<double>(memory.peak(kind)));
    const double allocated = comm.sum(static_cast<double>(memory.allocated(kind)));
    const double at_peak = comm.sum(here ? static_cast<double>(memory.at_peak(kind)) : 0.0);
    if (allocated == 0.0) {
      never += (never.empty() ? "" : ", ") + kind;
      continue;
    }
    char buf[160];
    std::snprintf(buf, sizeof buf, "%-26s %10.3f %15.3f %15.3f\n", kind.c_str(), peak / 1e6, at_peak / 1e6,
                  allocated / 1e6);
    s += buf;
  }
  for (const auto& [kind, k] : memory.kinds())
    if (std::find(memory_kinds().begin(), memory_kinds().end(), kind) == memory_kinds().end())
      log::warning("memory kind " + kind + " is not in memory_kinds()");
  const double peak_sum = comm.sum(static_cast<double>(memory.peak()));
  const MemoryLedger::Moment& when = memory.peak_moment();
  const std::string what = comm.broadcast(std::string(*when.what ? when.what : "the set-up"), busiest);
  const double cycle = comm.sum(here ? double(when.cycle) : 0.0);
  const double level = comm.sum(here ? double(when.level) : 0.0);
  char buf[400];
  std::snprintf(buf, sizeof buf, "peak of all kinds together %.3f MB on the busiest rank; %.1f bytes per cell (the ranks' "
                "peaks over the %lld cells of the final hierarchy)",
                comm.max(static_cast<double>(memory.peak())) / 1e6, peak_sum / double(std::max<Index>(cells, 1)),
                (long long)cells);
  s += buf;
  {
    std::snprintf(buf, sizeof buf, "\nthe busiest rank (%d) peaked in %s, level %d, cycle %lld (\"at the peak\": its kinds then)",
                  busiest, what.c_str(), int(level), (long long)cycle);
    s += buf;
  }
  if (!never.empty()) s += "\nnever allocated: " + never;
  return s;
}

void log_run_summary(const RunSummary& r) {
  const Totals& start = r.start;
  const Totals& end = r.end;
  auto rel = [](double a, double b) { return std::fabs(b - a) / std::max(std::fabs(a), 1e-300); };
  char buf[300];
  std::snprintf(buf, sizeof buf, "conservation: mass %.3e, energy %.3e (relative change over the run)",
                rel(start.mass, end.mass), rel(start.energy, end.energy));
  if (r.gas) log::info(buf);
  if (r.internal_energy >= 0) {
    const std::size_t ie = static_cast<std::size_t>(r.internal_energy);
    const double change = end.fields[ie] - start.fields[ie];
    const double sources = r.internal_energy_sources;
    std::snprintf(buf, sizeof buf, "internal energy budget: ρe changed by %.6e, sources (no flux) %.6e, unexplained %.3e "
                  "of the total", change, sources, std::fabs(change - sources) / std::max(std::fabs(start.fields[ie]), 1e-300));
    log::info(buf);
  }
  if (r.mg_solves > 0) {
    char mg[200];
    std::snprintf(mg, sizeof mg, "multigrid: %lld level solves, %.1f iterations on average, largest final relative "
                  "residual %.2e", r.mg_solves, double(r.mg_iterations) / double(r.mg_solves), r.mg_worst_residual);
    log::info(mg);
  }
  for (const GuardReport& g : r.guards) {
    if (g.count == 0) continue;
    if (g.conservative) {
      const char* what =
          g.name == "flux_correction"
              ? "first-order flux correction replaced %lld face fluxes (HLL, the mixing flux or closed, the same on both sides of each "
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
  if (r.reflux_skips > 0)
    log::warning(log::format("refluxing left the internal energy density of ", r.reflux_skips,
                             " coarse cell updates unchanged (the correction would have made it non-positive)"));
}

}  // namespace strata
