// The AMR hierarchy: the levels of patches, each level's state at the start of its step, nesting,
// and the coarse-fine ghost fill by limited linear interpolation in space and time (Berger & Colella 1989).
#pragma once

// Level 0 tiles the domain; level l > 0 is refined by `ratio` per active dimension with respect to
// level l-1 (its boxes are in its own index space and aligned to whole level-(l-1) cells). Like
// the rest of the mesh, the hierarchy treats every field as a conserved cell average and knows
// nothing of what the fields are.
//
// Time levels, in the W-cycle (DESIGN.md §3): at the start of a step of level l, after its ghost
// fill, the driver calls save_old_state(l); level l's data then advance to the end of the step.
// While level l+1 sub-cycles towards that time, fill_ghosts(l+1, alpha) interpolates level l at
// alpha = (t_fine − t_old) / (t_new − t_old) between old_data (alpha = 0) and data (alpha = 1).
// That fill may read level l's ghost cells (see fill_ghosts (b)): old_data's are those of the fill
// the state was saved after (t_old), and data's must be filled again at t_new before level l+1 is
// filled at alpha > 0 (a step changes the interior only, or leaves its ghost cells part-advanced).

#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"
#include "strata/mesh/geometry.hpp"
#include "strata/mesh/level.hpp"
#include "strata/parallel/comm.hpp"
#include "strata/parallel/exchange.hpp"

namespace strata {

class Hierarchy {
 public:
  // A hierarchy with only the root level, whose patches are `root_boxes` (they must tile the
  // domain; see tile_box) distributed over the ranks of `comm`. `refinement_ratio` is 2 or 4 and
  // applies to the active dimensions; every level has `ghost_width` ghost cells in them.
  Hierarchy(const Geometry& geometry, Index refinement_ratio, std::vector<FieldInfo> fields, Index ghost_width,
            std::vector<Box> root_boxes, const Comm& comm = Comm::world(), MemoryLedger* ledger = nullptr);
  // With a ledger, every level's arrays claim their bytes there (claim_fields) and the old states
  // theirs under "<group>.old_state" (the group of the first field's kind).
  MemoryLedger* ledger() const { return ledger_; }

  const Geometry& geometry() const { return geometry_; }
  const IntVect& refinement_ratio() const { return ratio_; }  // between consecutive levels
  const std::vector<FieldInfo>& fields() const { return fields_; }
  int num_fields() const { return static_cast<int>(fields_.size()); }
  Index ghost_width() const { return ghost_width_; }
  IntVect ghosts() const { return geometry_.ghosts(static_cast<int>(ghost_width_)); }
  const Comm& comm() const { return comm_; }

  int num_levels() const { return static_cast<int>(levels_.size()); }
  Level& level(int l);
  const Level& level(int l) const;
  // ratio^l in the active dimensions, 1 in the unused ones.
  IntVect ratio_to_root(int l) const;

  // A level-l Level on `boxes` (level l's index space), distributed over the ranks along the
  // space-filling curve with weights cells × ratio^l (the level's cells times its steps per root
  // step: the work of the W-cycle). Throws std::invalid_argument unless the boxes are non-empty,
  // disjoint, inside the level's domain and (l > 0) aligned to whole parent cells. Data are zero.
  std::unique_ptr<Level> make_level(int l, std::vector<Box> boxes) const;
  // Install `level` as level l (0 <= l <= num_levels(): replace, or append at the top). The level
  // must have this hierarchy's geometry, fields, ghosts and ratio_to_root(l); level 0 must tile the
  // domain. Replacing level l discards its old state and the cached coarse-fine plans of l and l+1.
  // Nesting is not checked here (see properly_nested).
  void set_level(int l, std::unique_ptr<Level> level);
  // Keep levels [0, num_levels) and drop the finer ones (num_levels >= 1).
  void truncate(int num_levels);

  // True when every box of level l, coarsened to level l-1 and grown by `buffer` cells in the
  // active dimensions, lies in the union of level l-1's boxes — equivalently, inside that union
  // shrunk by `buffer` — where cells outside the domain across a non-periodic face count as
  // covered and cells across a periodic face count through their periodic image. Level 0 is
  // nested by construction. The ghost fill of level l reads the coarse cells under its ghost zones
  // and their slope stencil, ceil(ghost_width / ratio) + 1 cells of level l-1 beyond each box, from
  // level l-1's interior or its ghost cells (ghost_width deep), so it needs buffer >=
  // ceil(ghost_width / ratio) + 1 − ghost_width (0 for every ghost width >= 1 and ratio 2 or 4);
  // regrid's new cells read only interior cells and need buffer >= 1 (slope stencil), as do the
  // flux registers (the coarse cells across coarse-fine faces must be level l-1's).
  bool properly_nested(int l, Index buffer) const;

