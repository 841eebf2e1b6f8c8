// The AMR hierarchy container and the coarse-fine ghost fill: sibling copies, limited linear
// interpolation in space and time from the parent, physical faces (Berger & Colella 1989, JCP 82, 64).
#include "strata/mesh/hierarchy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "strata/mesh/interlevel.hpp"
#include "strata/parallel/distribution.hpp"

namespace strata {

namespace {

std::size_t at(int n) { return static_cast<std::size_t>(n); }

std::string level_name(int l) { return "level " + std::to_string(l); }


// The domain extended without bound across periodic faces (outside it: across a non-periodic face).
Box periodic_extension(const Geometry& geometry, const Box& domain) {
  Box ext = domain;
  for (int d = 0; d < 3; ++d)
    if (geometry.active(d) && geometry.periodic(d)) {
      ext.lo[d] -= Index{1} << 40;
      ext.hi[d] += Index{1} << 40;
    }
  return ext;
}

// One cell in each refined dimension: the slope stencil of prolong.
IntVect slope_stencil(const IntVect& ratio) {
  return {ratio[0] > 1 ? 1 : 0, ratio[1] > 1 ? 1 : 0, ratio[2] > 1 ? 1 : 0};
}

Box bounding_box(const Box& a, const Box& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  Box r;
  for (int d = 0; d < 3; ++d) {
    r.lo[d] = std::min(a.lo[d], b.lo[d]);
    r.hi[d] = std::max(a.hi[d], b.hi[d]);
  }
  return r;
}

// The regions of one fine patch gathered into groups that prolong takes in one call (the slopes
// of the bounding box of a group's coarse cells computed once), greedily, in order: a region joins
// the group whose bounding box grows least when the group's cost does not rise above the two
// apart. The cost of a call is the coarse cells its passes read (the bounding box of the coarse
// cells grown by the slope stencil) plus a fixed part per call. Reorders `regions` so that each
// group is contiguous and returns the end of each group.
std::vector<std::size_t> group_regions(std::vector<Box>& regions, const IntVect& ratio, const IntVect& stencil) {
  constexpr Index per_call = 16;  // the fixed work of a call, in coarse cells
  struct Group {
    Box cells;  // the bounding box of the coarse cells and their stencil
    std::vector<Box> members;
  };
  std::vector<Group> groups;
  for (const Box& region : regions) {
    const Box cells = region.coarsened(ratio).grown(stencil);
    std::size_t best = groups.size();
    Index best_saving = -1;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const Index joined = bounding_box(groups[g].cells, cells).cells();
      const Index saving = groups[g].cells.cells() + cells.cells() + per_call - joined;
      if (saving >= 0 && saving > best_saving) {
        best = g;
        best_saving = saving;
      }
    }
    if (best == groups.size()) {
      groups.push_back({cells, {region}});
    } else {
      groups[best].cells = bounding_box(groups[best].cells, cells);
      groups[best].members.push_back(region);
    }
  }
  std::vector<std::size_t> ends;
  regions.clear();
  for (const Group& g : groups) {
    regions.insert(regions.end(), g.members.begin(), g.members.end());
    ends.push_back(regions.size());
  }
  return ends;
}

// Stand-in for the inflow state of a gathered coarse buffer when the caller gives none: the
// nearest inside cell (zero gradient), which sets the normal slope of the edge cells to zero.
void nearest_inside(FieldSet& data, int dim, int side, const Box& region) {
  const Index edge = side == 0 ? region.hi[dim] + 1 : region.lo[dim] - 1;
  for (int f = 0; f < data.num_fields(); ++f)
    for_each_cell(region, [&](Index i, Index j, Index k) {
      IntVect from{i, j, k};
      from[dim] = edge;
      data(f, i, j, k) = data(f, from[0], from[1], from[2]);
    });
}

}  // namespace

// ---- construction -------------------------------------------------------------------------------

