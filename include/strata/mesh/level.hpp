// One level of the hierarchy: its patches (boxes known to every rank, data held by the owner),
// and the ghost fill from same-level neighbours, periodic images and physical boundaries.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/box_index.hpp"
#include "strata/core/field.hpp"
#include "strata/core/memory.hpp"
#include "strata/mesh/geometry.hpp"
#include "strata/parallel/comm.hpp"
#include "strata/parallel/exchange.hpp"

namespace strata {

// What the mesh needs to know of a field, nothing more: its name and, for the components of a
// vector, which component it is (reflecting boundaries flip the normal one).
// `kind` is the label its bytes are filed under in a MemoryLedger ("group.what"; the ghost cells
// go under "group.ghosts"), given by the owner of the field; empty: "unlabelled".
struct FieldInfo {
  FieldInfo() = default;
  FieldInfo(std::string field_name, int component = -1, std::string ledger_kind = {})
      : name(std::move(field_name)), vector_component(component), kind(std::move(ledger_kind)) {}
  std::string name;
  int vector_component = -1;
  std::string kind;
};

// Claims the bytes of one patch's arrays `data` of `fields`: each field's interior cells under its
// kind, its ghost cells under the kind's group (the kind up to its first '.') + ".ghosts"; or
// everything under `as` when it is given.
void claim_fields(MemoryClaim& claim, const FieldSet& data, const std::vector<FieldInfo>& fields,
                  const std::string& as = "");

// Split `domain` into tiles of at most `max_size` cells per side whose sides are multiples of
// `blocking` (the domain's sides must be). Unused dimensions (length 1) stay whole.
std::vector<Box> tile_box(const Box& domain, Index max_size, Index blocking);

// Fills the ghost cells of `data` that lie outside the domain across an inflow face: the
// problem's values. `dim` and `side` (0 low, 1 high) name the face, `region` the cells.
using InflowFill = std::function<void(FieldSet& data, int dim, int side, const Box& region)>;

class Level {
 public:
  Level(const Geometry& geometry, int index, const IntVect& ratio_to_root, std::vector<Box> boxes,
        std::vector<int> owner, const IntVect& ghosts, std::vector<FieldInfo> fields, const Comm& comm,
        MemoryLedger* ledger = nullptr);  // the patch arrays' bytes are claimed there (claim_fields)

  int index() const { return index_; }
  const Geometry& geometry() const { return geometry_; }
  const IntVect& ratio_to_root() const { return ratio_; }
  const Box& domain() const { return domain_; }
  double dx(int d) const { return dx_[static_cast<std::size_t>(d)]; }
  const IntVect& ghosts() const { return ghosts_; }
  const std::vector<FieldInfo>& fields() const { return fields_; }
  int num_fields() const { return static_cast<int>(fields_.size()); }

  int num_patches() const { return static_cast<int>(boxes_.size()); }
  const std::vector<Box>& boxes() const { return boxes_; }
  const Box& box(int p) const { return boxes_[static_cast<std::size_t>(p)]; }
  const std::vector<int>& owner() const { return owner_; }
  const BoxIndex& box_index() const { return box_index_; }  // the boxes' spatial index
  bool is_local(int p) const { return slot_[static_cast<std::size_t>(p)] >= 0; }
  const std::vector<int>& local_patches() const { return local_; }
  FieldSet& data(int p) { return data_[static_cast<std::size_t>(slot_[static_cast<std::size_t>(p)])]; }
  const FieldSet& data(int p) const { return data_[static_cast<std::size_t>(slot_[static_cast<std::size_t>(p)])]; }
  Index cells() const;        // interior cells of the whole level
  Index local_cells() const;  // interior cells owned here
  std::size_t local_bytes() const;

  // Cell-centre coordinate of index i along d.
  double centre(int d, Index i) const {
    return geometry_.lo[static_cast<std::size_t>(d)] + (double(i) + 0.5) * dx(d);
  }

  // Same-level copies (incl. periodic images), then physical boundaries, for all fields.
  void fill_ghosts(const InflowFill& inflow = {});
  // The same for the ghost cells within `width` cells of each patch (along the level's ghosted
  // dimensions) only: the values fill_ghosts gives those cells, at a fraction of the copies. A
  // width of at least the ghost width is fill_ghosts.
  void fill_ghosts(const InflowFill& inflow, Index width);
  // The physical-boundary step of fill_ghosts on any field set in this level's index space (a
  // patch's data or a gathered buffer): its cells beyond the domain's non-periodic faces, within
  // `limit` when it is given (else the whole grown box).
  void fill_physical_boundaries(FieldSet& data, const InflowFill& inflow, const Box* limit = nullptr) const;
  // The ghost widths of a fill of `width` cells: min(width, ghost width) per dimension.
  IntVect ghosts_within(Index width) const;
  const Comm& comm() const { return comm_; }

 private:
  std::vector<CopyOp> ghost_plan(const IntVect& ghosts) const;  // the same-level copies into ghosts
  void fill_physical_boundaries(const InflowFill& inflow, const IntVect& ghosts);

  Geometry geometry_;
  int index_;
  IntVect ratio_;
  Box domain_;
  std::array<double, 3> dx_{};
  IntVect ghosts_;
  std::vector<FieldInfo> fields_;
  Comm comm_;
  std::vector<Box> boxes_;
  std::vector<int> owner_;
  BoxIndex box_index_;
  std::vector<int> slot_;
  std::vector<int> local_;
  std::vector<FieldSet> data_;
  std::vector<CopyOp> ghost_plan_;
  // The plan of the last narrower fill and its widths (built at the first such fill).
  std::vector<CopyOp> thin_plan_;
  IntVect thin_ghosts_{-1, -1, -1};
  MemoryClaim memory_;
};

}  // namespace strata
