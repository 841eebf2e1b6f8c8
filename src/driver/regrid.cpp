// Regridding: flag level k, cluster the flags of every rank alike, nest, rebuild level k+1.
#include "strata/driver/regrid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <utility>

#include "strata/core/sum.hpp"
#include "strata/driver/simulation.hpp"
#include "strata/gravity/deposit.hpp"

namespace strata {

std::unique_ptr<Level> particle_density(const Hierarchy& hierarchy, int k, const Particles& particles, const Comm& comm,
                                        MemoryLedger* memory) {
  const Level& level = hierarchy.level(k);
  auto density = std::make_unique<Level>(hierarchy.geometry(), k, level.ratio_to_root(), level.boxes(), level.owner(),
                                         IntVect{0, 0, 0},
                                         std::vector<FieldInfo>{{"particle_density", -1, "particles.density_scratch"}}, comm,
                                         memory);
  gravity::deposit(*density, 0, particles, gravity::DepositKernel::CIC, gravity::DepositMode::Replace);
  return density;
}

Regridder::Regridder(const Params& params, const hydro::HydroConfig& config, bool cosmology, Index ghost_width)
    : config_(config) {
  max_level_ = static_cast<int>(params.get_int("amr.max_level"));
  interval_ = params.get_int("amr.regrid_interval");
  flag_buffer_ = params.get_int("amr.flag_buffer");
  efficiency_ = params.get_real("amr.efficiency");
  criteria_ = refine_criteria_from(params);
  if (cosmology) criteria_.gravitational_constant = 0.25 / std::acos(-1.0);  // 4πG = 1
  if (max_level_ > 0 && !criteria_.any())
    params.fail("amr.max_level", "AMR needs at least one refinement criterion under [amr.criteria]");
  blocking_ = params.get_int("mesh.blocking_factor");
  max_patch_ = params.get_int("mesh.max_patch_size");
  // The nesting zone, in parent cells around each fine box (Hierarchy::properly_nested): one cell,
  // since the coarse cells across every coarse-fine face must be the parent's (the flux registers
  // correct them) and a new fine cell's slope stencil must be parent interior (Hierarchy::regrid
  // reads only interior cells). The coarse-fine ghost fill needs no more: the coarse cells under a
  // fine level's ghost zones and their slope stencil, ceil(ghost_width / ratio) + 1 parent cells,
  // may be the parent's ghost cells, ghost_width deep. (A narrower parent ghost layer than that
  // would need ceil(ghost_width / ratio) + 1 − ghost_width more.)
  const Index ratio = params.get_int("amr.refinement_ratio");
  nest_buffer_ = std::max<Index>(1, (ghost_width + ratio - 1) / ratio + 1 - ghost_width);
}

void Regridder::measure_means(const Hierarchy& hierarchy, double gas_mass, const Particles* particles, const Comm& comm,
                              MemoryLedger* memory) {
  const Geometry& geometry = hierarchy.geometry();
  double volume = 1.0;
  for (int d = 0; d < 3; ++d)
    if (geometry.active(d)) volume *= geometry.hi[static_cast<std::size_t>(d)] - geometry.lo[static_cast<std::size_t>(d)];
  mean_density_ = gas_mass / volume;
  if (!particles) return;
  const std::unique_ptr<Level> density = particle_density(hierarchy, 0, *particles, comm, memory);
  const Level& scratch = *density;
  const Level& root = hierarchy.level(0);
  std::vector<double> per(static_cast<std::size_t>(scratch.num_patches()), 0.0);
  for (int p : scratch.local_patches()) {
    CompensatedSum sum;
    const FieldSet& w = scratch.data(p);
    for_each_cell(w.interior(), [&](Index i, Index j, Index k) { sum.add(w(0, i, j, k)); });
    per[static_cast<std::size_t>(p)] = sum.value() * root.dx(0) * root.dx(1) * root.dx(2);
  }
  comm.gather_per_patch(per, scratch.owner());
  CompensatedSum total;
  for (double m : per) total.add(m);
  mean_particle_density_ = total.value() / volume;
}

std::vector<Box> Regridder::refined_boxes(Hierarchy& hierarchy, int k, const Hooks& hooks, const Comm& comm, Timers& timers,
                                          MemoryLedger& memory) {
  const Geometry& geometry = hierarchy.geometry();
  Level& level = hierarchy.level(k);
  std::optional<ScopedTimer> flag_timer(std::in_place, timers, "regrid_flag");
  // The criteria read one neighbour on each side: only that layer of ghost cells is filled.
  if (criteria_.stencil() > 0) hooks.fill_ghosts(k, criteria_.stencil());
  const IntVect ratio = hierarchy.refinement_ratio();
  // Flag every local patch; every rank then sees every flagged cell (the clustering runs on all
  // ranks alike, so the new boxes do not depend on the decomposition).
  FlagContext ctx;
  ctx.level = k;
  for (int d = 0; d < 3; ++d) {
    const std::size_t ud = static_cast<std::size_t>(d);
    ctx.active[ud] = geometry.active(d);
    ctx.dx[ud] = level.dx(d);
    ctx.lo[ud] = geometry.lo[ud];
  }
  ctx.mean_density = mean_density_;
  ctx.root_cell_volume = 1.0;
  for (int d = 0; d < 3; ++d)
    if (geometry.active(d)) ctx.root_cell_volume *= hierarchy.level(0).dx(d);
  ctx.ratio = double(ratio[0] > 1 ? ratio[0] : (ratio[1] > 1 ? ratio[1] : ratio[2]));
  ctx.mean_particle_density = mean_particle_density_;
  // The particle criterion reads the particles' CIC density on this level's cells (ENZO's).
  const std::unique_ptr<Level> particles_on_level = hooks.particles && !criteria_.particle_overdensity.empty()
                                                        ? particle_density(hierarchy, k, *hooks.particles, comm, &memory)
                                                        : nullptr;
  std::vector<std::int64_t> mine;
  for (int p : level.local_patches()) {
    FlagField flags(level.box(p));
    flag_cells(level.data(p), level.box(p), config_, criteria_, ctx, flags,
               particles_on_level ? &particles_on_level->data(p) : nullptr);
    const std::uint8_t* f = flags.data();
    Index at = 0;
    for_each_cell(level.box(p), [&](Index i, Index j, Index kk) {
      if (f[at++]) {
        mine.push_back(i);
        mine.push_back(j);
        mine.push_back(kk);
      }
    });
  }
  const std::vector<std::int64_t> all = comm.all_gather(mine);
  // Cells under the existing level k+2 stay flagged (grown by the nesting buffer), so that the
  // finer levels keep nesting in the new level k+1.
  std::vector<Box> keep;
  if (k + 2 < hierarchy.num_levels()) {
    IntVect r2;
    for (int d = 0; d < 3; ++d) r2[d] = ratio[d] * ratio[d];
    for (const Box& b : hierarchy.level(k + 2).boxes())
      keep.push_back(intersect(b.coarsened(r2).grown(geometry.ghosts(static_cast<int>(nest_buffer_))), level.domain()));
  }
  if (all.empty() && keep.empty()) return {};
  Box bound;
  bool first = true;
  auto extend = [&](const Box& b) {
    if (first) {
      bound = b;
      first = false;
      return;
    }
    for (int d = 0; d < 3; ++d) {
      bound.lo[d] = std::min(bound.lo[d], b.lo[d]);
      bound.hi[d] = std::max(bound.hi[d], b.hi[d]);
    }
  };
  for (std::size_t n = 0; n < all.size(); n += 3) extend(Box{{all[n], all[n + 1], all[n + 2]}, {all[n], all[n + 1], all[n + 2]}});
  for (const Box& b : keep) extend(b);
  const IntVect buffer = geometry.ghosts(static_cast<int>(flag_buffer_));
  FlagField flags(intersect(bound.grown(buffer), level.domain()));
  for (std::size_t n = 0; n < all.size(); n += 3) flags.set(all[n], all[n + 1], all[n + 2]);
  flags.grow(flag_buffer_, level.domain());
  for (const Box& b : keep) flags.set(b);
  flag_timer.reset();

  // The boxes are a function of the flags and of level k's boxes (the nesting) alone: when
  // neither changed since the last clustering of this level, its boxes are the answer.
  const std::size_t uk = static_cast<std::size_t>(k);
  if (cluster_memo_.size() <= uk) cluster_memo_.resize(uk + 1);
  ClusterMemo& memo = cluster_memo_[uk];
  if (memo.valid && memo.flags == flags && memo.parent_boxes == level.boxes()) {
    timers.add("regrid_reuse", 0.0);
    return memo.boxes;
  }
  ScopedTimer cluster_timer(timers, "regrid_cluster");
  // Cluster in level k's index space with the blocking factor of level k+1 coarsened, so that the
  // refined boxes are multiples of mesh.blocking_factor and at most mesh.max_patch_size.
  const Index r = ratio[0] > 1 ? ratio[0] : (ratio[1] > 1 ? ratio[1] : ratio[2]);
  const Index blocking = std::max<Index>(1, blocking_ / r);
  ClusterOptions opt;
  opt.domain = level.domain();
  opt.efficiency = efficiency_;
  opt.blocking = blocking;
  opt.max_size = std::max<Index>(blocking, max_patch_ / r);
  std::vector<Box> boxes = cluster_flags(flags, opt);
  const std::array<bool, 3> periodic{geometry.active(0) && geometry.periodic(0), geometry.active(1) && geometry.periodic(1),
                                     geometry.active(2) && geometry.periodic(2)};
  if (k > 0) boxes = enforce_nesting(std::move(boxes), level.boxes(), nest_buffer_, level.domain(), blocking, periodic);
  for (Box& b : boxes) b = b.refined(ratio);
  memo.valid = true;
  memo.flags = std::move(flags);
  memo.parent_boxes = level.boxes();
  memo.boxes = boxes;
  std::size_t bytes = 0;
  for (const ClusterMemo& m : cluster_memo_)
    bytes += m.flags.bytes() + (m.parent_boxes.capacity() + m.boxes.capacity()) * sizeof(Box);
  memory.set("amr.cluster_memo", bytes);
  return boxes;
}

bool Regridder::regrid(Hierarchy& hierarchy, int base, const Hooks& hooks, const Comm& comm, Timers& timers,
                       MemoryLedger& memory) {
  bool changed = false;
  for (int k = base; k < max_level_ && k < hierarchy.num_levels(); ++k) {
    std::vector<Box> boxes = refined_boxes(hierarchy, k, hooks, comm, timers, memory);
    if (boxes.empty()) {
      if (k + 1 < hierarchy.num_levels()) {
        hierarchy.truncate(k + 1);
        changed = true;
      }
      break;
    }
    // Skip the rebuild when the level would come out the same.
    if (k + 1 < hierarchy.num_levels() && boxes == hierarchy.level(k + 1).boxes()) continue;
    const InflowFill coarse = hooks.coarse_inflow ? hooks.coarse_inflow(k) : InflowFill{};
    const bool added = k + 1 == hierarchy.num_levels();
    {
      ScopedTimer rebuild(timers, "regrid_rebuild");
      hierarchy.regrid(k + 1, std::move(boxes), coarse);
    }
    if (added && hooks.level_added) hooks.level_added(k + 1);
    changed = true;
  }
  if (changed) ++regrids_;
  return changed;
}

// ---- The Simulation's regrid ----------------------------------------------------------------------

void Simulation::regrid(int base) {
  ScopedTimer t(timers_, "regrid");
  const bool changed = regridder_.regrid(*hierarchy_, base, regrid_hooks(), comm_, timers_, memory_);
  clock_.fit(static_cast<std::size_t>(num_levels()));
  if (changed) {
    // What lives on the levels' boxes besides their fields; a register holds the sums of its
    // coarse level's current step, so only those of changed levels are rebuilt.
    ScopedTimer rebuild(timers_, "regrid_rebuild");
    rebuild_registers(base + 1);
    if (gravity_) sync_gravity_levels(base + 1);
  }
}

Regridder::Hooks Simulation::regrid_hooks() {
  Regridder::Hooks hooks;
  hooks.fill_ghosts = [this](int k, Index width) { fill_level_ghosts(k, width); };
  // A new level's parent may itself be new: the clock has its entry from level_added.
  if (problem_->has_inflow()) hooks.coarse_inflow = [this](int k) { return parent_inflow(k, clock_.time(k)); };
  hooks.level_added = [this](int l) { clock_.add_level(clock_.time(l - 1)); };
  hooks.particles = particles_.get();
  return hooks;
}

}  // namespace strata
