// Skipping what a problem does not need, measured: every problem file runs a few cycles, and
// every operator its pipeline says it skips was called zero times and every kind of array it
// does not need was never allocated (the ledger of allocated bytes per kind, which the
// allocation sites keep); a uniform grid holds one level; unused dimensions carry no ghost zones
// (counted in bytes) and no sweeps; only the fields the problem uses are allocated; cosmology runs
// the expansion operators and nothing else does; the particles-only problems hold no gas.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "not_run.hpp"
#include "run_problem.hpp"
#include "strata/core/error.hpp"
#include "strata/driver/pipeline.hpp"

using namespace strata;

namespace {
std::vector<std::string> problem_files() {
  std::vector<std::string> files;
  for (const char* group : {"hydro", "gravity", "cosmology"})
    for (const auto& entry : std::filesystem::directory_iterator(test::problem_path(std::string("problems/") + group)))
      if (entry.path().extension() == ".toml")
        files.push_back(std::string("problems/") + group + "/" + entry.path().filename().string());
  std::sort(files.begin(), files.end());
  return files;
}

// Overrides that keep a few cycles of the cosmological boxes cheap: a 16^3 root and at most one
// refined level (the operators they compose stay the same).
std::vector<std::string> cheap(const std::string& file) {
  std::vector<std::string> sets = {"time.max_cycles=2"};
  const std::string name = std::filesystem::path(file).stem().string();
  if (file.find("cosmology/") == std::string::npos || name == "zeldovich" || name == "adiabatic_expansion") return sets;
  sets.push_back("domain.root_dims=[16,16,16]");
  sets.push_back("mesh.max_patch_size=16");
  if (name != "dm_only64") sets.push_back("amr.max_level=1");
  return sets;
}

// The reference file a gadget_ic problem reads, resolved as the generator resolves it (relative to
// the parameter file); empty when the problem reads none.
std::string reference_file(const std::string& file) {
  const Params params = load_parameters(test::problem_path(file), {});
  if (params.get_string("problem.name") != "gadget_ic") return "";
  std::filesystem::path p = params.get_string("problem.gadget_ic.file");
  if (p.is_relative()) p = std::filesystem::path(test::problem_path(file)).parent_path() / p;
  return p.string();
}

// The bytes of the ghost zones of every local patch of `level`, `width` cells deep along the active
// dimensions only (fields × (grown − interior) cells).
std::size_t ghost_bytes(const Level& level, Index width) {
  IntVect g{0, 0, 0};
  for (int d = 0; d < 3; ++d)
    if (level.geometry().active(d)) g[d] = width;
  std::size_t n = 0;
  for (int p : level.local_patches()) {
    const Box grown = level.box(p).grown(g);
    n += static_cast<std::size_t>(grown.cells() - level.box(p).cells());
  }
  return n * static_cast<std::size_t>(level.num_fields()) * sizeof(double);
}
}  // namespace

