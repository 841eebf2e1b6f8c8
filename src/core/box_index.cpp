#include "strata/core/box_index.hpp"

#include <algorithm>

namespace strata {

BoxIndex::BoxIndex(const std::vector<Box>& boxes) : boxes_(boxes) {
  for (const Box& b : boxes_)
    for (int d = 0; d < 3; ++d) bucket_[d] = std::max(bucket_[d], b.length(d));
  for (std::size_t n = 0; n < boxes_.size(); ++n) {
    const Box& b = boxes_[n];
    if (b.empty()) continue;
    const Box cells = b.coarsened(bucket_);
    for_each_cell(cells, [&](Index i, Index j, Index k) { buckets_[key(i, j, k)].push_back(static_cast<int>(n)); });
  }
}

std::uint64_t BoxIndex::key(Index i, Index j, Index k) {
  // 21 bits a coordinate, offset so that negative buckets (periodic images, ghost zones) map too.
  const auto bits = [](Index v) { return static_cast<std::uint64_t>(v + (Index{1} << 20)) & ((std::uint64_t{1} << 21) - 1); };
  return bits(i) | (bits(j) << 21) | (bits(k) << 42);
}

void BoxIndex::candidates(const Box& region, std::vector<int>& out) const {
  if (region.empty() || boxes_.empty()) return;
  const Box cells = region.coarsened(bucket_);
  if (static_cast<std::size_t>(cells.cells()) > boxes_.size()) {  // a region wider than the list: scan it
    for (std::size_t n = 0; n < boxes_.size(); ++n)
      if (boxes_[n].intersects(region)) out.push_back(static_cast<int>(n));
    return;
  }
  for_each_cell(cells, [&](Index i, Index j, Index k) {
    const auto it = buckets_.find(key(i, j, k));
    if (it == buckets_.end()) return;
    for (int n : it->second)
      if (boxes_[static_cast<std::size_t>(n)].intersects(region)) out.push_back(n);
  });
}

void BoxIndex::query(const Box& region, std::vector<int>& out) const {
  out.clear();
  candidates(region, out);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

std::vector<int> BoxIndex::query(const Box& region) const {
  std::vector<int> out;
  query(region, out);
  return out;
}

void BoxIndex::query_any(const std::vector<Box>& regions, std::vector<int>& out) const {
  out.clear();
  for (const Box& r : regions) candidates(r, out);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace strata
