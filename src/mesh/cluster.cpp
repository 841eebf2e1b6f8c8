// Regridding's clustering step: flag fields, Berger–Rigoutsos clustering and proper nesting.
// Follows Berger & Rigoutsos (1991), IEEE Trans. Systems, Man, and Cybernetics 21, 1278.
#include "strata/mesh/cluster.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <string>

namespace strata {

namespace {

std::size_t dim_index(int d) { return static_cast<std::size_t>(d); }

std::string describe(const Box& b) {
  std::ostringstream os;
  os << b;
  return os.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FlagField

FlagField::FlagField(const Box& box) : box_(box), flags_(static_cast<std::size_t>(box.cells()), 0) {}

bool FlagField::get(Index i, Index j, Index k) const {
  if (!box_.contains(IntVect{i, j, k})) return false;
  return flags_[offset(i, j, k)] != 0;
}

void FlagField::set(Index i, Index j, Index k, bool flagged) {
  if (!box_.contains(IntVect{i, j, k})) {
    std::ostringstream os;
    os << "FlagField::set: cell " << IntVect{i, j, k} << " outside the field's box " << box_;
    throw std::out_of_range(os.str());
  }
  flags_[offset(i, j, k)] = flagged ? 1 : 0;
}

void FlagField::set(const Box& region, bool flagged) {
  const std::uint8_t value = flagged ? 1 : 0;
  for_each_cell(intersect(region, box_), [&](Index i, Index j, Index k) { flags_[offset(i, j, k)] = value; });
}

Index FlagField::count() const {
  Index n = 0;
  for (const std::uint8_t f : flags_) n += f;
  return n;
}

Index FlagField::count(const Box& region) const {
  Index n = 0;
  for_each_cell(intersect(region, box_), [&](Index i, Index j, Index k) { n += flags_[offset(i, j, k)]; });
  return n;
}

Box FlagField::bounding_box() const {
  Box bound;
  bool any = false;
  for_each_cell(box_, [&](Index i, Index j, Index k) {
    if (flags_[offset(i, j, k)] == 0) return;
    const IntVect p{i, j, k};
    for (int d = 0; d < 3; ++d) {
      bound.lo[d] = any ? std::min(bound.lo[d], p[d]) : p[d];
      bound.hi[d] = any ? std::max(bound.hi[d], p[d]) : p[d];
    }
    any = true;
  });
  return any ? bound : Box{};
}

namespace {

// Dilate one contiguous row of n cells: a cell is flagged if one of the 2·buffer + 1 cells around
// it is — an OR of shifted copies of the row, padded with `buffer` unflagged cells on each side.
void dilate_row(std::uint8_t* row, Index n, Index buffer, std::vector<std::uint8_t>& padded) {
  std::copy(row, row + n, padded.begin() + buffer);
  std::fill(row, row + n, std::uint8_t{0});
  for (Index t = 0; t <= 2 * buffer; ++t) {
    const std::uint8_t* shifted = padded.data() + t;
    for (Index i = 0; i < n; ++i) row[i] |= shifted[i];
  }
}

// Dilate flags along the middle index of an [outer][n][inner] array, whole rows of `inner`
// contiguous cells at a time (y and z): a running count of the flags in the window
// [s - buffer, s + buffer] slides along s; `saved` keeps the original rows that are still in
// the window but have been overwritten.
void dilate(std::uint8_t* flags, Index outer, Index n, Index inner, Index buffer) {
  const std::size_t row = static_cast<std::size_t>(inner);
  std::vector<std::int32_t> window(row);
  std::vector<std::uint8_t> saved(row * static_cast<std::size_t>(buffer + 1));
  for (Index o = 0; o < outer; ++o) {
    std::uint8_t* slab = flags + static_cast<std::size_t>(o * n) * row;
    auto line = [&](Index s) { return slab + static_cast<std::size_t>(s) * row; };
    std::fill(window.begin(), window.end(), 0);
    for (Index s = 0; s <= std::min(buffer, n - 1); ++s)
      for (std::size_t x = 0; x < row; ++x) window[x] += line(s)[x];
    for (Index s = 0; s < n; ++s) {
      std::uint8_t* keep = saved.data() + static_cast<std::size_t>(s % (buffer + 1)) * row;
      std::copy(line(s), line(s) + row, keep);  // s leaves the window buffer + 1 steps later
      std::uint8_t* out = line(s);
      for (std::size_t x = 0; x < row; ++x) out[x] = window[x] > 0 ? 1 : 0;
      // Slide from [s - buffer, s + buffer] to [s + 1 - buffer, s + 1 + buffer].
      if (s + 1 + buffer < n) {
        const std::uint8_t* enter = line(s + 1 + buffer);
        for (std::size_t x = 0; x < row; ++x) window[x] += enter[x];
      }
      if (s - buffer >= 0) {
        const std::uint8_t* leave = saved.data() + static_cast<std::size_t>((s - buffer) % (buffer + 1)) * row;
        for (std::size_t x = 0; x < row; ++x) window[x] -= leave[x];
      }
    }
  }
}

}  // namespace

void FlagField::grow(Index buffer, const Box& clip) {
  if (buffer < 0) throw std::invalid_argument("FlagField::grow: negative buffer");
  // A cube dilation is separable: dilate along x, then y, then z.
  for (int d = 0; d < 3 && buffer > 0; ++d) {
    if (box_.length(d) <= 1 || clip.length(d) <= 1) continue;
    const Index reach = std::min(buffer, box_.length(d) - 1);  // farther reaches nothing more
    if (d == 0) {
      std::vector<std::uint8_t> padded(static_cast<std::size_t>(box_.length(0) + 2 * reach), 0);
      for (Index row = 0; row < box_.length(1) * box_.length(2); ++row)
        dilate_row(flags_.data() + static_cast<std::size_t>(row * box_.length(0)), box_.length(0), reach, padded);
      continue;
    }
    const Index inner = d == 1 ? box_.length(0) : box_.length(0) * box_.length(1);
    const Index outer = d == 1 ? box_.length(2) : 1;
    dilate(flags_.data(), outer, box_.length(d), inner, reach);
  }
  const Box keep = intersect(clip, box_);
  if (keep == box_) return;
  // Clear what lies outside the clip, row by row: whole rows outside it, the ends of the others.
  const Index nx = box_.length(0);
  for (Index k = box_.lo[2]; k <= box_.hi[2]; ++k)
    for (Index j = box_.lo[1]; j <= box_.hi[1]; ++j) {
      std::uint8_t* row = flags_.data() + offset(box_.lo[0], j, k);
      const bool inside = !keep.empty() && k >= keep.lo[2] && k <= keep.hi[2] && j >= keep.lo[1] && j <= keep.hi[1];
      if (!inside) {
        std::fill(row, row + nx, std::uint8_t{0});
        continue;
      }
      std::fill(row, row + (keep.lo[0] - box_.lo[0]), std::uint8_t{0});
      std::fill(row + (keep.hi[0] - box_.lo[0] + 1), row + nx, std::uint8_t{0});
    }
}

FlagField FlagField::coarsened(const IntVect& ratio) const {
  FlagField coarse(box_.coarsened(ratio));
  if (box_.empty()) return coarse;
  // Row by row: each fine row ORs into one coarse row through a table of coarse x offsets (the
  // per-cell divisions and offsets were most of a regrid's keep).
  const Box& cb = coarse.box_;
  const Index nx = box_.length(0);
  std::vector<Index> to(static_cast<std::size_t>(nx));
  for (Index i = 0; i < nx; ++i) to[static_cast<std::size_t>(i)] = floor_div(box_.lo[0] + i, ratio[0]) - cb.lo[0];
  for (Index k = box_.lo[2]; k <= box_.hi[2]; ++k)
    for (Index j = box_.lo[1]; j <= box_.hi[1]; ++j) {
      const std::uint8_t* src = flags_.data() + offset(box_.lo[0], j, k);
      std::uint8_t* dst = coarse.flags_.data() + coarse.offset(cb.lo[0], floor_div(j, ratio[1]), floor_div(k, ratio[2]));
      for (Index i = 0; i < nx; ++i) dst[to[static_cast<std::size_t>(i)]] |= src[i];
    }
  return coarse;
}

// ---------------------------------------------------------------------------------------------
// FlagRuns

namespace {

using Run = FlagRuns::Run;

bool run_before(const Run& a, const Run& b) {
  if (a.k != b.k) return a.k < b.k;
  if (a.j != b.j) return a.j < b.j;
  return a.lo < b.lo;
}

// Sorted by z, y, x, with the overlapping or adjacent runs of each row merged (empty ones dropped).
void make_canonical(std::vector<Run>& runs) {
  if (!std::is_sorted(runs.begin(), runs.end(), run_before)) std::sort(runs.begin(), runs.end(), run_before);
  std::size_t out = 0;
  for (std::size_t n = 0; n < runs.size(); ++n) {
    const Run r = runs[n];
    if (r.lo > r.hi) continue;
    if (out > 0) {
      Run& last = runs[out - 1];
      if (last.k == r.k && last.j == r.j && r.lo <= last.hi + 1) {
        last.hi = std::max(last.hi, r.hi);
        continue;
      }
    }
    runs[out++] = r;
  }
  runs.resize(out);
}

}  // namespace

FlagRuns::FlagRuns(const FlagField& field) {
  const Box& b = field.box();
  if (b.empty()) return;
  const Index nx = b.length(0);
  const std::uint8_t* f = field.data();
  for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
    for (Index j = b.lo[1]; j <= b.hi[1]; ++j, f += nx)
      for (Index i = 0; i < nx; ++i) {
        if (f[i] == 0) continue;
        Index end = i;
        while (end + 1 < nx && f[end + 1] != 0) ++end;
        runs_.push_back({b.lo[0] + i, b.lo[0] + end, j, k});
        i = end;
      }
}

FlagRuns::FlagRuns(std::vector<Run> runs) : runs_(std::move(runs)) { make_canonical(runs_); }

Index FlagRuns::count() const {
  Index n = 0;
  for (const Run& r : runs_) n += r.hi - r.lo + 1;
  return n;
}

Box FlagRuns::bounding_box() const {
  if (runs_.empty()) return Box{};
  Box b{{runs_.front().lo, runs_.front().j, runs_.front().k}, {runs_.front().hi, runs_.front().j, runs_.front().k}};
  for (const Run& r : runs_) {
    b.lo[0] = std::min(b.lo[0], r.lo);
    b.hi[0] = std::max(b.hi[0], r.hi);
    b.lo[1] = std::min(b.lo[1], r.j);
    b.hi[1] = std::max(b.hi[1], r.j);
  }
  b.lo[2] = runs_.front().k;
  b.hi[2] = runs_.back().k;
  return b;
}

bool FlagRuns::contains(Index i, Index j, Index k) const {
  // The last run that starts at or before (i, j, k).
  const Run key{i, i, j, k};
  auto it = std::upper_bound(runs_.begin(), runs_.end(), key, run_before);
  if (it == runs_.begin()) return false;
  --it;
  return it->k == k && it->j == j && it->lo <= i && i <= it->hi;
}

FlagRuns FlagRuns::grown(const IntVect& reach, const Box& clip) const {
  for (int d = 0; d < 3; ++d)
    if (reach[d] < 0) throw std::invalid_argument("FlagRuns::grown: negative reach");
  // A box dilation is separable: along x (each run widened), then y and z (each run copied to the
  // rows within reach), merging after each step; then the clip.
  std::vector<Run> runs = runs_;
  for (Run& r : runs) {
    r.lo -= reach[0];
    r.hi += reach[0];
  }
  make_canonical(runs);
  for (int d = 1; d < 3; ++d) {
    if (reach[d] == 0) continue;
    std::vector<Run> spread;
    spread.reserve(runs.size() * static_cast<std::size_t>(2 * reach[d] + 1));
    for (const Run& r : runs)
      for (Index s = -reach[d]; s <= reach[d]; ++s) {
        Run c = r;
        (d == 1 ? c.j : c.k) += s;
        spread.push_back(c);
      }
    make_canonical(spread);
    runs.swap(spread);
  }
  std::size_t out = 0;
  for (const Run& r : runs) {
    if (r.j < clip.lo[1] || r.j > clip.hi[1] || r.k < clip.lo[2] || r.k > clip.hi[2]) continue;
    const Index lo = std::max(r.lo, clip.lo[0]), hi = std::min(r.hi, clip.hi[0]);
    if (lo > hi) continue;
    runs[out++] = {lo, hi, r.j, r.k};
  }
  runs.resize(out);
  FlagRuns result;
  result.runs_ = std::move(runs);  // clipping keeps the canonical form
  return result;
}

FlagRuns FlagRuns::coarsened(const IntVect& ratio) const {
  std::vector<Run> runs;
  runs.reserve(runs_.size());
  for (const Run& r : runs_)
    runs.push_back({floor_div(r.lo, ratio[0]), floor_div(r.hi, ratio[0]), floor_div(r.j, ratio[1]), floor_div(r.k, ratio[2])});
  return FlagRuns(std::move(runs));
}

FlagRuns FlagRuns::with(const std::vector<Box>& boxes) const {
  std::vector<Run> runs = runs_;
  for (const Box& b : boxes) {
    if (b.empty()) continue;
    for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
      for (Index j = b.lo[1]; j <= b.hi[1]; ++j) runs.push_back({b.lo[0], b.hi[0], j, k});
  }
  return FlagRuns(std::move(runs));
}

FlagField FlagRuns::field(const Box& box) const {
  FlagField f(box);
  for (const Run& r : runs_) f.set(Box{{r.lo, r.j, r.k}, {r.hi, r.j, r.k}});
  return f;
}

// ---------------------------------------------------------------------------------------------
// Box helpers

IntVect blocking_factors(const Box& domain, Index blocking) {
  if (domain.empty()) throw std::invalid_argument("blocking: empty domain");
  if (blocking < 1) throw std::invalid_argument("blocking: the blocking factor must be >= 1");
  IntVect block = IntVect::uniform(1);
  for (int d = 0; d < 3; ++d) {
    const Index n = domain.length(d);
    if (n == 1) continue;
    const Index b = std::min(blocking, n);
    if (n % b != 0 || domain.lo[d] % b != 0)
      throw std::invalid_argument("blocking: domain " + describe(domain) + " is not a whole number of blocks of " +
                                  std::to_string(b) + " along dimension " + std::to_string(d));
    block[d] = b;
  }
  return block;
}

namespace {

// The cells of `a` outside `b`, appended as at most six disjoint boxes (z slabs, then y, then x).
void subtract(const Box& a, const Box& b, std::vector<Box>& out) {
  if (a.empty()) return;
  const Box common = intersect(a, b);
  if (common.empty()) {
    out.push_back(a);
    return;
  }
  Box rest = a;
  for (int d = 2; d >= 0; --d) {
    if (rest.lo[d] < common.lo[d]) {
      Box piece = rest;
      piece.hi[d] = common.lo[d] - 1;
      out.push_back(piece);
      rest.lo[d] = common.lo[d];
    }
    if (rest.hi[d] > common.hi[d]) {
      Box piece = rest;
      piece.lo[d] = common.hi[d] + 1;
      out.push_back(piece);
      rest.hi[d] = common.hi[d];
    }
  }
}

std::vector<Box> subtract_all(std::vector<Box> pieces, const std::vector<Box>& holes) {
  std::vector<Box> next;
  for (const Box& hole : holes) {
    next.clear();
    for (const Box& piece : pieces) subtract(piece, hole, next);
    pieces.swap(next);
  }
  return pieces;
}

// Output order: lo in z, then y, then x (disjoint boxes never share a lo).
void sort_boxes(std::vector<Box>& boxes) {
  std::sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) {
    for (int d = 2; d >= 0; --d)
      if (a.lo[d] != b.lo[d]) return a.lo[d] < b.lo[d];
    for (int d = 2; d >= 0; --d)
      if (a.hi[d] != b.hi[d]) return a.hi[d] < b.hi[d];
    return false;
  });
}

// ---------------------------------------------------------------------------------------------
// Berger–Rigoutsos on the block grid (one cell per block), all lengths in blocks.

struct Limits {
  std::array<bool, 3> splittable{};  // dimensions the domain is more than one block long in
  IntVect max_len;
  IntVect min_len;
  double efficiency = 0.7;
};

// The signatures of the flags inside a region (Berger & Rigoutsos §3): planes[d][x - lo[d]] is the
// number of flagged cells in the plane x_d = x.
struct Signatures {
  Box region;
  std::array<std::vector<Index>, 3> planes;
  Index count = 0;

