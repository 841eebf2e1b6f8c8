// Regridding: flag level k, cluster the flags of every rank alike, nest, rebuild level k+1.
#include "strata/driver/regrid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <utility>

#include "strata/core/log.hpp"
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

namespace {

// Box b of a level's cells as boxes inside the level's domain: its parts beyond a periodic face
// moved by the domain's length (as often as it reaches), those beyond a non-periodic face dropped.
void fold_into_domain(const Box& b, const Box& domain, const std::array<bool, 3>& periodic, std::vector<Box>& out) {
  std::array<std::vector<std::pair<Index, Index>>, 3> spans;
  for (int d = 0; d < 3; ++d) {
    std::vector<std::pair<Index, Index>>& s = spans[static_cast<std::size_t>(d)];
    const Index n = domain.length(d);
    if (!periodic[static_cast<std::size_t>(d)] || n <= 1) {
      const Index lo = std::max(b.lo[d], domain.lo[d]), hi = std::min(b.hi[d], domain.hi[d]);
      if (lo <= hi) s.push_back({lo, hi});
      continue;
    }
    if (b.length(d) >= n) {
      s.push_back({domain.lo[d], domain.hi[d]});
      continue;
    }
    for (Index image = floor_div(b.lo[d] - domain.lo[d], n); image <= floor_div(b.hi[d] - domain.lo[d], n); ++image) {
      const Index shift = image * n;
      const Index lo = std::max(b.lo[d], domain.lo[d] + shift), hi = std::min(b.hi[d], domain.hi[d] + shift);
      if (lo <= hi) s.push_back({lo - shift, hi - shift});
    }
  }
  for (const auto& z : spans[2])
    for (const auto& y : spans[1])
      for (const auto& x : spans[0]) out.push_back(Box{{x.first, y.first, z.first}, {x.second, y.second, z.second}});
}

// The flags of a level as runs, touching only the flagged rows: the flagged cells (the {i, j, k}
// triples of flagged_cells, x fastest within each patch) grown by `buffer` cells in the active
// dimensions within `domain`, then the `boxes` (kept cells, not grown).
FlagRuns grown_flags(const std::vector<std::int64_t>& cells, const std::vector<Box>& boxes, Index buffer,
                     const Geometry& geometry, const Box& domain) {
  std::vector<FlagRuns::Run> runs;
  for (std::size_t n = 0; n < cells.size(); n += 3) {
    const Index i = cells[n], j = cells[n + 1], k = cells[n + 2];
    if (!runs.empty() && runs.back().j == j && runs.back().k == k && runs.back().hi + 1 == i)
      runs.back().hi = i;
    else
      runs.push_back({i, i, j, k});
  }
  return FlagRuns(std::move(runs)).grown(geometry.ghosts(static_cast<int>(buffer)), domain).with(boxes);
}

}  // namespace

void Regridder::Pass::forget(int level) {
  const std::size_t l = static_cast<std::size_t>(level);
  if (l < flagged.size()) flagged[l].reset();
  if (l < keep.size()) keep[l].reset();
}

std::vector<Box> Regridder::refined_boxes(Hierarchy& hierarchy, int k, const Hooks& hooks, const Comm& comm, Timers& timers,
                                          MemoryLedger& memory) {
  return refined_boxes(hierarchy, k, hooks, comm, timers, memory, nullptr);
}

