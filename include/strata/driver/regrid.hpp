// Regridding (flag -> cluster -> rebuild) of the levels above a base level, apart from the level
// advance (as AMReX's AmrCore from the level's own advance): the refinement criteria flag level k's
// cells, every rank clusters all flags alike (so the new boxes do not depend on the decomposition),
// the boxes are nested in level k, and level k+1 is rebuilt from the old one and its parent. What
// a regrid needs of the run besides the hierarchy (its ghost fill and inflow boundary, the
// particles) is handed in per call; what a changed hierarchy means for the run's other state (flux
// registers, the gravity levels, the level clock) the caller rebuilds from the answer.
#pragma once

#include <functional>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "strata/core/memory.hpp"
#include "strata/core/params.hpp"
#include "strata/core/timer.hpp"
#include "strata/driver/refine.hpp"
#include "strata/hydro/hydro.hpp"
#include "strata/mesh/cluster.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/mesh/level.hpp"
#include "strata/parallel/comm.hpp"
#include "strata/particles/particles.hpp"

namespace strata {

// The particles' CIC density on level k's patches (a scratch level of one field, no ghosts, its
// bytes under "particles.density_scratch"): what the particle overdensity criterion and its mean read.
std::unique_ptr<Level> particle_density(const Hierarchy& hierarchy, int k, const Particles& particles, const Comm& comm,
                                        MemoryLedger* memory);

class Regridder {
 public:
  // What a regrid reads of the run besides the hierarchy (called once per level regridded).
  struct Hooks {
    std::function<void(int level, Index width)> fill_ghosts;  // level's ghost cells within width
    std::function<InflowFill(int parent)> coarse_inflow;      // the parent's inflow boundary at its time
    std::function<void(int level)> level_added;               // a new finest level was made
    const Particles* particles = nullptr;                     // the particle criterion's mass
  };

  Regridder() = default;
  // The [amr] and [mesh] keys (throws InputError for AMR without a criterion); ghost_width is the
  // hydro ghost width the nesting keeps inside the parent.
  Regridder(const Params& params, const hydro::HydroConfig& config, bool cosmology, Index ghost_width);

  int max_level() const { return max_level_; }
  // The nesting zone every refined level keeps inside its parent, in parent cells.
  Index nest_buffer() const { return nest_buffer_; }
  // Whether a level that has taken `steps` steps rebuilds its finer levels now.
  bool due(long long steps) const { return steps % interval_ == 0; }
  long long regrids() const { return regrids_; }  // regrids that changed the hierarchy
  void set_regrids(long long n) { regrids_ = n; }

  // The means of the overdensity criteria: the gas's from its mass over the box, the particles'
  // from their deposit onto the root, summed per patch in patch order (the same bits on any number
  // of ranks, and so are the flags that compare against it).
  void measure_means(const Hierarchy& hierarchy, double gas_mass, const Particles* particles, const Comm& comm,
                     MemoryLedger* memory);
  double mean_density() const { return mean_density_; }
  double mean_particle_density() const { return mean_particle_density_; }
  void set_means(double gas, double particles) {
    mean_density_ = gas;
    mean_particle_density_ = particles;
  }

  // The new level-(k+1) boxes from level k's flags (empty: no level k+1).
  std::vector<Box> refined_boxes(Hierarchy& hierarchy, int k, const Hooks& hooks, const Comm& comm, Timers& timers,
                                 MemoryLedger& memory);
  // Rebuilds levels base+1 ... (up to amr.max_level) from the flags; a level whose boxes came out
  // the same is kept. Returns whether any level changed (then counted in regrids()).
  bool regrid(Hierarchy& hierarchy, int base, const Hooks& hooks, const Comm& comm, Timers& timers, MemoryLedger& memory);

 private:
  int max_level_ = 0;
  long long interval_ = 4;
  Index flag_buffer_ = 2;
  Index nest_buffer_ = 3;
  Index blocking_ = 1, max_patch_ = 1;  // mesh.blocking_factor and mesh.max_patch_size of the finer levels
  double efficiency_ = 0.7;
  RefineCriteria criteria_;
  hydro::HydroConfig config_;
  double mean_density_ = 1.0;
  double mean_particle_density_ = 1.0;  // the particle overdensity criterion's mean (total mass / volume)
  long long regrids_ = 0;
  // Per level k, the input of its last clustering (the grown flags, as runs, and level k's boxes,
  // which the nesting reads) and the boxes it gave: a regrid whose flags did not change reuses them.
  struct ClusterMemo {
    bool valid = false;
    FlagRuns flags;
    std::vector<Box> parent_boxes, boxes;
  };
  std::vector<ClusterMemo> cluster_memo_;

  // What one regrid computes once per level for every level it regrids, when the criteria read no
  // ghost cells (then level j's flags depend on level j's data alone, which the rebuilds of the
  // levels below it leave as they are): each level's flagged cells, and the keep of level j (what
  // levels j, j+1, ... need of level j-1, in its index space), which is a function of the flags of
  // levels j and above. Rebuilding level l forgets level l's entries.
  struct Pass {
    std::vector<std::optional<std::vector<std::int64_t>>> flagged;  // per level
    std::vector<std::optional<std::vector<Box>>> keep;               // per level j >= 1
    int top = -1;  // the finest level the keeps start from
    void forget(int level);
  };
  std::vector<Box> refined_boxes(Hierarchy& hierarchy, int k, const Hooks& hooks, const Comm& comm, Timers& timers,
                                 MemoryLedger& memory, Pass* pass);
};

}  // namespace strata