Hierarchy::Hierarchy(const Geometry& geometry, Index refinement_ratio, std::vector<FieldInfo> fields, Index ghost_width,
                     std::vector<Box> root_boxes, const Comm& comm, MemoryLedger* ledger)
    : geometry_(geometry), fields_(std::move(fields)), ghost_width_(ghost_width), comm_(comm), ledger_(ledger) {
  if (refinement_ratio != 2 && refinement_ratio != 4)
    throw std::invalid_argument("Hierarchy: refinement ratio must be 2 or 4");
  if (ghost_width < 0) throw std::invalid_argument("Hierarchy: negative ghost width");
  for (int d = 0; d < 3; ++d) ratio_[d] = geometry_.active(d) ? refinement_ratio : 1;
  set_level(0, make_level(0, std::move(root_boxes)));
}

Level& Hierarchy::level(int l) {
  check_level(l, "level");
  return *levels_[at(l)];
}
const Level& Hierarchy::level(int l) const {
  check_level(l, "level");
  return *levels_[at(l)];
}

void Hierarchy::check_level(int l, const char* who) const {
  if (l < 0 || l >= num_levels())
    throw std::invalid_argument(std::string("Hierarchy::") + who + ": no " + level_name(l));
}

IntVect Hierarchy::ratio_to_root(int l) const {
  if (l < 0) throw std::invalid_argument("Hierarchy::ratio_to_root: negative level");
  IntVect r{1, 1, 1};
  for (int n = 0; n < l; ++n)
    for (int d = 0; d < 3; ++d) r[d] *= ratio_[d];
  return r;
}

void Hierarchy::check_boxes(int l, const std::vector<Box>& boxes) const {
  const Box domain = geometry_.domain_box(ratio_to_root(l));
  const std::string who = "Hierarchy: " + level_name(l) + ": ";
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    if (boxes[b].empty()) throw std::invalid_argument(who + "empty box");
    if (!domain.contains(boxes[b])) throw std::invalid_argument(who + "box outside the domain");
    if (l > 0 && !aligned_to_ratio(boxes[b], ratio_))
      throw std::invalid_argument(who + "box not aligned to whole parent cells");
    for (std::size_t c = 0; c < b; ++c)
      if (boxes[b].intersects(boxes[c])) throw std::invalid_argument(who + "boxes overlap");
  }
  if (l == 0) {
    Index cells = 0;
    for (const Box& b : boxes) cells += b.cells();
    if (cells != domain.cells()) throw std::invalid_argument(who + "root boxes do not tile the domain");
  }
}

std::unique_ptr<Level> Hierarchy::make_level(int l, std::vector<Box> boxes) const {
  if (l < 0) throw std::invalid_argument("Hierarchy::make_level: negative level");
  check_boxes(l, boxes);
  // Work per root step: the cells, times the level's ratio^l sub-steps. Within one level this is a
  // common factor (each level is balanced on its own, as the W-cycle runs one level at a time);
  // it keeps the weights comparable should levels ever be distributed together.
  const IntVect r = ratio_to_root(l);
  const double steps = double(std::max({r[0], r[1], r[2]}));
  std::vector<double> weights;
  weights.reserve(boxes.size());
  for (const Box& b : boxes) weights.push_back(double(b.cells()) * steps);
  std::vector<int> owner = distribute(boxes, weights, comm_.size());
  return std::make_unique<Level>(geometry_, l, r, std::move(boxes), std::move(owner), ghosts(), fields_, comm_, ledger_);
}

