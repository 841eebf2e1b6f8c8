// The operator pipeline of a run, from its parameters, and the profile of a finished run.
#include "strata/driver/pipeline.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>

#include "strata/driver/report.hpp"
#include "strata/driver/simulation.hpp"

namespace strata {

namespace {
// The particle overdensity criterion's scratch deposit exists only with AMR, particles and that
// criterion.
bool no_particle_criterion(const Params& params) {
  return params.get_int("amr.max_level") == 0 || !params.get_bool("particles.enabled") ||
         params.get_real_list("amr.criteria.overdensity.particles").empty();
}
}  // namespace

const std::vector<std::string>& known_operators() {
  static const std::vector<std::string> ops = {
      "initialise",    "timestep",       "ghost_fill",     "hydro_sweeps",  "hydro_sweep_x",  "hydro_sweep_y",
      "hydro_sweep_z", "dual_energy",    "floors",         "gravity_deposit",
      "gravity_setup", "gravity_poisson", "gravity_poisson_fft", "gravity_poisson_mg", "gravity_accel",
      "gravity_source", "expansion_background", "expansion", "particle_kick", "particle_drift", "particle_migrate",
      "particle_accel", "restriction",    "reflux",         "regrid",        "regrid_flag",   "regrid_cluster",
      "regrid_reuse",   "regrid_rebuild",   "state_check",    "output",
      "checkpoint",     "restart"};
  return ops;
}

const std::vector<std::string>& memory_kinds() {
  static const std::vector<std::string> kinds = {
      "hydro.state",       "hydro.dual_energy",  "hydro.scalars",        "hydro.ghosts",      "hydro.old_state",
      "hydro.flux_registers", "hydro.sweep_scratch", "gravity.potential", "gravity.density", "gravity.acceleration",
      "gravity.ghosts",    "gravity.old_state",  "gravity.fft",          "particles",         "particles.acceleration",
      "particles.density_scratch", "amr.cluster_memo"};
  return kinds;
}

Pipeline describe_pipeline(const Params& params) {
  Pipeline p;
  const auto dims = params.get_int_list("domain.root_dims");
  std::string axes, flat;
  const char* names[3] = {"x", "y", "z"};
  int dimensionality = 0;
  for (std::size_t d = 0; d < 3; ++d) {
    if (dims[d] > 1) {
      axes += std::string(axes.empty() ? "" : ", ") + names[d];
      ++dimensionality;
    } else {
      flat += std::string(flat.empty() ? "" : "/") + names[d];
    }
  }
  const bool hydro = params.get_bool("hydro.enabled");
  if (hydro) {
    p.runs.push_back("hydro: " + params.get_string("hydro.reconstruction") + "+" + params.get_string("hydro.riemann") +
                     " sweeps along " + axes + ", one ghost fill per step");
  } else {
    p.skips.push_back("hydro: off (particles only) — no gas fields, no sweeps, no ghost fill, no flux registers, no "
                      "floors, no gas time-step limit, no gas expansion sources; snapshots hold no gas datasets");
    p.idle.insert(p.idle.end(), {"hydro_sweeps", "hydro_sweep_x", "hydro_sweep_y", "hydro_sweep_z", "dual_energy",
                                 "ghost_fill", "floors", "state_check", "expansion", "gravity_source"});
    for (const std::string& kind : memory_kinds())
      if (kind.rfind("hydro.", 0) == 0) p.unallocated.push_back(kind);
  }
  for (std::size_t d = 0; d < 3; ++d)
    if (dims[d] == 1 && hydro) p.idle.push_back(std::string("hydro_sweep_") + names[d]);
  if (!flat.empty())
    p.skips.push_back("dimensionality " + std::to_string(dimensionality) + ": no " + flat +
                      " sweeps, no ghost zones or loops along " + flat);
  if (hydro) {
    if (params.get_bool("hydro.dual_energy")) p.runs.push_back("dual energy: ρe evolved beside E (one more field)");
    else {
      p.skips.push_back("dual energy: off — no ρe field");
      p.unallocated.push_back("hydro.dual_energy");
      p.idle.push_back("dual_energy");
    }
    if (params.get_real("hydro.density_floor") > 0 || params.get_real("hydro.pressure_floor") > 0)
      p.runs.push_back("floors: density/pressure floors after each step (counted)");
    else p.skips.push_back("floors: off — no floor pass");
  }
  const long long max_level = params.get_int("amr.max_level");
  if (max_level > 0) {
    std::string criteria;
    auto add = [&](const char* name, bool on) {
      if (on) criteria += std::string(criteria.empty() ? "" : ", ") + name;
    };
    add("slope", !params.get_real_list("amr.criteria.slope.threshold").empty());
    add("shock", !params.get_real_list("amr.criteria.shock.threshold").empty());
    add("gas overdensity", !params.get_real_list("amr.criteria.overdensity.gas").empty());
    add("particle overdensity", !params.get_real_list("amr.criteria.overdensity.particles").empty());
    add("Jeans length", !params.get_real_list("amr.criteria.jeans.cells").empty());
    add("static regions", !params.get_real_list("amr.criteria.region.boxes").empty());
    p.runs.push_back("AMR: up to " + std::to_string(max_level) + " levels above the root, ratio " +
                     std::to_string(params.get_int("amr.refinement_ratio")) + ", sub-cycled; flags (" + criteria +
                     "), regrid every " + std::to_string(params.get_int("amr.regrid_interval")) +
                     " steps of a level (the clustering reused while the flags are unchanged), coarse-fine interpolation, "
                     "restriction, refluxing");
  } else {
    p.skips.push_back("AMR: off — no flagging, clustering or regridding, no inter-level interpolation, restriction "
                      "or refluxing, no flux capture");
    p.idle.insert(p.idle.end(), {"restriction", "reflux", "regrid", "regrid_flag", "regrid_cluster", "regrid_reuse",
                                 "regrid_rebuild", "gravity_setup", "gravity_poisson_mg"});
    for (const char* kind : {"hydro.old_state", "hydro.flux_registers", "gravity.old_state", "amr.cluster_memo"})
      if (std::find(p.unallocated.begin(), p.unallocated.end(), kind) == p.unallocated.end()) p.unallocated.push_back(kind);
  }
  if (no_particle_criterion(params)) p.unallocated.push_back("particles.density_scratch");
  const bool gravity = params.get_bool("gravity.enabled");
  const bool particles = params.get_bool("particles.enabled");
  if (gravity) {
    const bool gas = params.get_bool("gravity.gas");
    const bool pm = params.get_string("gravity.green_function") == "deconvolved";
    const bool continuous = params.get_string("gravity.green_function") == "continuous";
    p.runs.push_back("gravity: " + params.get_string("gravity.boundary") + " FFT Poisson solve on the root level" +
                     (pm ? " (particle-mesh Green's function, the kernel's window divided out)" : "") +
                     (continuous ? " (continuous Green's function -1/k^2)" : "") +
                     (max_level > 0 ? ", hypre multigrid on refined levels" : "") + ", accelerations of order " +
                     std::to_string(params.get_int("gravity.gradient_order")) +
                     (gas ? ", gas sources (half kicks around the sweeps)"
                          : hydro ? "; the gas neither gravitates nor feels gravity" : "; particles only (no gas)"));
    if (!gas && hydro) p.idle.push_back("gravity_source");  // (particles only: idle already)
  } else {
    p.skips.push_back("gravity: off — no deposit, no Poisson solve, no potential or acceleration arrays");
    p.idle.insert(p.idle.end(), {"gravity_deposit", "gravity_poisson", "gravity_poisson_fft", "gravity_accel",
                                 "gravity_source"});
    if (max_level > 0) {  // (a uniform grid has them idle already)
      p.idle.push_back("gravity_setup");
      p.idle.push_back("gravity_poisson_mg");
    }
    for (const std::string& kind : memory_kinds())
      if (kind.rfind("gravity.", 0) == 0 && (max_level > 0 || kind != "gravity.old_state")) p.unallocated.push_back(kind);
  }
  if (particles) {
    p.runs.push_back("particles: " + params.get_string("particles.deposit") +
                     " deposit and interpolation, kick-drift-kick, migration to the finest patch's rank");
  } else {
    p.skips.push_back("particles: none — no particle arrays, push or migration");
    p.idle.insert(p.idle.end(), {"particle_kick", "particle_drift", "particle_migrate", "particle_accel"});
    p.unallocated.insert(p.unallocated.end(), {"particles", "particles.acceleration"});
  }
  if (params.get_bool("cosmology.enabled")) {
    p.runs.push_back(std::string("cosmology: a(t) from the Friedmann equation for each step's pieces, 1/a on ") +
                     (hydro ? "fluxes, " : "") + "drift and forces, " +
                     (hydro ? "gas expansion sources (half steps around the sweeps), " : "") +
                     "particle drag, Poisson source over a, step limit da/a <= " +
                     std::to_string(params.get_real("cosmology.max_expansion")));
  } else {
    p.skips.push_back("cosmology: off — no expansion terms (a = 1)");
    p.idle.push_back("expansion_background");
    if (hydro) p.idle.push_back("expansion");
  }
  if (params.get_int("output.checkpoint_interval") > 0 || params.get_real("output.checkpoint_minutes") > 0)
    p.runs.push_back("checkpoints: every " + std::to_string(params.get_int("output.checkpoint_interval")) +
                     " cycles / " + std::to_string(params.get_real("output.checkpoint_minutes")) + " minutes");
  if (hydro && !(params.get_real("hydro.density_floor") > 0 || params.get_real("hydro.pressure_floor") > 0))
    p.idle.push_back("floors");
  return p;
}

std::string profile_json(const Simulation& sim) {
  const Comm& comm = Comm::world();
  std::string s = "{\n  \"problem\": \"" + sim.params().get_string("problem.name") + "\",\n";
  char buf[256];
  Index cells = 0;
  for (int l = 0; l < sim.num_levels(); ++l) cells += sim.hierarchy().level(l).cells();
  std::snprintf(buf, sizeof buf,
                "  \"ranks\": %d,\n  \"mpi_started\": %s,\n  \"cycles\": %lld,\n  \"levels\": %d,\n  \"cells\": %lld,\n  \"cell_updates\": %.17g,\n"
                "  \"wall_seconds\": %.6g,\n",
                comm.size(), MpiSession::running() ? "true" : "false", sim.cycle(), sim.num_levels(), (long long)cells, sim.cell_updates(),
                comm.max(sim.wall_seconds_so_far()));
  s += buf;
  {
    // Traffic, read before the reductions below add their own collectives; the replicated hierarchy's
    // metadata; the resident peak (getrusage).
    const Traffic t = traffic();
    long long patches = 0;
    for (int l = 0; l < sim.num_levels(); ++l) patches += sim.hierarchy().level(l).num_patches();
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const double resident = 1024.0 * static_cast<double>(usage.ru_maxrss);
    const double n = comm.size();
    std::snprintf(buf, sizeof buf,
                  "  \"traffic\": {\"messages_max\": %.17g, \"messages_mean\": %.17g, \"bytes_max\": %.17g, "
                  "\"bytes_mean\": %.17g, \"collectives\": %lld},\n",
                  comm.max(double(t.messages)), comm.sum(double(t.messages)) / n, comm.max(double(t.bytes)),
                  comm.sum(double(t.bytes)) / n, static_cast<long long>(t.collectives));
    s += buf;
    std::snprintf(buf, sizeof buf,
                  "  \"patches\": %lld,\n  \"metadata_bytes_per_rank\": %.17g,\n  \"resident_peak_bytes_max\": %.17g,\n"
                  "  \"resident_peak_bytes_mean\": %.17g,\n",
                  patches, double(patches) * double(Hierarchy::metadata_bytes_per_patch()), comm.max(resident),
                  comm.sum(resident) / n);
    s += buf;
  }
  s += "  \"operators\": {\n";
  const auto& ops = known_operators();
  for (std::size_t n = 0; n < ops.size(); ++n) {
    const double mine = sim.timers().seconds(ops[n]);
    const double worst = comm.max(mine), mean = comm.sum(mine) / comm.size();
    const long long calls = static_cast<long long>(comm.max(static_cast<std::int64_t>(sim.timers().calls(ops[n]))));
    std::snprintf(buf, sizeof buf, "    \"%s\": {\"calls\": %lld, \"max_seconds\": %.6g, \"mean_seconds\": %.6g}%s\n",
                  ops[n].c_str(), calls, worst, mean, n + 1 < ops.size() ? "," : "");
    s += buf;
  }
  s += "  },\n  \"guards\": {\n";
  const std::vector<GuardReport> guards = sim.guards();
  for (std::size_t n = 0; n < guards.size(); ++n) {
    const GuardReport& g = guards[n];
    std::snprintf(buf, sizeof buf,
                  "    \"%s\": {\"count\": %lld, \"counts\": \"%s\", \"conservative\": %s, \"mass\": %.17g, "
                  "\"momentum\": [%.17g, %.17g, %.17g], \"energy\": %.17g}%s\n",
                  g.name.c_str(), g.count, g.unit.c_str(), g.conservative ? "true" : "false", g.mass, g.momentum[0],
                  g.momentum[1], g.momentum[2], g.energy, n + 1 < guards.size() ? "," : "");
    s += buf;
  }
  s += "  },\n  \"memory\": {\n";
  const MemoryLedger& memory = sim.memory();
  std::snprintf(buf, sizeof buf, "    \"peak_bytes\": %.17g,\n", comm.max(static_cast<double>(memory.peak())));
  s += buf;
  const auto& kinds = memory_kinds();
  {
    // The mix of kinds when the busiest rank's total peaked, and the moment (the driver's last label).
    const int busiest = busiest_memory_rank(memory, comm);
    const bool here = comm.rank() == busiest;
    const MemoryLedger::Moment& when = memory.peak_moment();
    const std::string what = comm.broadcast(std::string(*when.what ? when.what : "the set-up"), busiest);
    std::snprintf(buf, sizeof buf, "    \"peak_moment\": {\"rank\": %d, \"what\": \"%s\", \"level\": %d, \"cycle\": %lld},\n",
                  busiest, what.c_str(), int(comm.sum(here ? double(when.level) : 0.0)),
                  static_cast<long long>(comm.sum(here ? double(when.cycle) : 0.0)));
    s += buf;
    s += "    \"at_peak_bytes\": {";
    for (std::size_t n = 0; n < kinds.size(); ++n) {
      const double bytes = comm.sum(here ? static_cast<double>(memory.at_peak(kinds[n])) : 0.0);
      std::snprintf(buf, sizeof buf, "%s\"%s\": %.17g", n ? ", " : "", kinds[n].c_str(), bytes);
      s += buf;
    }
    s += "},\n    \"kinds\": {\n";
  }
  for (std::size_t n = 0; n < kinds.size(); ++n) {
    const double peak = comm.max(static_cast<double>(memory.peak(kinds[n])));
    const double allocated = comm.sum(static_cast<double>(memory.allocated(kinds[n])));
    std::snprintf(buf, sizeof buf, "      \"%s\": {\"peak_bytes\": %.17g, \"allocated_bytes\": %.17g}%s\n", kinds[n].c_str(),
                  peak, allocated, n + 1 < kinds.size() ? "," : "");
    s += buf;
  }
  s += "    }\n  }\n}\n";
  return s;
}

}  // namespace strata