  Index operator()(int d, Index x) const { return planes[dim_index(d)][static_cast<std::size_t>(x - region.lo[d])]; }
};

Signatures signatures(const FlagField& flags, const Box& region) {
  Signatures s;
  s.region = region;
  for (int d = 0; d < 3; ++d) s.planes[dim_index(d)].assign(static_cast<std::size_t>(region.length(d)), 0);
  // Row by row over the part of the region the field holds (outside it nothing is flagged).
  const Box part = intersect(region, flags.box());
  if (part.empty()) return s;
  const Box& field = flags.box();
  Index* px = s.planes[0].data() + (part.lo[0] - region.lo[0]);
  for (Index k = part.lo[2]; k <= part.hi[2]; ++k)
    for (Index j = part.lo[1]; j <= part.hi[1]; ++j) {
      const std::uint8_t* row =
          flags.data() +
          static_cast<std::size_t>(((k - field.lo[2]) * field.length(1) + (j - field.lo[1])) * field.length(0) +
                                   (part.lo[0] - field.lo[0]));
      Index in_row = 0;
      for (Index i = 0; i < part.length(0); ++i) {
        const Index f = row[i] != 0 ? 1 : 0;
        px[i] += f;
        in_row += f;
      }
      s.planes[1][static_cast<std::size_t>(j - region.lo[1])] += in_row;
      s.planes[2][static_cast<std::size_t>(k - region.lo[2])] += in_row;
      s.count += in_row;
    }
  return s;
}

// The bounding box of the region's flags (first and last non-zero signature entry per dimension),
// widened to the minimum length inside the region. Every flag of the region lies inside it, so
// its signatures are the region's restricted to it.
Box bounding_box(const Signatures& s, const Limits& lim) {
  Box box;
  for (int d = 0; d < 3; ++d) {
    Index lo = s.region.lo[d];
    Index hi = s.region.hi[d];
    while (s(d, lo) == 0) ++lo;
    while (s(d, hi) == 0) --hi;
    const Index want = std::min(lim.min_len[d], s.region.length(d));
    if (hi - lo + 1 < want) {
      const Index extra = want - (hi - lo + 1);
      lo -= extra / 2;
      hi += extra - extra / 2;
      const Index shift = std::max<Index>(0, s.region.lo[d] - lo) - std::max<Index>(0, hi - s.region.hi[d]);
      lo += shift;
      hi += shift;
    }
    box.lo[d] = lo;
    box.hi[d] = hi;
  }
  return box;
}

// A cut along `dim`: the upper part starts at `at`. dim < 0: no cut.
struct Cut {
  int dim = -1;
  Index at = 0;
};

class Chooser {
 public:
  Chooser(const Box& box, const Signatures& s, const Limits& lim) : box_(box), s_(s), lim_(lim) {}