void Hierarchy::set_level(int l, std::unique_ptr<Level> level) {
  if (l < 0 || l > num_levels())
    throw std::invalid_argument("Hierarchy::set_level: " + level_name(l) + " would leave a gap");
  if (!level) throw std::invalid_argument("Hierarchy::set_level: no level");
  if (level->index() != l || !(level->ratio_to_root() == ratio_to_root(l)))
    throw std::invalid_argument("Hierarchy::set_level: the level was built for another index");
  if (!(level->ghosts() == ghosts()) || level->num_fields() != num_fields())
    throw std::invalid_argument("Hierarchy::set_level: the level has other ghosts or fields");
  for (int f = 0; f < num_fields(); ++f) {
    const FieldInfo& a = level->fields()[at(f)];
    const FieldInfo& b = fields_[at(f)];
    if (a.name != b.name || a.vector_component != b.vector_component)
      throw std::invalid_argument("Hierarchy::set_level: the level has other fields");
  }
  if (!level->comm().same_as(comm_))
    throw std::invalid_argument("Hierarchy::set_level: the level has another communicator");
  check_boxes(l, level->boxes());

  if (l == num_levels()) {
    levels_.push_back(std::move(level));
    old_.emplace_back();
    old_memory_.emplace_back();
    old_valid_.push_back(false);
    plans_.emplace_back();
    thin_plans_.emplace_back();
    thin_ghosts_.emplace_back();
  } else {
    levels_[at(l)] = std::move(level);
    old_[at(l)].clear();
    old_memory_[at(l)].clear();
    old_valid_[at(l)] = false;
  }
  // The plan of level l reads levels l-1 and l; that of l+1 reads l.
  plans_[at(l)].reset();
  thin_plans_[at(l)].reset();
  if (l + 1 < num_levels()) {
    plans_[at(l + 1)].reset();
    thin_plans_[at(l + 1)].reset();
  }
}

void Hierarchy::truncate(int num_levels) {
  if (num_levels < 1) throw std::invalid_argument("Hierarchy::truncate: the root level stays");
  if (num_levels >= this->num_levels()) return;
  levels_.resize(at(num_levels));
  old_.resize(at(num_levels));
  old_memory_.resize(at(num_levels));
  old_valid_.resize(at(num_levels));
  plans_.resize(at(num_levels));
  thin_plans_.resize(at(num_levels));
  thin_ghosts_.resize(at(num_levels));
}

// ---- nesting ------------------------------------------------------------------------------------

bool Hierarchy::properly_nested(int l, Index buffer) const {
  check_level(l, "properly_nested");
  if (buffer < 0) throw std::invalid_argument("Hierarchy::properly_nested: negative buffer");
  if (l == 0) return true;
  const Level& coarse = level(l - 1);
  const Box& domain = coarse.domain();
  const Box ext = periodic_extension(geometry_, domain);
  const IntVect reach = geometry_.ghosts(static_cast<int>(buffer));
  for (const Box& fine_box : level(l).boxes()) {
    // The cells that must be covered: the grown coarsened box, without those beyond non-periodic
    // faces, then each periodic image folded back into the domain.
    const Box need = intersect(fine_box.coarsened(ratio_).grown(reach), ext);
    Index lo_image[3], hi_image[3];
    for (int d = 0; d < 3; ++d) {
      lo_image[d] = floor_div(need.lo[d] - domain.lo[d], domain.length(d));
      hi_image[d] = floor_div(need.hi[d] - domain.lo[d], domain.length(d));
    }
    for (Index kz = lo_image[2]; kz <= hi_image[2]; ++kz)
      for (Index ky = lo_image[1]; ky <= hi_image[1]; ++ky)
        for (Index kx = lo_image[0]; kx <= hi_image[0]; ++kx) {
          const IntVect shift{kx * domain.length(0), ky * domain.length(1), kz * domain.length(2)};
          const Box piece = intersect(need, domain.shifted(shift));
          if (piece.empty()) continue;
          if (!subtract_boxes(piece.shifted(IntVect{0, 0, 0} - shift), coarse.boxes()).empty()) return false;
        }
  }
  return true;
}

std::size_t Hierarchy::metadata_bytes_per_patch() {
  // Every rank holds, for every patch of every level (Level): its box (6 × int64 = 48 bytes), its
  // owner rank (int, 4 bytes) and its data slot on this rank (int, 4 bytes, -1 if remote): 56
  // bytes per patch. The hierarchy adds nothing per patch: old states are held for local patches
  // only and found through Level::local_patches (sorted), and the cached copy plans (the Level's
  // and the coarse-fine ones here) keep only the copies with an end on this rank. A million
  // patches thus cost 56 MB on every rank; the plan builds are O(patches²) box tests per level.
  return sizeof(Box) + sizeof(int) + sizeof(int);
}

// ---- old state ----------------------------------------------------------------------------------

