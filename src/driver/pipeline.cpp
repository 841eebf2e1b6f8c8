// The operator pipeline of a run, from its parameters, and the profile of a finished run.
#include "strata/driver/pipeline.hpp"

#include <cstdio>

#include "strata/driver/simulation.hpp"

namespace strata {

const std::vector<std::string>& known_operators() {
  static const std::vector<std::string> ops = {
      "initialise",    "timestep",       "ghost_fill",     "hydro_sweeps",  "floors",         "gravity_deposit",
      "gravity_setup", "gravity_poisson", "gravity_accel", "gravity_source", "expansion", "particle_kick", "particle_drift", "particle_migrate",
      "particle_accel", "restriction",    "reflux",         "regrid",        "state_check",    "output",
      "checkpoint",     "restart"};
  return ops;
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
  p.runs.push_back("hydro: " + params.get_string("hydro.reconstruction") + "+" + params.get_string("hydro.riemann") +
                   " sweeps along " + axes + ", one ghost fill per step");
  if (!flat.empty())
    p.skips.push_back("dimensionality " + std::to_string(dimensionality) + ": no " + flat +
                      " sweeps, no ghost zones or loops along " + flat);
  if (params.get_bool("hydro.dual_energy")) p.runs.push_back("dual energy: ρe evolved beside E (one more field)");
  else p.skips.push_back("dual energy: off — no ρe field");
  if (params.get_real("hydro.density_floor") > 0 || params.get_real("hydro.pressure_floor") > 0)
    p.runs.push_back("floors: density/pressure floors after each step (counted)");
  else p.skips.push_back("floors: off — no floor pass");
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
                     " steps of a level, coarse-fine interpolation, restriction, refluxing");
  } else {
    p.skips.push_back("AMR: off — no flagging, clustering or regridding, no inter-level interpolation, restriction "
                      "or refluxing, no flux capture");
    p.idle.insert(p.idle.end(), {"restriction", "reflux", "regrid", "gravity_setup"});
  }
  const bool gravity = params.get_bool("gravity.enabled");
  const bool particles = params.get_bool("particles.enabled");
  if (gravity) {
    const bool gas = params.get_bool("gravity.gas");
    const bool pm = params.get_string("gravity.green_function") == "deconvolved";
    p.runs.push_back("gravity: " + params.get_string("gravity.boundary") + " FFT Poisson solve on the root level" +
                     (pm ? " (particle-mesh Green's function, the kernel's window divided out)" : "") +
                     (max_level > 0 ? ", hypre multigrid on refined levels" : "") + ", accelerations of order " +
                     std::to_string(params.get_int("gravity.gradient_order")) +
                     (gas ? ", gas sources (half kicks around the sweeps)" : "; the gas neither gravitates nor feels gravity"));
    if (!gas) p.idle.push_back("gravity_source");
  } else {
    p.skips.push_back("gravity: off — no deposit, no Poisson solve, no potential or acceleration arrays");
    p.idle.insert(p.idle.end(), {"gravity_deposit", "gravity_poisson", "gravity_accel", "gravity_source"});
    if (max_level > 0) p.idle.push_back("gravity_setup");  // (a uniform grid has it idle already)
  }
  if (particles) {
    p.runs.push_back("particles: " + params.get_string("particles.deposit") +
                     " deposit and interpolation, kick-drift-kick, migration to the finest patch's rank");
  } else {
    p.skips.push_back("particles: none — no particle arrays, push or migration");
    p.idle.insert(p.idle.end(), {"particle_kick", "particle_drift", "particle_migrate", "particle_accel"});
  }
  if (params.get_bool("cosmology.enabled")) {
    p.runs.push_back("cosmology: a(t) from the Friedmann equation, 1/a on fluxes, drift and forces, expansion sources "
                     "(half steps around the sweeps), particle drag, Poisson source over a, step limit da/a <= " +
                     std::to_string(params.get_real("cosmology.max_expansion")));
  } else {
    p.skips.push_back("cosmology: off — no expansion terms (a = 1)");
    p.idle.push_back("expansion");
  }
  if (params.get_int("output.checkpoint_interval") > 0 || params.get_real("output.checkpoint_minutes") > 0)
    p.runs.push_back("checkpoints: every " + std::to_string(params.get_int("output.checkpoint_interval")) +
                     " cycles / " + std::to_string(params.get_real("output.checkpoint_minutes")) + " minutes");
  if (!(params.get_real("hydro.density_floor") > 0 || params.get_real("hydro.pressure_floor") > 0))
    p.idle.push_back("floors");
  return p;
}

std::string profile_json(const Simulation& sim) {
  const Comm& comm = Comm::world();
  std::string s = "{\n  \"problem\": \"" + sim.params().get_string("problem.name") + "\",\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "  \"ranks\": %d,\n  \"cycles\": %lld,\n  \"levels\": %d,\n  \"cell_updates\": %.17g,\n",
                comm.size(), sim.cycle(), sim.num_levels(), sim.cell_updates());
  s += buf;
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
  s += "  }\n}\n";
  return s;
}

}  // namespace strata