  // Bytes of metadata each rank holds per patch of the hierarchy, whichever rank owns the patch
  // (everything else — data, old copies, copy plans — exists only for local patches and the copies
  // that touch them). See the definition for the figure.
  static std::size_t metadata_bytes_per_patch();

  // ---- old state (the level's state at the start of its step) ---------------------------------
  // Copy into the old state of every local patch of level l the cells the ghost fills of level
  // l+1 read (fill_ghosts (b): the coarse cells under its uncovered ghost cells and their slope
  // stencil, interior or ghost cells of the patch), or, when level l has no finer level, all its
  // interior and ghost cells. The copy is a FieldSet over the bounding box of those cells: its
  // interior is the patch's interior cells in that box, its ghost layers reach the needed ghost
  // cells of the patch (where no interior cell is needed, it takes the nearest interior layer
  // along); a patch none of whose cells is read keeps an empty FieldSet. Level l+1 must then stay
  // as it is until its fills at time fractions < 1 are done (a fill from an old state saved for
  // another level l+1 throws std::logic_error). Builds level l+1's coarse-fine plan if not yet.
  void save_old_state(int l);
  // Give the old state of level l back (has_old_state is false until the next save): what the
  // driver does once level l+1 has caught up with level l, so no old state outlives its step.
  void release_old_state(int l);
  bool has_old_state(int l) const;
  // The old state of local patch `patch` of level l (see save_old_state for which cells it holds);
  // throws std::logic_error before save_old_state (or after set_level replaced the level) and
  // std::invalid_argument for a patch not held here.
  FieldSet& old_data(int l, int patch);
  const FieldSet& old_data(int l, int patch) const;

  // ---- ghost fill and restriction -------------------------------------------------------------
  // Collective. Level 0: Level::fill_ghosts (same-level copies with periodic images, then
  // physical faces). Level l > 0, every field:
  //  (a) ghost cells covered by a sibling patch (or a periodic image of one, or of the patch
  //      itself) get the sibling's values;
  //  (b) every other ghost cell inside the domain or a periodic image of it gets conservative,
  //      limited, linear interpolation (prolong) from level l-1 at time fraction alpha ∈ [0, 1]
  //      between old_data(l-1) and data(l-1) (interpolate_time). The coarse interior cells under
  //      those ghosts and their one-cell slope stencil are gathered (periodic images included)
  //      onto the fine patch's rank through the two-set exchange; stencil cells outside the domain
  //      across a non-periodic face get level l-1's physical-boundary rule at that time —
  //      `coarse_inflow` across inflow faces, or, when it is empty, the nearest inside value.
  //      Interior coarse cells are read wherever a patch of level l-1 (or a periodic image of one)
  //      holds them; any other needed coarse cell inside the domain (or a periodic image of it) is
  //      read from the ghost cells of the lowest-numbered level-(l-1) patch (and image) whose
  //      ghost zone holds it — the same choice on every rank. Those ghost cells must then be
  //      filled (fill_ghosts(l-1), as deep as read: a fill of width w of level l, w <= ghost
  //      width, reads at most ceil(w / ratio) + 1 − b of them, b the nesting buffer) at the two
  //      times: old_data(l-1)'s as saved (t_old), data(l-1)'s at t_new whenever alpha > 0 (the
  //      caller refills them after level l-1's step, before level l sub-cycles). Nothing checks
  //      their time. alpha = 1 needs no old state of level l-1, alpha = 0 reads only the old state;
  //  (c) ghost cells outside the domain across non-periodic faces: the physical boundaries as on
  //      the root (after (a) and (b), from which they mirror or copy), `inflow` across inflow faces.
  // (a) and (b) write disjoint cells, so (b) runs first and Level::fill_ghosts then does (a), (c).
  // The copy plans of (b) are built at the first fill after a change of level l or l-1 and kept.
  // Throws std::logic_error when level l is not nested deeply enough for (b) (a needed coarse cell
  // in neither the interior nor the ghost zones of level l-1).
  void fill_ghosts(int l, double alpha, const InflowFill& inflow = {}, const InflowFill& coarse_inflow = {});
  // The same for the ghost cells within `width` cells of each patch only (Level::fill_ghosts with
  // a width): what a one-cell stencil needs, for instance the refinement criteria's.
  void fill_ghosts(int l, double alpha, Index width, const InflowFill& inflow = {}, const InflowFill& coarse_inflow = {});