  bool cuttable(int d) const { return lim_.splittable[dim_index(d)] && box_.length(d) >= 2 * lim_.min_len[d]; }
  Index first(int d) const { return box_.lo[d] + lim_.min_len[d]; }     // lowest allowed cut
  Index last(int d) const { return box_.hi[d] + 1 - lim_.min_len[d]; }  // highest allowed cut
  Index clamp(int d, Index c) const { return std::clamp(c, first(d), last(d)); }
  // Twice the distance of cut c from the middle of dimension d.
  Index off_middle(int d, Index c) const {
    const Index twice = 2 * c - (box_.lo[d] + box_.hi[d] + 1);
    return twice < 0 ? -twice : twice;
  }
  // Whether (d, c) is nearer the middle than the best so far, relative to the lengths; ties go to
  // the longer dimension, then to the earlier candidate (lower dimension, lower c).
  bool nearer_middle(int d, Index c, const Cut& best) const {
    if (best.dim < 0) return true;
    const Index lhs = off_middle(d, c) * box_.length(best.dim);
    const Index rhs = off_middle(best.dim, best.at) * box_.length(d);
    return lhs < rhs || (lhs == rhs && box_.length(d) > box_.length(best.dim));
  }

  // A hole: a plane with no flags. Cutting next to it costs nothing (§3); take the one nearest the
  // middle so both parts stay substantial.
  Cut at_hole() const {
    Cut best;
    for (int d = 0; d < 3; ++d) {
      if (!cuttable(d)) continue;
      for (Index c = first(d); c <= last(d); ++c)
        if ((s_(d, c - 1) == 0 || s_(d, c) == 0) && nearer_middle(d, c, best)) best = {d, c};
    }
    return best;
  }