int Hierarchy::local_slot(const Level& level, int patch) {
  const std::vector<int>& local = level.local_patches();
  const auto it = std::lower_bound(local.begin(), local.end(), patch);
  return (it != local.end() && *it == patch) ? static_cast<int>(it - local.begin()) : -1;
}

std::vector<Box> Hierarchy::old_state_reads(int l) const {
  // The sources of the full plan's copies. A narrower fill reads a subset of them: its uncovered ghost
  // cells are among the full fill's, and each coarse cell comes from the same patch and ghost layer,
  // chosen by the same rule (build_plan).
  const Level& lev = level(l);
  std::vector<Box> need(lev.local_patches().size());
  for (const CopyOp& op : plans_[at(l + 1)]->ops) {
    const int slot = local_slot(lev, op.src);
    if (slot >= 0) need[at(slot)] = bounding_box(need[at(slot)], op.region.shifted(IntVect{0, 0, 0} - op.shift));
  }
  return need;
}

namespace {
// The old state of a patch (interior `box`) that holds the cells `need` (inside the patch's grown box):
// a layout whose interior is the patch's interior cells among them (what the driver's old-state
// sources act on, as on the whole patch's interior before) and whose ghost layers reach the rest,
// which lies in the patch's ghost zones. Needed ghost cells only take the nearest interior layer along.
ArrayLayout old_state_layout(const Box& box, const Box& need) {
  Box inner;
  for (int d = 0; d < 3; ++d) {
    inner.lo[d] = std::max(need.lo[d], box.lo[d]);
    inner.hi[d] = std::min(need.hi[d], box.hi[d]);
    if (inner.lo[d] > inner.hi[d]) inner.lo[d] = inner.hi[d] = need.hi[d] < box.lo[d] ? box.lo[d] : box.hi[d];
  }
  IntVect g{0, 0, 0};
  for (int d = 0; d < 3; ++d) g[d] = std::max(inner.lo[d] - need.lo[d], need.hi[d] - inner.hi[d]);
  return ArrayLayout(inner, g);
}
}  // namespace

void Hierarchy::save_old_state(int l) {
  check_level(l, "save_old_state");
  Level& lev = level(l);
  std::vector<FieldSet>& old = old_[at(l)];
  const std::vector<int>& local = lev.local_patches();
  std::vector<MemoryClaim>& memory = old_memory_[at(l)];
  old.resize(local.size());
  memory.resize(local.size());
  const std::string kind = fields_.empty() ? std::string() : fields_.front().kind;
  const std::string group = kind.empty() ? "unlabelled" : kind.substr(0, kind.find('.'));
  // With a finer level, the cells its ghost fills read (its coarse-fine plan, built here when its
  // first fill has not yet); without one, every cell.
  const bool child = l + 1 < num_levels();
  if (child && !plans_[at(l + 1)]) plans_[at(l + 1)] = std::make_unique<CoarseFinePlan>(build_plan(level(l + 1), lev, false, {}));
  const std::vector<Box> need = child ? old_state_reads(l) : std::vector<Box>{};
  for (std::size_t s = 0; s < local.size(); ++s) {
    const FieldSet& now = lev.data(local[s]);
    if (child && need[s].empty()) {
      if (!old[s].grown().empty()) {
        old[s] = FieldSet();
        memory[s] = MemoryClaim();
      }
      continue;
    }
    const ArrayLayout layout = child ? old_state_layout(lev.box(local[s]), need[s]) : now.layout();
    if (!(old[s].interior() == layout.interior && old[s].grown() == layout.grown && old[s].num_fields() == now.num_fields())) {
      old[s] = FieldSet(layout.interior, layout.ghosts, now.num_fields());
      memory[s] = MemoryClaim(ledger_);
      claim_fields(memory[s], old[s], fields_, group + ".old_state");
    }
    if (old[s].grown() == now.grown()) {
      std::copy(now.raw().begin(), now.raw().end(), old[s].raw().begin());  // keep the allocation
      continue;
    }
    const Box& g = old[s].grown();
    const Index n = g.length(0);
    for (int f = 0; f < now.num_fields(); ++f)
      for (Index k = g.lo[2]; k <= g.hi[2]; ++k)
        for (Index j = g.lo[1]; j <= g.hi[1]; ++j) {
          const double* from = now.field(f) + now.layout().index(g.lo[0], j, k);
          std::copy(from, from + n, old[s].field(f) + old[s].layout().index(g.lo[0], j, k));
        }
  }
  old_valid_[at(l)] = true;
}

