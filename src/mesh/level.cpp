// A level's patches and its ghost fill (same-level exchange, periodic images, physical faces).
#include "strata/mesh/level.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace strata {

std::vector<Box> tile_box(const Box& domain, Index max_size, Index blocking) {
  // Per dimension: the fewest tiles of at most max_size cells, each a whole number of blocks,
  // with the blocks shared out as evenly as possible (larger tiles first).
  std::array<std::vector<std::pair<Index, Index>>, 3> cuts;
  for (int d = 0; d < 3; ++d) {
    const Index n = domain.length(d);
    if (n == 1) {
      cuts[static_cast<std::size_t>(d)].push_back({domain.lo[d], domain.hi[d]});
      continue;
    }
    const Index block = std::min(blocking, n);
    if (n % block != 0) throw std::invalid_argument("domain not divisible by the blocking factor");
    const Index blocks = n / block;
    const Index max_blocks = std::max<Index>(1, max_size / block);
    const Index tiles = (blocks + max_blocks - 1) / max_blocks;
    Index start = domain.lo[d];
    for (Index t = 0; t < tiles; ++t) {
      const Index nb = blocks / tiles + (t < blocks % tiles ? 1 : 0);
      cuts[static_cast<std::size_t>(d)].push_back({start, start + nb * block - 1});
      start += nb * block;
    }
  }
  std::vector<Box> tiles;
  for (const auto& [zlo, zhi] : cuts[2])
    for (const auto& [ylo, yhi] : cuts[1])
      for (const auto& [xlo, xhi] : cuts[0]) tiles.push_back({{xlo, ylo, zlo}, {xhi, yhi, zhi}});
  return tiles;
}

void claim_fields(MemoryClaim& claim, const FieldSet& data, const std::vector<FieldInfo>& fields, const std::string& as) {
  if (!claim.ledger()) return;
  const std::size_t all = static_cast<std::size_t>(data.field_size()) * sizeof(double);
  const std::size_t interior = static_cast<std::size_t>(data.interior().cells()) * sizeof(double);
  for (int f = 0; f < data.num_fields(); ++f) {
    if (!as.empty()) {
      claim.add(as, all);
      continue;
    }
    const std::string& kind = fields[static_cast<std::size_t>(f)].kind;
    const std::string label = kind.empty() ? "unlabelled" : kind;
    claim.add(label, interior);
    claim.add(label.substr(0, label.find('.')) + ".ghosts", all - interior);
  }
}

Level::Level(const Geometry& geometry, int index, const IntVect& ratio_to_root, std::vector<Box> boxes,
             std::vector<int> owner, const IntVect& ghosts, std::vector<FieldInfo> fields, const Comm& comm,
             MemoryLedger* ledger)
    : geometry_(geometry), index_(index), ratio_(ratio_to_root), domain_(geometry.domain_box(ratio_to_root)),
      ghosts_(ghosts), fields_(std::move(fields)), comm_(comm), boxes_(std::move(boxes)), owner_(std::move(owner)),
      box_index_(boxes_), memory_(ledger) {
  for (int d = 0; d < 3; ++d) dx_[static_cast<std::size_t>(d)] = geometry.root_dx(d) / double(ratio_[d]);
  const int me = comm_.rank();
  slot_.assign(boxes_.size(), -1);
  for (std::size_t p = 0; p < boxes_.size(); ++p) {
    if (owner_[p] != me) continue;
    slot_[p] = static_cast<int>(data_.size());
    local_.push_back(static_cast<int>(p));
    data_.emplace_back(boxes_[p], ghosts_, num_fields());
    claim_fields(memory_, data_.back(), fields_);
  }
  ghost_plan_ = ghost_plan(ghosts_);
}

Index Level::cells() const {
  Index n = 0;
  for (const Box& b : boxes_) n += b.cells();
  return n;
}
Index Level::local_cells() const {
  Index n = 0;
  for (int p : local_) n += box(p).cells();
  return n;
}
std::size_t Level::local_bytes() const {
  std::size_t n = 0;
  for (const FieldSet& f : data_) n += f.bytes();
  return n;
}