  // An inflection: where the Laplacian of the signature, Δ(x) = Σ(x-1) - 2Σ(x) + Σ(x+1), changes
  // sign, the edge between a dense and a sparse part; the largest jump |Δ(x+1) - Δ(x)| is the
  // strongest edge (§3). The cut goes between x and x+1.
  Cut at_inflection() const {
    Cut best;
    Index best_strength = 0;
    for (int d = 0; d < 3; ++d) {
      if (!cuttable(d)) continue;
      auto laplacian = [&](Index x) { return s_(d, x - 1) - 2 * s_(d, x) + s_(d, x + 1); };
      for (Index x = box_.lo[d] + 1; x + 1 <= box_.hi[d] - 1; ++x) {
        const Index here = laplacian(x);
        const Index next = laplacian(x + 1);
        if (!((here < 0 && next > 0) || (here > 0 && next < 0))) continue;
        const Index c = x + 1;
        if (c < first(d) || c > last(d)) continue;
        const Index strength = next > here ? next - here : here - next;
        if (strength > best_strength || (strength == best_strength && nearer_middle(d, c, best))) {
          best = {d, c};
          best_strength = strength;
        }
      }
    }
    return best;
  }

  // The longest dimension (lowest on ties) among those `eligible`.
  template <class Eligible>
  int longest(Eligible eligible) const {
    int best = -1;
    for (int d = 0; d < 3; ++d)
      if (eligible(d) && (best < 0 || box_.length(d) > box_.length(best))) best = d;
    return best;
  }