void Hierarchy::release_old_state(int l) {
  check_level(l, "release_old_state");
  old_[at(l)].clear();
  old_memory_[at(l)].clear();
  old_valid_[at(l)] = false;
}

bool Hierarchy::has_old_state(int l) const {
  check_level(l, "has_old_state");
  return old_valid_[at(l)];
}

FieldSet& Hierarchy::old_data(int l, int patch) {
  return const_cast<FieldSet&>(static_cast<const Hierarchy&>(*this).old_data(l, patch));
}

const FieldSet& Hierarchy::old_data(int l, int patch) const {
  check_level(l, "old_data");
  if (!old_valid_[at(l)]) throw std::logic_error("Hierarchy::old_data: no saved state of " + level_name(l));
  const int slot = local_slot(level(l), patch);
  if (slot < 0) throw std::invalid_argument("Hierarchy::old_data: patch not held on this rank");
  return old_[at(l)][at(slot)];
}

// ---- coarse-fine ghost fill ---------------------------------------------------------------------

Hierarchy::CoarseFinePlan Hierarchy::build_plan(const Level& fine, const Level& coarse, bool interior,
                                                const std::vector<Box>& keep, const IntVect* ghosts) const {
  const int l = fine.index();
  const IntVect g = ghosts ? *ghosts : fine.ghosts();
  const IntVect stencil = slope_stencil(ratio_);
  const IntVect coarse_ghosts = coarse.ghosts();
  const std::vector<IntVect> fine_shifts = periodic_shifts(geometry_, fine.domain());
  const std::vector<IntVect> coarse_shifts = periodic_shifts(geometry_, coarse.domain());
  const Box fine_ext = periodic_extension(geometry_, fine.domain());
  const Box coarse_ext = periodic_extension(geometry_, coarse.domain());
  const int me = comm_.rank();

  CoarseFinePlan plan;
  plan.gather_box.resize(fine.local_patches().size());
  plan.regions.resize(fine.local_patches().size());
  plan.groups.resize(fine.local_patches().size());
  const BoxIndex keep_index(interior ? keep : std::vector<Box>{});
  for (int p = 0; p < fine.num_patches(); ++p) {
    std::vector<Box> regions;
    if (interior) {
      std::vector<Box> kept;
      for (int q : keep_index.query(fine.box(p))) kept.push_back(keep[static_cast<std::size_t>(q)]);
      regions = subtract_boxes(fine.box(p), kept);  // the cells no old patch of the level holds
    } else {
      // The ghost cells no sibling (nor an image of one, nor of the patch itself) covers, inside the
      // domain or across a periodic face. Every rank computes them for every patch, since the owners
      // of the coarse data need the copies too.
      const Box grown = fine.box(p).grown(g);
      std::vector<Box> images;
      for (const IntVect& shift : fine_shifts) images.push_back(grown.shifted(IntVect{0, 0, 0} - shift));
      std::vector<int> near;
      fine.box_index().query_any(images, near);
      std::vector<Box> siblings;
      for (int q : near)
        for (const IntVect& shift : fine_shifts) {
          const Box image = fine.box(q).shifted(shift);
          if (image.intersects(grown)) siblings.push_back(image);
        }
      regions = subtract_boxes(intersect(grown, fine_ext), siblings);
    }
    if (regions.empty()) continue;

    // The coarse cells they need (their coarse cells and slope stencils), as disjoint boxes.
    std::vector<Box> need;
    Box gather;
    for (const Box& region : regions) {
      const Box cells = region.coarsened(ratio_).grown(stencil);
      gather = bounding_box(gather, cells);
      const std::vector<Box> fresh = subtract_boxes(cells, need);
      need.insert(need.end(), fresh.begin(), fresh.end());
    }
    const bool fine_here = fine.owner()[at(p)] == me;
    for (const Box& cells : need) {
      // Those beyond a non-periodic face get the coarse physical-boundary rule; the rest are
      // interior cells of coarse patches or of their periodic images, always first.
      const Box inside = intersect(cells, coarse_ext);
      std::vector<Box> found;
      std::vector<Box> images;
      for (const IntVect& shift : coarse_shifts) images.push_back(inside.shifted(IntVect{0, 0, 0} - shift));
      std::vector<int> near;
      coarse.box_index().query_any(images, near);
      for (int q : near) {
        const bool here = fine_here || coarse.owner()[at(q)] == me;
        for (const IntVect& shift : coarse_shifts) {
          const Box region = intersect(inside, coarse.box(q).shifted(shift));
          if (region.empty()) continue;
          found.push_back(region);
          if (here) plan.ops.push_back({q, p, region, shift});
        }
      }
      std::vector<Box> rest = subtract_boxes(inside, found);
      if (!rest.empty() && !interior) {
        // A ghost fill may read the rest from the coarse patches' ghost cells (filled from their
        // own siblings and parent): each cell from the shallowest ghost layer that holds it (a
        // patch's image may hold a cell deep in its ghost zone that another holds in its first
        // layer), at equal depth the lowest-numbered patch and image first, so that every rank
        // picks the same source cell (rank independence) and a fill of width w reads no coarse
        // ghost deeper than ceil(w / ratio) + 1 − b, b the nesting buffer.
        std::vector<Box> reach;
        for (const Box& r : rest)
          for (const IntVect& shift : coarse_shifts) reach.push_back(r.grown(coarse_ghosts).shifted(IntVect{0, 0, 0} - shift));
        std::vector<int> holders;
        coarse.box_index().query_any(reach, holders);  // ascending
        const Index deepest = std::max({coarse_ghosts[0], coarse_ghosts[1], coarse_ghosts[2]});
        for (Index depth = 1; depth <= deepest && !rest.empty(); ++depth) {
          IntVect layer;
          for (int d = 0; d < 3; ++d) layer[d] = std::min(coarse_ghosts[d], depth);
          for (int q : holders) {
            if (rest.empty()) break;
            const bool here = fine_here || coarse.owner()[at(q)] == me;
            for (const IntVect& shift : coarse_shifts) {
              const Box held = coarse.box(q).grown(layer).shifted(shift);
              std::vector<Box> taken;
              for (const Box& r : rest) {
                const Box region = intersect(r, held);
                if (region.empty()) continue;
                taken.push_back(region);
                if (here) plan.ops.push_back({q, p, region, shift});
              }
              if (taken.empty()) continue;
              std::vector<Box> left;
              for (const Box& r : rest) {
                const std::vector<Box> pieces = subtract_boxes(r, taken);
                left.insert(left.end(), pieces.begin(), pieces.end());
              }
              rest = std::move(left);
            }
          }
        }
      }
      if (!rest.empty())
        throw std::logic_error("Hierarchy::" + std::string(interior ? "regrid: " : "fill_ghosts: ") + level_name(l) +
                               " is not properly nested in " + level_name(l - 1) + " (coarse cells under its " +
                               (interior ? "new cells" : "ghost zones") + " are missing)");
    }
    if (fine_here) {
      const int slot = local_slot(fine, p);
      plan.gather_box[at(slot)] = gather;
      plan.groups[at(slot)] = group_regions(regions, ratio_, stencil);
      plan.regions[at(slot)] = std::move(regions);
    }
  }
  return plan;
}