std::vector<Box> Regridder::refined_boxes(Hierarchy& hierarchy, int k, const Hooks& hooks, const Comm& comm, Timers& timers,
                                          MemoryLedger& memory, Pass* pass) {
  const Geometry& geometry = hierarchy.geometry();
  Level& level = hierarchy.level(k);
  std::optional<ScopedTimer> flag_timer(std::in_place, timers, "regrid_flag");
  const IntVect ratio = hierarchy.refinement_ratio();
  const Index r = ratio[0] > 1 ? ratio[0] : (ratio[1] > 1 ? ratio[1] : ratio[2]);
  const std::array<bool, 3> periodic{geometry.active(0) && geometry.periodic(0), geometry.active(1) && geometry.periodic(1),
                                     geometry.active(2) && geometry.periodic(2)};
  // The flagged cells of level j as {i, j, k} triples, the same list on every rank. Every local
  // patch is flagged and every rank then sees every flagged cell (the clustering runs on all ranks
  // alike, so the new boxes do not depend on the decomposition).
  auto flagged_cells = [&](int j) {
    Level& lev = hierarchy.level(j);
    // The criteria read one neighbour on each side: only that layer of ghost cells is filled.
    if (criteria_.stencil() > 0) hooks.fill_ghosts(j, criteria_.stencil());
    FlagContext ctx;
    ctx.level = j;
    for (int d = 0; d < 3; ++d) {
      const std::size_t ud = static_cast<std::size_t>(d);
      ctx.active[ud] = geometry.active(d);
      ctx.dx[ud] = lev.dx(d);
      ctx.lo[ud] = geometry.lo[ud];
    }
    ctx.mean_density = mean_density_;
    ctx.root_cell_volume = 1.0;
    for (int d = 0; d < 3; ++d)
      if (geometry.active(d)) ctx.root_cell_volume *= hierarchy.level(0).dx(d);
    ctx.ratio = double(r);
    ctx.mean_particle_density = mean_particle_density_;
    // The particle criterion reads the particles' CIC density on this level's cells (ENZO's).
    const std::unique_ptr<Level> particles_on_level = hooks.particles && !criteria_.particle_overdensity.empty()
                                                          ? particle_density(hierarchy, j, *hooks.particles, comm, &memory)
                                                          : nullptr;
    std::vector<std::int64_t> mine;
    for (int p : lev.local_patches()) {
      FlagField flags(lev.box(p));
      flag_cells(lev.data(p), lev.box(p), config_, criteria_, ctx, flags,
                 particles_on_level ? &particles_on_level->data(p) : nullptr);
      const std::uint8_t* f = flags.data();
      Index at = 0;
      for_each_cell(lev.box(p), [&](Index i, Index jj, Index kk) {
        if (f[at++]) {
          mine.push_back(i);
          mine.push_back(jj);
          mine.push_back(kk);
        }
      });
    }
    return comm.all_gather(mine);
  };
  // Within one regrid (pass), each level is flagged once (see Pass).
  const bool reuse = pass && criteria_.stencil() == 0;
  if (reuse) {
    const std::size_t n = static_cast<std::size_t>(hierarchy.num_levels());
    if (pass->flagged.size() < n) pass->flagged.resize(n);
    if (pass->keep.size() < n) pass->keep.resize(n);
  }
  auto level_flags = [&](int j) -> std::vector<std::int64_t> {
    if (!reuse) return flagged_cells(j);
    std::optional<std::vector<std::int64_t>>& slot = pass->flagged[static_cast<std::size_t>(j)];
    if (!slot) slot = flagged_cells(j);
    return *slot;
  };
  const std::vector<std::int64_t> all = level_flags(k);

  // The keep: cells of level k that stay flagged so that the new level k+1 holds level k+2 with
  // the nesting zone, nest_buffer_ cells of level k+1 (the flux registers' and regrid's need):
  // ceil(nest_buffer_ / r) cells of level k around level k+2's cells coarsened to level k (plus
  // the part of a level-(k+2) block that may reach past its level-k cell), around the grown flags
  // of the existing levels k+1, k+2, ... (flagged now): the cells the levels above are about to
  // cover, since the regrid rebuilds them all next. Without them level k+1 stops where level k's
  // grown flags stop, and the zone keeps level k+2 off every level-(k+1) flag within nest_buffer_
  // cells of that edge. The keep wraps across periodic faces, as the nesting does.
  const Index block_fine = std::max<Index>(1, blocking_ / r);  // level k+2's blocks in level-(k+1) cells
  const Index zone = (nest_buffer_ + std::max<Index>(0, block_fine - r) + r - 1) / r;
  const IntVect reach = geometry.ghosts(static_cast<int>(zone));
  std::vector<Box> keep;
  // The finer levels' flags, from the finest that can have a finer level down to k+1: level j's
  // grown flags, with what level j needs to hold for the levels above it, coarsened to level j-1
  // and grown by the zone (so the new level k+1 holds what levels k+2, k+3, ... are about to
  // cover, each with its nesting zone). The old level k+1 is flagged only when its ghost fill can
  // run: when the criteria read no ghost cells, or when level k, already rebuilt, still holds what
  // the fill reads (the old levels above k+1 nest in their old parents): ceil(s / r) + 1 cells of
  // level k beyond each box for a fill of width s, from level k's interior or the s-deep ghost
  // layer flagged_cells(k) has just filled.
  const Index s = criteria_.stencil();
  const bool fine_flags = k + 1 < hierarchy.num_levels() && k + 2 <= max_level_ &&
                          (s == 0 || hierarchy.properly_nested(k + 1, std::max<Index>(0, (s + r - 1) / r + 1 - s)));
  std::vector<Box> need;  // in level j's index space, inside its domain
  const int top = std::min(hierarchy.num_levels() - 1, max_level_ - 1);
  if (reuse && pass->top != top) {
    for (auto& kept : pass->keep) kept.reset();
    pass->top = top;
  }
  for (int j = top; fine_flags && j > k; --j) {
    if (reuse && pass->keep[static_cast<std::size_t>(j)]) {
      need = *pass->keep[static_cast<std::size_t>(j)];
      continue;
    }
    const Box fine_domain = hierarchy.level(j).domain();
    const std::vector<std::int64_t> fine = level_flags(j);
    if (fine.empty() && need.empty()) {
      if (reuse) pass->keep[static_cast<std::size_t>(j)] = need;  // (empty)
      continue;
    }
    const FlagRuns coarse = grown_flags(fine, need, flag_buffer_, geometry, fine_domain).coarsened(ratio);
    // One box per run of marked cells along x (z, then y, then x), grown by the zone, in level j-1.
    need.clear();
    const Box coarse_domain = hierarchy.level(j - 1).domain();
    for (const FlagRuns::Run& run : coarse.runs())
      fold_into_domain(Box{{run.lo, run.j, run.k}, {run.hi, run.j, run.k}}.grown(reach), coarse_domain, periodic, need);
    if (reuse) pass->keep[static_cast<std::size_t>(j)] = need;
  }
  keep.insert(keep.end(), need.begin(), need.end());
  // Without the finer levels' flags, the existing level k+2's boxes stand for them.
  if (!fine_flags && k + 2 < hierarchy.num_levels()) {
    IntVect r2;
    for (int d = 0; d < 3; ++d) r2[d] = ratio[d] * ratio[d];
    for (const Box& b : hierarchy.level(k + 2).boxes())
      fold_into_domain(b.coarsened(r2).grown(reach), level.domain(), periodic, keep);
  }
  if (all.empty() && keep.empty()) return {};
  FlagRuns flags = grown_flags(all, keep, flag_buffer_, geometry, level.domain());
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
  const Index blocking = std::max<Index>(1, blocking_ / r);
  ClusterOptions opt;
  opt.domain = level.domain();
  opt.efficiency = efficiency_;
  opt.blocking = blocking;
  opt.max_size = std::max<Index>(blocking, max_patch_ / r);
  std::vector<Box> boxes = cluster_flags(flags, opt);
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
  Pass pass;
  for (int k = base; k < max_level_ && k < hierarchy.num_levels(); ++k) {
    std::vector<Box> boxes = refined_boxes(hierarchy, k, hooks, comm, timers, memory, &pass);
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
    pass.forget(k + 1);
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
  // Every refined level keeps the nesting zone: the ghost refill after a level's step fills only
  // as deep as its finer levels' fills then read (level_step).
  for (int l = base + 1; l < num_levels(); ++l)
    if (!hierarchy_->properly_nested(l, regridder_.nest_buffer()))
      throw std::logic_error(log::format("regrid: level ", l, " is not nested ", regridder_.nest_buffer(),
                                         " parent cell(s) deep after the regrid of level ", base));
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