std::vector<CopyOp> Level::ghost_plan(const IntVect& ghosts) const {
  std::vector<CopyOp> plan;
  if (ghosts == IntVect{0, 0, 0}) return plan;
  // Periodic images of the whole level: shifts by the domain length in periodic dimensions.
  const std::vector<IntVect> shifts = periodic_shifts(geometry_, domain_);
  const int me = comm_.rank();
  // The copies this rank takes part in: into its patches, and out of them into the patches whose
  // ghost zones they reach (src + shift meets grown(dst) exactly when dst meets grown(src) − shift).
  std::vector<Box> reach;
  for (int src : local_)
    for (const IntVect& shift : shifts) reach.push_back(box(src).grown(ghosts).shifted(IntVect{0, 0, 0} - shift));
  std::vector<int> dsts;
  box_index_.query_any(reach, dsts);
  dsts.insert(dsts.end(), local_.begin(), local_.end());
  std::sort(dsts.begin(), dsts.end());
  dsts.erase(std::unique(dsts.begin(), dsts.end()), dsts.end());
  std::vector<Box> images;
  std::vector<int> srcs;
  for (int dst : dsts) {
    const Box grown = box(dst).grown(ghosts);
    images.clear();
    for (const IntVect& shift : shifts) images.push_back(grown.shifted(IntVect{0, 0, 0} - shift));
    box_index_.query_any(images, srcs);
    for (int src : srcs) {
      if (owner_[static_cast<std::size_t>(dst)] != me && owner_[static_cast<std::size_t>(src)] != me) continue;
      for (const IntVect& shift : shifts) {
        if (src == dst && shift == IntVect{0, 0, 0}) continue;
        const Box region = intersect(grown, box(src).shifted(shift));
        if (!region.empty()) plan.push_back({src, dst, region, shift});
      }
    }
  }
  return plan;
}

IntVect Level::ghosts_within(Index width) const {
  IntVect g;
  for (int d = 0; d < 3; ++d) g[d] = std::min(ghosts_[d], width);
  return g;
}

void Level::fill_ghosts(const InflowFill& inflow) { fill_ghosts(inflow, std::numeric_limits<Index>::max()); }

void Level::fill_ghosts(const InflowFill& inflow, Index width) {
  const IntVect g = ghosts_within(width);
  const bool whole = g == ghosts_;
  if (!whole && !(thin_ghosts_ == g)) {
    thin_plan_ = ghost_plan(g);
    thin_ghosts_ = g;
  }
  exchange(whole ? ghost_plan_ : thin_plan_, owner_, [this](int p) { return is_local(p) ? &data(p) : nullptr; }, 0,
           num_fields(), comm_);
  fill_physical_boundaries(inflow, g);
}

void Level::fill_physical_boundaries(const InflowFill& inflow, const IntVect& ghosts) {
  const bool whole = ghosts == ghosts_;
  for (int p : local_) {
    const Box limit = box(p).grown(ghosts);
    fill_physical_boundaries(data(p), inflow, whole ? nullptr : &limit);
  }
}

void Level::fill_physical_boundaries(FieldSet& u, const InflowFill& inflow, const Box* limit) const {
  // Dimension by dimension over the full grown extent of the others, so that edges and corners
  // outside the domain in several dimensions end up filled consistently (x, then y, then z).
  // Within a limit, each cell still reads only cells within it (the mirror of a cell k layers out
  // is k layers in; the edge cell of an outflow face is inside).
  const Box g = limit ? intersect(u.grown(), *limit) : u.grown();
  for (int d = 0; d < 3; ++d) {
    if (!geometry_.active(d) || geometry_.periodic(d)) continue;
    for (int side = 0; side < 2; ++side) {
      Box outside = g;
      if (side == 0) {
        outside.hi[d] = domain_.lo[d] - 1;
      } else {
        outside.lo[d] = domain_.hi[d] + 1;
      }
      outside = intersect(outside, g);
      if (outside.empty()) continue;
      const Boundary kind = geometry_.boundary[static_cast<std::size_t>(d)][static_cast<std::size_t>(side)];
      if (kind == Boundary::Inflow) {
        if (!inflow) throw std::logic_error("inflow boundary without an inflow fill");
        inflow(u, d, side, outside);
        continue;
      }
      const Index edge = side == 0 ? domain_.lo[d] : domain_.hi[d];
      // Source of an outside cell along d: the edge cell (outflow) or the mirror image (reflecting).
      auto source = [&](Index c) {
        if (kind == Boundary::Outflow) return edge;
        return side == 0 ? 2 * domain_.lo[d] - 1 - c : 2 * domain_.hi[d] + 1 - c;
      };
      const ArrayLayout& L = u.layout();
      const Index n = outside.length(0);
      for (int f = 0; f < num_fields(); ++f) {
        const double sign =
            (kind == Boundary::Reflecting && fields_[static_cast<std::size_t>(f)].vector_component == d) ? -1.0 : 1.0;
        double* a = u.field(f);
        for (Index k = outside.lo[2]; k <= outside.hi[2]; ++k)
          for (Index j = outside.lo[1]; j <= outside.hi[1]; ++j) {
            double* row = a + L.index(outside.lo[0], j, k);
            if (d == 0) {
              for (Index i = 0; i < n; ++i) row[i] = sign * a[L.index(source(outside.lo[0] + i), j, k)];
            } else {
              // Whole rows: the source row is the same x-range at the mirrored (or edge) j or k.
              const double* from = a + L.index(outside.lo[0], d == 1 ? source(j) : j, d == 2 ? source(k) : k);
              for (Index i = 0; i < n; ++i) row[i] = sign * from[i];
            }
          }
      }
    }
  }
}

}  // namespace strata