void Hierarchy::fill_ghosts(int l, double alpha, const InflowFill& inflow, const InflowFill& coarse_inflow) {
  fill_ghosts(l, alpha, std::numeric_limits<Index>::max(), inflow, coarse_inflow);
}

void Hierarchy::fill_ghosts(int l, double alpha, Index width, const InflowFill& inflow, const InflowFill& coarse_inflow) {
  check_level(l, "fill_ghosts");
  Level& fine = level(l);
  if (l > 0) {
    // (b) from the parent; a narrower fill has its own plan, and its ghost cells get what the full
    // fill gives them (sibling values, or the interpolation, cell by cell, of the same coarse
    // cells and slopes).
    const IntVect g = fine.ghosts_within(width);
    const bool whole = g == fine.ghosts();
    std::unique_ptr<CoarseFinePlan>& plan = whole ? plans_[at(l)] : thin_plans_[at(l)];
    if (!plan || (!whole && !(thin_ghosts_[at(l)] == g))) {
      plan = std::make_unique<CoarseFinePlan>(build_plan(fine, level(l - 1), false, {}, &g));
      if (!whole) thin_ghosts_[at(l)] = g;
    }
    interpolate_from_parent(*plan, fine, alpha, coarse_inflow, [&](int p) -> FieldSet& { return fine.data(p); });
  }
  // (a) sibling copies, then (c) physical faces.
  fine.fill_ghosts(inflow, width);
}