  // Collective: volume-average level l onto the level l-1 cells it covers (average_down).
  void restrict_to_parent(int l);

  // A check the owner of the physics may hang on every interpolation from the parent (ghost fill
  // and regrid): called after each prolonged region with the coarse data it came from, it may
  // replace fine values (for instance by the coarse cell's own value where the linear profile
  // would leave the fine cells in an unphysical state). The mesh knows nothing of what it checks.
  using ProlongFix = std::function<void(const FieldSet& coarse, FieldSet& fine, const Box& fine_region,
                                        const IntVect& ratio)>;
  void set_prolong_fix(ProlongFix fix) { prolong_fix_ = std::move(fix); }

  // ---- regridding -----------------------------------------------------------------------------
  // Collective. Replace level l (1 <= l <= num_levels(); l == num_levels() adds a level) by a level
  // on `boxes` (as make_level), filled where the old level l existed with its data and elsewhere by
  // conservative, limited, linear interpolation from level l-1's current state (stencil cells
  // beyond non-periodic faces as in fill_ghosts, `coarse_inflow` across inflow faces), interior
  // cells of level l-1 only (its ghosts may be stale). Level l-1 must nest the boxes deeply enough
  // for the one-cell slope stencil (properly_nested buffer 1); finer levels are kept (the
  // caller rebuilds them when they no longer nest). Ghost cells of the new level are not filled.
  void regrid(int l, std::vector<Box> boxes, const InflowFill& coarse_inflow = {});

 private:
  // The gather of coarse data for the interpolated ghosts of one fine level (see fill_ghosts).
  struct CoarseFinePlan {
    // Coarse patch (src) → fine patch (dst) copies into the fine patch's gather buffer, in the
    // coarse index space (shift: periodic image); only copies with an end on this rank.
    std::vector<CopyOp> ops;
    // Per local fine patch (in Level::local_patches order): the gather buffer's box (empty when
    // every ghost cell is a sibling's or outside the domain) and the fine cells to interpolate.
    std::vector<Box> gather_box;
    std::vector<std::vector<Box>> regions;
    // Per local fine patch: the regions in groups that are prolonged in one call each (the end of
    // each group in regions).
    std::vector<std::vector<std::size_t>> groups;
  };

  void check_level(int l, const char* who) const;
  void check_boxes(int l, const std::vector<Box>& boxes) const;
  // The gather plan of `fine` (level l, installed or about to be) from `coarse` (level l-1): for its
  // uncovered ghost cells, or (interior) for its interior cells outside the boxes `keep`.
  // `ghosts`: the widths of the ghost cells to fill (not interior); the fine level's by default.
  CoarseFinePlan build_plan(const Level& fine, const Level& coarse, bool interior, const std::vector<Box>& keep,
                            const IntVect* ghosts = nullptr) const;
  // Gather level l-1 at time fraction alpha along `plan` and prolong into target_of(patch) for each
  // local patch of `fine` (a level-l level).
  void interpolate_from_parent(const CoarseFinePlan& plan, const Level& fine, double alpha,
                               const InflowFill& coarse_inflow, const std::function<FieldSet&(int patch)>& target_of);
  static int local_slot(const Level& level, int patch);  // -1 when not local
  // Per local patch of level l (local_patches order), the bounding box of the cells the full ghost
  // fill of level l+1 reads from it (its plan's copy sources; empty: none). The plan must exist.
  std::vector<Box> old_state_reads(int l) const;

  Geometry geometry_;
  IntVect ratio_;
  std::vector<FieldInfo> fields_;
  Index ghost_width_;
  Comm comm_;
  std::vector<std::unique_ptr<Level>> levels_;
  std::vector<std::vector<FieldSet>> old_;  // per level, per local patch; empty until saved
  std::vector<std::vector<MemoryClaim>> old_memory_;  // the bytes of each old_ FieldSet
  MemoryLedger* ledger_ = nullptr;
  std::vector<bool> old_valid_;
  std::vector<std::unique_ptr<CoarseFinePlan>> plans_;  // per level (null: not built)
  // Per level, the plan of the last narrower fill and the widths it was built for.
  std::vector<std::unique_ptr<CoarseFinePlan>> thin_plans_;
  std::vector<IntVect> thin_ghosts_;
  ProlongFix prolong_fix_;
};

}  // namespace strata