  // Longer than the maximum: cut into the fewest near-equal parts, the first one here.
  Cut too_long() const {
    const int d = longest([&](int e) { return lim_.splittable[dim_index(e)] && box_.length(e) > lim_.max_len[e]; });
    if (d < 0) return {};
    const Index n = box_.length(d);
    const Index parts = (n + lim_.max_len[d] - 1) / lim_.max_len[d];
    return {d, clamp(d, box_.lo[d] + (n + parts - 1) / parts)};
  }

  Cut bisect() const {
    const int d = longest([&](int e) { return cuttable(e); });
    if (d < 0) return {};
    return {d, clamp(d, box_.lo[d] + box_.length(d) / 2)};
  }

 private:
  const Box& box_;
  const Signatures& s_;
  const Limits& lim_;
};

// Accept a box that is efficient enough and short enough. Otherwise cut: at a hole if there is
// one, else (if too sparse) at the strongest inflection, else (if too long) into near-equal
// parts, else in half along the longest side.
Cut choose_cut(const Box& box, const Signatures& s, const Limits& lim) {
  const double efficiency = double(s.count) / double(box.cells());
  bool fits = true;
  for (int d = 0; d < 3; ++d)
    if (lim.splittable[dim_index(d)] && box.length(d) > lim.max_len[d]) fits = false;
  const bool efficient = efficiency >= lim.efficiency;
  if (efficient && fits) return {};
  const Chooser choose(box, s, lim);
  if (const Cut c = choose.at_hole(); c.dim >= 0) return c;
  if (!efficient)
    if (const Cut c = choose.at_inflection(); c.dim >= 0) return c;
  if (!fits) return choose.too_long();
  return choose.bisect();  // none when no dimension is long enough to cut: accept as it is
}

// Cuts always split a box into two strictly smaller regions, so the work list empties.
std::vector<Box> cluster_blocks(const FlagField& blocks, const Limits& lim) {
  std::vector<Box> accepted;
  std::vector<Box> regions{blocks.box()};
  while (!regions.empty()) {
    const Box region = regions.back();
    regions.pop_back();
    const Signatures s = signatures(blocks, region);
    if (s.count == 0) continue;
    const Box box = bounding_box(s, lim);
    const Cut cut = choose_cut(box, s, lim);
    if (cut.dim < 0) {
      accepted.push_back(box);
      continue;
    }
    Box lower = box;
    Box upper = box;
    lower.hi[cut.dim] = cut.at - 1;
    upper.lo[cut.dim] = cut.at;
    regions.push_back(upper);
    regions.push_back(lower);
  }
  return accepted;
}

Limits limits(const ClusterOptions& opt, const IntVect& block, const Box& block_domain) {
  if (!(opt.efficiency >= 0.0 && opt.efficiency <= 1.0))
    throw std::invalid_argument("cluster_flags: efficiency must lie in [0, 1]");
  if (opt.min_size < 0) throw std::invalid_argument("cluster_flags: negative min_size");
  Limits lim;
  lim.efficiency = opt.efficiency;
  for (int d = 0; d < 3; ++d) {
    lim.splittable[dim_index(d)] = block_domain.length(d) > 1;
    lim.max_len[d] = opt.max_size / block[d];
    lim.min_len[d] = std::max<Index>(1, (opt.min_size + block[d] - 1) / block[d]);
    if (!lim.splittable[dim_index(d)]) {
      lim.min_len[d] = 1;
      continue;
    }
    if (lim.max_len[d] < 1)
      throw std::invalid_argument("cluster_flags: max_size " + std::to_string(opt.max_size) +
                                  " is smaller than the blocking factor " + std::to_string(block[d]));
    if (2 * lim.min_len[d] - 1 > lim.max_len[d])
      throw std::invalid_argument("cluster_flags: min_size " + std::to_string(opt.min_size) +
                                  " leaves no way to cut a box longer than max_size " + std::to_string(opt.max_size));
  }
  return lim;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public entry points

namespace {

// The block field spans the flagged blocks grown by the minimum length less one block (within the
// domain), not the whole domain: the first bounding box (the flags' own, widened to the minimum
// length inside the region) then comes out the same as from the whole domain, and so does every
// box after it. `cells`: a box of cells holding every flagged cell inside the domain.
FlagField block_field(const Box& cells, const IntVect& block, const Box& block_domain, const Limits& lim) {
  IntVect widen;
  for (int d = 0; d < 3; ++d) widen[d] = lim.min_len[d] - 1;
  return FlagField(intersect(cells.coarsened(block).grown(widen), block_domain));
}

std::vector<Box> cluster_block_field(const FlagField& blocks, const Limits& lim, const IntVect& block) {
  std::vector<Box> boxes = cluster_blocks(blocks, lim);
  for (Box& b : boxes) b = b.refined(block);
  sort_boxes(boxes);
  return boxes;
}

}  // namespace

std::vector<Box> cluster_flags(const FlagField& flags, const ClusterOptions& opt) {
  const IntVect block = blocking_factors(opt.domain, opt.blocking);
  const Box block_domain = opt.domain.coarsened(block);
  const Limits lim = limits(opt, block, block_domain);

  // Cluster blocks, not cells: a block is flagged if any of its cells is. Boxes of whole blocks
  // are blocked by construction and stay disjoint when refined back.
  const Box overlap = intersect(flags.box(), opt.domain);
  if (overlap.empty()) return {};
  FlagField blocks = block_field(overlap, block, block_domain, lim);
  const Box& field = flags.box();
  for (Index k = overlap.lo[2]; k <= overlap.hi[2]; ++k)
    for (Index j = overlap.lo[1]; j <= overlap.hi[1]; ++j) {
      // The overlap's part of one row of the field, x fastest.
      const std::uint8_t* row =
          flags.data() +
          static_cast<std::size_t>(((k - field.lo[2]) * field.length(1) + (j - field.lo[1])) * field.length(0) +
                                   (overlap.lo[0] - field.lo[0]));
      for (Index i = overlap.lo[0]; i <= overlap.hi[0]; ++i)
        if (row[i - overlap.lo[0]] != 0)
          blocks.set(floor_div(i, block[0]), floor_div(j, block[1]), floor_div(k, block[2]));
    }
  return cluster_block_field(blocks, lim, block);
}

std::vector<Box> cluster_flags(const FlagRuns& flags, const ClusterOptions& opt) {
  const IntVect block = blocking_factors(opt.domain, opt.blocking);
  const Box block_domain = opt.domain.coarsened(block);
  const Limits lim = limits(opt, block, block_domain);
  // The runs' parts inside the domain, and their bounding box.
  const Box& dom = opt.domain;
  std::vector<Box> inside;
  Box bound;
  for (const FlagRuns::Run& r : flags.runs()) {
    if (r.j < dom.lo[1] || r.j > dom.hi[1] || r.k < dom.lo[2] || r.k > dom.hi[2]) continue;
    const Index lo = std::max(r.lo, dom.lo[0]), hi = std::min(r.hi, dom.hi[0]);
    if (lo > hi) continue;
    const Box b{{lo, r.j, r.k}, {hi, r.j, r.k}};
    if (inside.empty()) {
      bound = b;
    } else {
      for (int d = 0; d < 3; ++d) {
        bound.lo[d] = std::min(bound.lo[d], b.lo[d]);
        bound.hi[d] = std::max(bound.hi[d], b.hi[d]);
      }
    }
    inside.push_back(b);
  }
  if (inside.empty()) return {};
  FlagField blocks = block_field(bound, block, block_domain, lim);
  for (const Box& b : inside) blocks.set(b.coarsened(block));
  return cluster_block_field(blocks, lim, block);
}

std::vector<Box> enforce_nesting(std::vector<Box> proposed, const std::vector<Box>& coarse_level_boxes, Index buffer,
                                 const Box& domain, Index blocking, std::array<bool, 3> periodic) {
  if (buffer < 0) throw std::invalid_argument("enforce_nesting: negative buffer");
  const IntVect block = blocking_factors(domain, blocking);
  IntVect reach;   // the buffer, in the dimensions the domain uses
  IntVect images;  // how far periodic images of the uncovered cells can matter
  for (int d = 0; d < 3; ++d) {
    reach[d] = domain.length(d) > 1 ? buffer : 0;
    images[d] = (domain.length(d) > 1 && periodic[dim_index(d)]) ? 1 : 0;
  }

  // The domain's cells the coarse level does not cover; outside the domain counts as covered.
  const std::vector<Box> uncovered = subtract_all({domain}, coarse_level_boxes);

  // Forbidden: within `buffer` of an uncovered cell (or of a periodic image of one), rounded out to
  // whole blocks. The domain is blocked, so the rounded box stays inside it.
  std::vector<Box> forbidden;
  for (const Box& u : uncovered)
    for (Index sz = -images[2]; sz <= images[2]; ++sz)
      for (Index sy = -images[1]; sy <= images[1]; ++sy)
        for (Index sx = -images[0]; sx <= images[0]; ++sx) {
          const IntVect shift{sx * domain.length(0), sy * domain.length(1), sz * domain.length(2)};
          const Box near = intersect(u.shifted(shift).grown(reach), domain);
          if (!near.empty()) forbidden.push_back(intersect(near.coarsened(block).refined(block), domain));
        }

  std::vector<Box> nested;
  for (const Box& p : proposed) {
    const Box inside = intersect(p, domain);
    if (inside.empty()) continue;
    const std::vector<Box> pieces = subtract_all({inside}, forbidden);
    nested.insert(nested.end(), pieces.begin(), pieces.end());
  }
  sort_boxes(nested);
  return nested;
}

}  // namespace strata