void Hierarchy::interpolate_from_parent(const CoarseFinePlan& plan, const Level& fine, double alpha,
                                        const InflowFill& coarse_inflow,
                                        const std::function<FieldSet&(int patch)>& target_of) {
  const int l = fine.index();
  if (!(alpha >= 0.0 && alpha <= 1.0))
    throw std::invalid_argument("Hierarchy::fill_ghosts: time fraction outside [0, 1]");
  const bool use_new = alpha != 0.0;
  const bool use_old = alpha != 1.0;
  if (use_old && !old_valid_[at(l - 1)])
    throw std::logic_error("Hierarchy::fill_ghosts: " + level_name(l - 1) +
                           " has no old state (save_old_state at the start of its step)");
  Level& coarse = level(l - 1);
  const int nf = num_fields();

  // Gather the coarse cells, new state as patches [0, nc) → [0, nfine), old state as
  // [nc, 2nc) → [nfine, 2nfine), in one exchange (one message per peer).
  const int nc = coarse.num_patches();
  const int nfine = fine.num_patches();
  const std::size_t nlocal = fine.local_patches().size();
  std::vector<FieldSet> gathered_new(use_new ? nlocal : 0), gathered_old(use_old ? nlocal : 0);
  for (std::size_t s = 0; s < nlocal; ++s) {
    if (plan.gather_box[s].empty()) continue;
    if (use_new) gathered_new[s] = FieldSet(plan.gather_box[s], {0, 0, 0}, nf);
    if (use_old) gathered_old[s] = FieldSet(plan.gather_box[s], {0, 0, 0}, nf);
  }
  std::vector<CopyOp> ops;
  ops.reserve(plan.ops.size() * (use_new && use_old ? 2 : 1));
  if (use_new) ops.insert(ops.end(), plan.ops.begin(), plan.ops.end());
  if (use_old)
    for (CopyOp op : plan.ops) {
      op.src += nc;
      op.dst += nfine;
      ops.push_back(op);
    }
  std::vector<int> src_owner = coarse.owner(), dst_owner = fine.owner();
  src_owner.insert(src_owner.end(), coarse.owner().begin(), coarse.owner().end());
  dst_owner.insert(dst_owner.end(), fine.owner().begin(), fine.owner().end());
  std::vector<FieldSet>& coarse_old = old_[at(l - 1)];
  if (use_old)
    for (const CopyOp& op : plan.ops) {
      // The old state holds only the cells the finer level's fills read when it was saved.
      const int slot = local_slot(coarse, op.src);
      if (slot >= 0 && !coarse_old[at(slot)].grown().contains(op.region.shifted(IntVect{0, 0, 0} - op.shift)))
        throw std::logic_error("Hierarchy::fill_ghosts: the old state of " + level_name(l - 1) + " was saved for another " +
                               level_name(l) + " (save_old_state after the finer level changes)");
    }
  const PatchLookup src_local = [&](int q) -> FieldSet* {
    const int patch = q < nc ? q : q - nc;
    const int slot = local_slot(coarse, patch);
    if (slot < 0) return nullptr;
    return q < nc ? &coarse.data(patch) : &coarse_old[at(slot)];
  };
  const PatchLookup dst_local = [&](int p) -> FieldSet* {
    const int slot = local_slot(fine, p < nfine ? p : p - nfine);
    if (slot < 0) return nullptr;
    return p < nfine ? &gathered_new[at(slot)] : &gathered_old[at(slot)];
  };
  exchange(ops, src_owner, src_local, dst_owner, dst_local, 0, nf, comm_);

  // Interpolate in time, complete the slope stencils beyond physical faces, interpolate in space.
  const InflowFill& stencil_inflow = coarse_inflow ? coarse_inflow : InflowFill(nearest_inside);
  const std::vector<int>& local = fine.local_patches();
  FieldSet between;
  for (std::size_t s = 0; s < nlocal; ++s) {
    const Box& box = plan.gather_box[s];
    if (box.empty()) continue;
    FieldSet* source = nullptr;
    if (use_new && use_old) {
      if (!(between.grown() == box)) between = FieldSet(box, {0, 0, 0}, nf);
      interpolate_time(gathered_old[s], gathered_new[s], alpha, between, box);
      source = &between;
    } else {
      source = use_new ? &gathered_new[s] : &gathered_old[s];
    }
    coarse.fill_physical_boundaries(*source, stencil_inflow);
    FieldSet& target = target_of(local[s]);
    // Each group of regions in one call (the same values as region by region), then the check of
    // each region as before (it writes only the region's fine cells and reads the coarse ones).
    const std::vector<Box>& regions = plan.regions[s];
    std::size_t first = 0;
    for (const std::size_t end : plan.groups[s]) {
      prolong(*source, target, regions.data() + first, end - first, ratio_, 0, nf);
      first = end;
    }
    if (prolong_fix_)
      for (const Box& region : regions) prolong_fix_(*source, target, region, ratio_);
  }
}

