// A spatial index of a list of boxes: which of them meet a given region, without a pass over all.
// Every rank holds every level's boxes (the hierarchy is replicated), so the plans built from them
// (ghost exchange, coarse–fine fill, restriction, flux registers, regrid copies) would cost O(P²)
// box tests per rank for P patches if each patch were tested against every other: at 10⁵ patches
// that is 10¹⁰ tests per plan. With the index a query costs the boxes near the region.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "strata/core/box.hpp"

namespace strata {

class BoxIndex {
 public:
  BoxIndex() = default;
  // Buckets of the largest box extent per dimension (at least 1): a box lies in at most 2 buckets
  // per dimension. Empty boxes are never found.
  explicit BoxIndex(const std::vector<Box>& boxes);

  // The indices of the boxes that intersect `region`, ascending (into `out`, which is cleared).
  void query(const Box& region, std::vector<int>& out) const;
  std::vector<int> query(const Box& region) const;
  // The same for any of several regions (each index once, ascending).
  void query_any(const std::vector<Box>& regions, std::vector<int>& out) const;
  std::size_t size() const { return boxes_.size(); }

 private:
  static std::uint64_t key(Index i, Index j, Index k);
  void candidates(const Box& region, std::vector<int>& out) const;

  std::vector<Box> boxes_;
  IntVect bucket_{1, 1, 1};
  std::unordered_map<std::uint64_t, std::vector<int>> buckets_;
};

}  // namespace strata