TEST(Pipeline, GivenEveryProblemFile_WhenRunForTwoCycles_ThenWhatItSkipsIsNeverCalledNorAllocated) {
  const auto files = problem_files();
  ASSERT_GE(files.size(), 38u);
  int particles_only = 0;
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const std::string reference = reference_file(file);
    if (!reference.empty() && !test::require_input(reference)) continue;  // failed, or not run when opted out
    auto sim = test::run_problem(file, cheap(file), "pipeline");
    const Params& params = sim->params();
    const Pipeline pipeline = describe_pipeline(params);
    const bool stepped = sim->cycle() > 0;  // (point_mass is a static solve: no cycle)
    for (const std::string& op : pipeline.idle) EXPECT_EQ(sim->timers().calls(op), 0) << op;
    const MemoryLedger& memory = sim->memory();
    for (const std::string& kind : pipeline.unallocated) EXPECT_EQ(memory.allocated(kind), 0u) << kind;
    // Every kind the run filed is one the profile and the table report.
    for (const auto& [kind, k] : memory.kinds())
      EXPECT_NE(std::find(memory_kinds().begin(), memory_kinds().end(), kind), memory_kinds().end()) << kind;

    const bool hydro = params.get_bool("hydro.enabled");
    EXPECT_EQ(sim->hydro_enabled(), hydro);
    const bool amr = params.get_int("amr.max_level") > 0;
    if (!amr) {
      EXPECT_EQ(sim->num_levels(), 1);
    }
    if (hydro) {
      // Sweeps along the active dimensions only, each in every level step.
      const long long steps = sim->timers().calls("hydro_sweeps");
      EXPECT_EQ(steps > 0, stepped);
      const char* sweep[3] = {"hydro_sweep_x", "hydro_sweep_y", "hydro_sweep_z"};
      for (int d = 0; d < 3; ++d) EXPECT_EQ(sim->timers().calls(sweep[d]), sim->geometry().active(d) ? steps : 0) << sweep[d];
      EXPECT_GT(memory.allocated("hydro.state"), 0u);
      EXPECT_EQ(memory.allocated("hydro.dual_energy") > 0, params.get_bool("hydro.dual_energy"));
      EXPECT_EQ(memory.allocated("hydro.scalars") > 0, !sim->problem().scalars().empty());
      if (sim->num_levels() > 1) {
        EXPECT_GT(memory.allocated("hydro.flux_registers"), 0u);
      }
      if (!amr) {
        // A uniform grid allocates its state and ghost zones once, to the byte: the ghost zones lie
        // along the active dimensions only.
        const Level& root = sim->root();
        EXPECT_EQ(memory.allocated("hydro.state"),
                  static_cast<std::size_t>(root.local_cells()) * 5 * sizeof(double));
        EXPECT_EQ(memory.allocated("hydro.ghosts"), ghost_bytes(root, sim->hierarchy().ghost_width()));
      }
    } else {
      // Particles only: no gas at all.
      ++particles_only;
      EXPECT_EQ(sim->timers().calls("hydro_sweeps"), 0);
      EXPECT_EQ(sim->hierarchy().num_fields(), 0);
      for (const std::string& kind : memory_kinds())
        if (kind.rfind("hydro.", 0) == 0) {
          EXPECT_EQ(memory.allocated(kind), 0u) << kind;
        }
      EXPECT_TRUE(stepped);
      EXPECT_GT(sim->timers().calls("particle_kick"), 0);
    }
    // Expansion operators exactly in the cosmological runs.
    if (params.get_bool("cosmology.enabled")) {
      EXPECT_TRUE(stepped);
      EXPECT_GT(sim->timers().calls("expansion_background"), 0);
      if (hydro) {
        EXPECT_GT(sim->timers().calls("expansion"), 0);
      }
    } else {
      EXPECT_EQ(sim->timers().calls("expansion_background"), 0);
      EXPECT_EQ(sim->timers().calls("expansion"), 0);
    }
    // No ghost zones along unused dimensions, on any level.
    for (int l = 0; l < sim->num_levels(); ++l)
      for (int d = 0; d < 3; ++d)
        if (!sim->geometry().active(d)) {
          EXPECT_EQ(sim->hierarchy().level(l).ghosts()[d], 0);
        }
    // Only the fields in use: ρ, ρv (3), E, then ρe with dual energy and the problem's scalars.
    if (hydro) {
      const int expected = 5 + (params.get_bool("hydro.dual_energy") ? 1 : 0) + static_cast<int>(sim->problem().scalars().size());
      EXPECT_EQ(sim->hierarchy().num_fields(), expected);
    }
    // Gravity and particle arrays exist only with those physics.
    if (!params.get_bool("gravity.enabled")) {
      EXPECT_EQ(sim->gravity_level(0), nullptr);
    }
    if (!params.get_bool("particles.enabled")) {
      EXPECT_EQ(sim->particles(), nullptr);
    }
    // The profile JSON carries the same counts and bytes.
    const std::string json = profile_json(*sim);
    for (const std::string& op : pipeline.idle) EXPECT_NE(json.find("\"" + op + "\": {\"calls\": 0,"), std::string::npos) << op;
    for (const std::string& kind : pipeline.unallocated)
      EXPECT_NE(json.find("\"" + kind + "\": {\"peak_bytes\": 0, \"allocated_bytes\": 0}"), std::string::npos) << kind;
  }
  // two_body and dm_only64 run without gas.
  EXPECT_GE(particles_only, 2);
}

TEST(Pipeline, GivenTheParticlesOnlyProblems_ThenTheirFilesDisableTheGas) {
  for (const char* file : {"problems/gravity/two_body.toml", "problems/cosmology/dm_only64.toml"}) {
    SCOPED_TRACE(file);
    const Params params = load_parameters(test::problem_path(file), {});
    EXPECT_FALSE(params.get_bool("hydro.enabled"));
    const Pipeline pipeline = describe_pipeline(params);
    for (const char* op : {"hydro_sweeps", "hydro_sweep_x", "hydro_sweep_y", "hydro_sweep_z", "ghost_fill"})
      EXPECT_NE(std::find(pipeline.idle.begin(), pipeline.idle.end(), op), pipeline.idle.end()) << op;
  }
}

TEST(Pipeline, GivenHydroDisabled_WhenAnythingNeedsTheGas_ThenTheParametersAreRejected) {
  const std::string file = "problems/gravity/two_body.toml";
  auto rejects = [&](const std::vector<std::string>& sets, const std::string& key) {
    try {
      load_parameters(test::problem_path(file), sets);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << "accepted hydro.enabled = false with " << sets.back();
  };
  rejects({"hydro.enabled=false", "gravity.gas=true"}, "hydro.enabled");
  rejects({"hydro.enabled=false", "particles.enabled=false", "gravity.gas=true"}, "hydro.enabled");
  rejects({"hydro.enabled=false", "hydro.dual_energy=true"}, "hydro.dual_energy");
  rejects({"hydro.enabled=false", "hydro.reconstruction=\"plm\""}, "hydro.reconstruction");
  rejects({"hydro.enabled=false", "time.cfl=0.5"}, "time.cfl");
  rejects({"hydro.enabled=false", "amr.max_level=1", "amr.criteria.overdensity.particles=[2.0]"}, "hydro.enabled");
  // The same file with the gas on is valid (the gas is then evolved, decoupled).
  EXPECT_NO_THROW(load_parameters(test::problem_path(file), {"hydro.enabled=true"}));
}