void Hierarchy::regrid(int l, std::vector<Box> boxes, const InflowFill& coarse_inflow) {
  if (l < 1 || l > num_levels())
    throw std::invalid_argument("Hierarchy::regrid: " + level_name(l) + " has no parent in the hierarchy");
  std::unique_ptr<Level> fresh = make_level(l, std::move(boxes));
  // From the parent (its current state) only the cells the old level does not hold; then the old
  // level's cells.
  const std::vector<Box> none;
  const CoarseFinePlan plan = build_plan(*fresh, level(l - 1), true, l < num_levels() ? level(l).boxes() : none);
  Level& target = *fresh;
  interpolate_from_parent(plan, target, 1.0, coarse_inflow, [&](int p) -> FieldSet& { return target.data(p); });
  if (l < num_levels()) {
    Level& old = level(l);
    // A patch that keeps its box and its rank takes the old arrays as they are (no copy).
    std::vector<bool> reused(at(target.num_patches()), false);
    for (int p : target.local_patches())
      for (int q : old.local_patches())
        if (old.box(q) == target.box(p)) {
          std::swap(target.data(p), old.data(q));
          reused[at(p)] = true;
        }
    std::vector<CopyOp> ops;
    const int me = comm_.rank();
    std::vector<int> near;
    for (int p = 0; p < target.num_patches(); ++p) {
      old.box_index().query(target.box(p), near);
      for (int q : near) {
        if (target.owner()[at(p)] != me && old.owner()[at(q)] != me) continue;
        if (reused[at(p)]) continue;  // local on both ends, so only this rank drops the copy
        const Box overlap = intersect(target.box(p), old.box(q));
        if (!overlap.empty()) ops.push_back({q, p, overlap, IntVect{0, 0, 0}});
      }
    }
    Level& old_mut = level(l);
    const PatchLookup src_local = [&](int q) -> FieldSet* { return old_mut.is_local(q) ? &old_mut.data(q) : nullptr; };
    const PatchLookup dst_local = [&](int p) -> FieldSet* { return target.is_local(p) ? &target.data(p) : nullptr; };
    exchange(ops, old.owner(), src_local, target.owner(), dst_local, 0, num_fields(), comm_);
  }
  set_level(l, std::move(fresh));
}

void Hierarchy::restrict_to_parent(int l) {
  check_level(l, "restrict_to_parent");
  if (l == 0) throw std::invalid_argument("Hierarchy::restrict_to_parent: the root level has no parent");
  average_down(level(l), level(l - 1), 0, num_fields());
}

}  // namespace strata
