// Regridding's clustering step: flagged cells → disjoint, blocked patches, and their proper nesting.
// Follows Berger & Rigoutsos (1991), IEEE Trans. Systems, Man, and Cybernetics 21, 1278.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "strata/core/box.hpp"

namespace strata {

// One byte per cell of a box (1 flagged, 0 not), x fastest. Knows nothing of why a cell is flagged.
class FlagField {
 public:
  FlagField() = default;
  explicit FlagField(const Box& box);  // every cell unflagged

  const Box& box() const { return box_; }
  const std::uint8_t* data() const { return flags_.data(); }

  bool get(Index i, Index j, Index k) const;  // false outside the box
  bool get(const IntVect& cell) const { return get(cell[0], cell[1], cell[2]); }
  void set(Index i, Index j, Index k, bool flagged = true);  // throws std::out_of_range outside the box
  void set(const IntVect& cell, bool flagged = true) { set(cell[0], cell[1], cell[2], flagged); }
  void set(const Box& region, bool flagged = true);  // every cell of region ∩ box()

  Index count() const;
  Index count(const Box& region) const;
  Box bounding_box() const;  // of the flagged cells; empty if none

  // Flag every cell within `buffer` cells (in each dimension, so a cube of side 2·buffer+1) of a
  // flagged cell, then keep only the flags inside `clip` (the domain, say). Dimensions in which
  // the field or `clip` is one cell thick are not grown.
  void grow(Index buffer, const Box& clip);
  void grow(Index buffer) { grow(buffer, box_); }

  // The field on the index space coarsened by `ratio`: a coarse cell is flagged if any of its
  // fine cells is.
  FlagField coarsened(const IntVect& ratio) const;

  // The same box and the same flags.
  bool operator==(const FlagField& other) const { return box_ == other.box_ && flags_ == other.flags_; }
  std::size_t bytes() const { return flags_.capacity(); }

 private:
  std::size_t offset(Index i, Index j, Index k) const {
    return static_cast<std::size_t>(((k - box_.lo[2]) * box_.length(1) + (j - box_.lo[1])) * box_.length(0) +
                                    (i - box_.lo[0]));
  }

  Box box_;
  std::vector<std::uint8_t> flags_;
};

// A set of cells as runs along x: the canonical form of a flag field that touches only the flagged
// rows. Runs are kept sorted by z, then y, then x, disjoint and not adjacent (two runs of a row
// are at least one unflagged cell apart), so two sets are equal exactly when their runs are.
class FlagRuns {
 public:
  struct Run {
    Index lo, hi, j, k;  // the cells lo..hi of row (j, k)
    bool operator==(const Run& o) const { return lo == o.lo && hi == o.hi && j == o.j && k == o.k; }
  };

  FlagRuns() = default;
  // The flagged cells of `field`.
  explicit FlagRuns(const FlagField& field);
  // From runs in any order, overlapping or adjacent: sorted and merged into the canonical form.
  explicit FlagRuns(std::vector<Run> runs);

  const std::vector<Run>& runs() const { return runs_; }
  bool empty() const { return runs_.empty(); }
  Index count() const;
  Box bounding_box() const;  // empty if none
  bool contains(Index i, Index j, Index k) const;

  // The set with every cell within reach[d] cells along each dimension d (a box around each cell)
  // added, then only the cells inside `clip` kept: FlagField::grow with a buffer per dimension.
  FlagRuns grown(const IntVect& reach, const Box& clip) const;
  // The cells of the index space coarsened by `ratio` that hold a cell of the set.
  FlagRuns coarsened(const IntVect& ratio) const;
  // The set with the cells of `boxes` added.
  FlagRuns with(const std::vector<Box>& boxes) const;
  // The set as a flag field over `box` (cells outside it dropped).
  FlagField field(const Box& box) const;

  bool operator==(const FlagRuns& other) const { return runs_ == other.runs_; }
  std::size_t bytes() const { return runs_.capacity() * sizeof(Run); }

 private:
  std::vector<Run> runs_;
};

// The blocking factor of each dimension of `domain`: 1 where the domain is one cell thick,
// min(blocking, length) elsewhere (as tile_box). Throws std::invalid_argument unless the domain
// is a whole number of blocks starting on a block boundary.
IntVect blocking_factors(const Box& domain, Index blocking);

struct ClusterOptions {
  Box domain;               // the index space the boxes live in; a whole number of blocks
  double efficiency = 0.7;  // accept a box once (flagged blocks) / (blocks) reaches this, in [0, 1]
  Index blocking = 4;       // every box's lo and length are multiples of it (1 in unused dimensions)
  Index max_size = 64;      // longest side in cells, rounded down to a multiple of the blocking
  Index min_size = 0;       // shortest side in cells, rounded up to whole blocks (0: one block);
                            // at most (max_size + blocking) / 2, so a too-long box can be cut
};

// Berger–Rigoutsos clustering of the flags inside opt.domain into disjoint boxes covering every
// flagged cell, each blocked, within opt.domain, at most max_size and at least min_size long
// (or the domain's length) in every used dimension, and — wherever a box can still be split —
// at least opt.efficiency full at the blocking granularity. The clustering runs on the flags
// coarsened by the blocking factor (one cell per block) and refines the boxes back, so snapped
// boxes never overlap. Deterministic; sorted by lo in z, then y, then x.
std::vector<Box> cluster_flags(const FlagField& flags, const ClusterOptions& opt);
// The same boxes for the same flagged cells held as runs.
std::vector<Box> cluster_flags(const FlagRuns& flags, const ClusterOptions& opt);

// Proper nesting. `proposed` are the next finer level's boxes in this (the coarse) level's index
// space; each is cut to the pieces lying at least `buffer` coarse cells inside the union of
// `coarse_level_boxes` — the union, not each box, so faces shared between coarse boxes are no
// edge. Outside `domain` counts as covered unless that dimension is periodic (then the uncovered
// cells' periodic images count). The forbidden region is rounded out to whole blocks of
// `blocking`, so blocked boxes stay blocked. Pieces are sorted by lo in z, then y, then x.
std::vector<Box> enforce_nesting(std::vector<Box> proposed, const std::vector<Box>& coarse_level_boxes, Index buffer,
                                 const Box& domain, Index blocking,
                                 std::array<bool, 3> periodic = {false, false, false});

}  // namespace strata
