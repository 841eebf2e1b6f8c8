// Inter-level operators: limited conservative prolongation, volume-average restriction, time
// interpolation and the refluxing flux register (Berger & Colella 1989, J. Comput. Phys. 82, 64).
#include "strata/mesh/interlevel.hpp"

#include "strata/core/box_index.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "strata/mesh/level.hpp"
#include "strata/parallel/exchange.hpp"

namespace strata {

namespace {

std::size_t at(int n) { return static_cast<std::size_t>(n); }
std::size_t at(Index n) { return static_cast<std::size_t>(n); }

void check_ratio(const IntVect& ratio, const char* who) {
  for (int d = 0; d < 3; ++d)
    if (ratio[d] < 1) throw std::invalid_argument(std::string(who) + ": refinement ratio below 1");
}

void check_fields(const FieldSet& data, int field_begin, int field_end, const char* who) {
  if (field_begin < 0 || field_end < field_begin || field_end > data.num_fields())
    throw std::invalid_argument(std::string(who) + ": field range outside the field set");
}

IntVect unit(int dir) {
  IntVect e{0, 0, 0};
  e[dir] = 1;
  return e;
}

// One cell in each active dimension (the slope stencil), none in unused ones.
IntVect stencil_width(const IntVect& ratio) {
  return {ratio[0] > 1 ? 1 : 0, ratio[1] > 1 ? 1 : 0, ratio[2] > 1 ? 1 : 0};
}

// Monotonized-central (van Leer 1977) slope of a cell from its two neighbours, in units of the
// cell width: the central difference, bounded by twice each one-sided difference, and zero at an
// extremum. On linear data it is the exact gradient. MC rather than minmod: minmod takes the
// smaller one-sided difference and so flattens smooth data wherever it curves (a wave entering a
// refined region loses amplitude), while MC keeps the central slope there; its bound of twice the
// one-sided differences is enough because a sub-cell centre lies at most (r-1)/(2r) < 1/2 cell
// widths from the coarse centre, so in 1D no fine value passes a neighbour's value.
double mc_slope(double left, double centre, double right) {
  const double forward = right - centre;
  const double backward = centre - left;
  const double central = 0.5 * (right - left);
  const double bound = 2.0 * std::min(std::fabs(forward), std::fabs(backward));
  const double s = std::copysign(std::min(std::fabs(central), bound), central);
  return forward * backward <= 0.0 ? 0.0 : s;  // (branch-free: the callers' loops vectorise)
}

// The limited slopes of one contiguous row of n coarse cells: u the row, wx/sy/sz the neighbour
// strides (0 in an unrefined dimension: a zero slope), lo/hi the row's extremes over x and y in
// the planes k − 1, k, k + 1 (plane_step apart; 0 without z), mo the largest sub-cell offsets.
// Branch-free and restrict-qualified, so the loop vectorises.
void limited_slopes_row(const double* __restrict u, Index wx, Index sy, Index sz, const double* __restrict lo,
                        const double* __restrict hi, Index plane_step, const double* mo, Index n,
                        double* __restrict out_x, double* __restrict out_y, double* __restrict out_z) {
  const double mo0 = mo[0], mo1 = mo[1], mo2 = mo[2];
  for (Index i = 0; i < n; ++i) {
    const double uc = u[i];
    const double s0 = mc_slope(u[i - wx], uc, u[i + wx]);
    const double s1 = mc_slope(u[i - sy], uc, u[i + sy]);
    const double s2 = mc_slope(u[i - sz], uc, u[i + sz]);
    // The largest |u_fine − u_coarse| the slopes produce (an unrefined dimension adds +0).
    const double deviation = ((0.0 + std::fabs(s0) * mo0) + std::fabs(s1) * mo1) + std::fabs(s2) * mo2;
    // Multi-dimensional bound: the sub-cells stay within the neighbourhood's extremes (the
    // per-dimension MC limit alone can overshoot in the corners).
    const double low = std::min(std::min(lo[i], lo[i + plane_step]), lo[i + 2 * plane_step]);
    const double high = std::max(std::max(hi[i], hi[i + plane_step]), hi[i + 2 * plane_step]);
    const double to_high = (high - uc) / deviation, to_low = (uc - low) / deviation;
    double alpha = 1.0;
    alpha = to_high < alpha ? to_high : alpha;
    alpha = to_low < alpha ? to_low : alpha;
    alpha = deviation > 0.0 ? alpha : 1.0;
    out_x[i] = s0 * alpha;
    out_y[i] = s1 * alpha;
    out_z[i] = s2 * alpha;
  }
}

}  // namespace

// ---- index helpers ----------------------------------------------------------------------------

Box face_box(const Box& cells, int dir) {
  if (cells.empty()) return {};
  Box faces = cells;
  faces.hi[dir] += 1;
  return faces;
}

std::vector<Box> box_difference(const Box& a, const Box& b) {
  if (a.empty()) return {};
  if (!a.intersects(b)) return {a};
  // Peel off the slabs of a below and above b, dimension by dimension; what is left is a ∩ b.
  std::vector<Box> pieces;
  Box rest = a;
  for (int d = 0; d < 3; ++d) {
    if (rest.lo[d] < b.lo[d]) {
      Box slab = rest;
      slab.hi[d] = b.lo[d] - 1;
      pieces.push_back(slab);
      rest.lo[d] = b.lo[d];
    }
    if (rest.hi[d] > b.hi[d]) {
      Box slab = rest;
      slab.lo[d] = b.hi[d] + 1;
      pieces.push_back(slab);
      rest.hi[d] = b.hi[d];
    }
  }
  return pieces;
}

std::vector<Box> subtract_boxes(const Box& a, const std::vector<Box>& cut) {
  std::vector<Box> pieces;
  if (!a.empty()) pieces.push_back(a);
  std::vector<Box> next;
  for (const Box& c : cut) {
    if (pieces.empty()) break;
    if (!c.intersects(a)) continue;  // (every piece lies in a: nothing to cut)
    next.clear();
    for (const Box& p : pieces) {
      if (!p.intersects(c)) {
        next.push_back(p);
        continue;
      }
      const std::vector<Box> left = box_difference(p, c);
      next.insert(next.end(), left.begin(), left.end());
    }
    pieces.swap(next);
  }
  return pieces;
}

bool aligned_to_ratio(const Box& fine, const IntVect& ratio) { return fine.coarsened(ratio).refined(ratio) == fine; }

IntVect refinement_ratio(const Level& coarse, const Level& fine) {
  IntVect ratio;
  for (int d = 0; d < 3; ++d) {
    const Index c = coarse.ratio_to_root()[d];
    const Index f = fine.ratio_to_root()[d];
    if (c < 1 || f < c || f % c != 0) throw std::invalid_argument("refinement_ratio: levels not nested");
    ratio[d] = f / c;
  }
  return ratio;
}

// ---- prolongation -------------------------------------------------------------------------------

void prolong(const FieldSet& coarse, FieldSet& fine, const Box& fine_region, const IntVect& ratio, int field_begin,
             int field_end) {
  prolong(coarse, fine, &fine_region, 1, ratio, field_begin, field_end);
}

void prolong(const FieldSet& coarse, FieldSet& fine, const std::vector<Box>& fine_regions, const IntVect& ratio,
             int field_begin, int field_end) {
  prolong(coarse, fine, fine_regions.data(), fine_regions.size(), ratio, field_begin, field_end);
}

void prolong(const FieldSet& coarse, FieldSet& fine, const Box* fine_regions, std::size_t num_regions,
             const IntVect& ratio, int field_begin, int field_end) {
  check_ratio(ratio, "prolong");
  check_fields(coarse, field_begin, field_end, "prolong");
  check_fields(fine, field_begin, field_end, "prolong");
  if (field_begin == field_end) return;
  // The coarse cells whose slopes are computed: the bounding box of the regions' coarse cells.
  Box cbox;
  bool any = false;
  for (std::size_t r = 0; r < num_regions; ++r) {
    const Box& region = fine_regions[r];
    if (region.empty()) continue;
    if (!fine.grown().contains(region)) throw std::invalid_argument("prolong: region outside the fine patch");
    const Box c = region.coarsened(ratio);
    for (int d = 0; d < 3; ++d) {
      cbox.lo[d] = any ? std::min(cbox.lo[d], c.lo[d]) : c.lo[d];
      cbox.hi[d] = any ? std::max(cbox.hi[d], c.hi[d]) : c.hi[d];
    }
    any = true;
  }
  if (!any) return;
  const IntVect width = stencil_width(ratio);
  if (!coarse.grown().contains(cbox.grown(width)))
    throw std::invalid_argument("prolong: coarse data do not cover the region and its slope stencil");

  const ArrayLayout& cl = coarse.layout();
  const ArrayLayout& fl = fine.layout();
  const Index cnx = cbox.length(0);
  const Index cny = cbox.length(1);
  const Index cnz = cbox.length(2);
  // The extremes of each coarse cell's 3×3×3 neighbourhood (3 or 1 per dimension), by separable
  // passes: over x into rows of the region grown in y and z, then over y into rows grown in z, and
  // over z in the slope loop. The same values as the minimum over the whole block, at 9 instead
  // of 27 comparisons a cell, and every loop runs along contiguous rows.
  const Index wx = width[0], wy = width[1], wz = width[2];
  const Index stride_y = wy * cl.stride[1], stride_z = wz * cl.stride[2];
  const Index gny = cny + 2 * wy, gnz = cnz + 2 * wz;
  // Most regions are thin ghost slabs of a few dozen fine cells (box32: 2.4 million of them over a
  // run, 52 fine cells each on average), where allocating the tables and the work block at every
  // call cost as much as the interpolation: one scratch block per thread, grown as needed and
  // never cleared (every entry used is written before it is read).
  std::size_t nfine = 0;
  for (std::size_t r = 0; r < num_regions; ++r)
    if (!fine_regions[r].empty())
      nfine += at(fine_regions[r].length(0) + fine_regions[r].length(1) + fine_regions[r].length(2));
  const std::size_t ncells = at(cbox.cells()), nx_rows = at(cnx * gny * gnz), nxy_rows = at(cnx * cny * gnz);
  const std::size_t need = 3 * ncells + 2 * nx_rows + 2 * nxy_rows + nfine;
  thread_local std::vector<double> scratch;
  thread_local std::vector<Index> scratch_cells;
  if (scratch.size() < need) scratch.resize(std::max(need, 2 * scratch.size()));
  if (scratch_cells.size() < nfine) scratch_cells.resize(std::max(nfine, 2 * scratch_cells.size()));
  double* const slope_x = scratch.data();
  double* const slope_y = slope_x + ncells;
  double* const slope_z = slope_y + ncells;
  double* const lo_x = slope_z + ncells;
  double* const hi_x = lo_x + nx_rows;
  double* const lo_xy = hi_x + nx_rows;
  double* const hi_xy = lo_xy + nxy_rows;

  // Per region, dimension and fine index: its coarse cell (relative to cbox.lo) and the offset of
  // its centre from the coarse centre in coarse widths, (m + 1/2)/r - 1/2 for sub-cell m. The
  // offsets of a coarse cell's sub-cells sum to zero, which makes the interpolation conservative.
  // The tables of the regions lie one after another (x, y, z of each).
  double max_offset[3];
  for (int d = 0; d < 3; ++d) max_offset[d] = double(ratio[d] - 1) / double(2 * ratio[d]);
  {
    Index* c = scratch_cells.data();
    double* o = hi_xy + nxy_rows;
    for (std::size_t r = 0; r < num_regions; ++r) {
      const Box& region = fine_regions[r];
      if (region.empty()) continue;
      for (int d = 0; d < 3; ++d) {
        const Index rd = ratio[d];
        for (Index i = region.lo[d]; i <= region.hi[d]; ++i) {
          const Index ic = floor_div(i, rd);
          *c++ = ic - cbox.lo[d];
          *o++ = (double(i - ic * rd) + 0.5) / double(rd) - 0.5;
        }
      }
    }
  }

  for (int f = field_begin; f < field_end; ++f) {
    const double* u = coarse.field(f);
    for (Index k = 0; k < gnz; ++k)
      for (Index j = 0; j < gny; ++j) {
        const double* row = u + cl.index(cbox.lo[0], cbox.lo[1] - wy + j, cbox.lo[2] - wz + k);
        double* lo = lo_x + (k * gny + j) * cnx;
        double* hi = hi_x + (k * gny + j) * cnx;
        for (Index i = 0; i < cnx; ++i) {
          const double a = row[i - wx], b = row[i], c = row[i + wx];
          lo[i] = std::min(std::min(a, b), c);
          hi[i] = std::max(std::max(a, b), c);
        }
      }
    for (Index k = 0; k < gnz; ++k)
      for (Index j = 0; j < cny; ++j) {
        const double* lo_a = lo_x + (k * gny + j) * cnx;  // row j − wy of the grown rows
        const double* hi_a = hi_x + (k * gny + j) * cnx;
        const Index up = 2 * wy * cnx;
        double* lo = lo_xy + (k * cny + j) * cnx;
        double* hi = hi_xy + (k * cny + j) * cnx;
        for (Index i = 0; i < cnx; ++i) {
          lo[i] = std::min(std::min(lo_a[i], lo_a[i + up / 2]), lo_a[i + up]);
          hi[i] = std::max(std::max(hi_a[i], hi_a[i + up / 2]), hi_a[i + up]);
        }
      }
    // Limited slopes of every coarse cell of the box. In an unrefined dimension the stride is 0:
    // its slope is 0 and it adds nothing to the deviation.
    for (Index k = 0; k < cnz; ++k)
      for (Index j = 0; j < cny; ++j) {
        const double* row = u + cl.index(cbox.lo[0], cbox.lo[1] + j, cbox.lo[2] + k);
        const Index plane = cny * cnx;
        const double* lo_a = lo_xy + (k * cny + j) * cnx;  // plane k − wz of the grown planes
        const double* hi_a = hi_xy + (k * cny + j) * cnx;
        const std::size_t n0 = at((k * cny + j) * cnx);
        double* out_x = slope_x + n0;
        double* out_y = slope_y + n0;
        double* out_z = slope_z + n0;
        limited_slopes_row(row, wx, stride_y, stride_z, lo_a, hi_a, wz * plane, max_offset, cnx, out_x, out_y, out_z);
      }

    // u_fine = u_coarse + Σ_d slope_d · offset_d, region by region.
    double* v = fine.field(f);
    const Index* cells = scratch_cells.data();
    const double* offsets = hi_xy + nxy_rows;
    for (std::size_t r = 0; r < num_regions; ++r) {
      const Box& fine_region = fine_regions[r];
      if (fine_region.empty()) continue;
      const Index fnx = fine_region.length(0), fny = fine_region.length(1), fnz = fine_region.length(2);
      const std::array<const Index*, 3> cell{cells, cells + fnx, cells + fnx + fny};
      const std::array<const double*, 3> offset{offsets, offsets + fnx, offsets + fnx + fny};
      cells += fnx + fny + fnz;
      offsets += fnx + fny + fnz;
      for (Index k = fine_region.lo[2]; k <= fine_region.hi[2]; ++k) {
        const std::size_t tk = at(k - fine_region.lo[2]);
        const Index kc = cell[2][tk];
        const double oz = offset[2][tk];
        for (Index j = fine_region.lo[1]; j <= fine_region.hi[1]; ++j) {
          const std::size_t tj = at(j - fine_region.lo[1]);
          const Index jc = cell[1][tj];
          const double oy = offset[1][tj];
          const std::size_t base = at((kc * cny + jc) * cnx);
          const double* urow = u + cl.index(cbox.lo[0], cbox.lo[1] + jc, cbox.lo[2] + kc);
          const double* sx = slope_x + base;
          const double* sy = slope_y + base;
          const double* sz = slope_z + base;
          double* row = v + fl.index(fine_region.lo[0], j, k);
          const Index* ic = cell[0];
          const double* ox = offset[0];
          for (Index i = 0; i < fnx; ++i) {
            const Index c = ic[i];
            row[i] = urow[c] + ((sx[c] * ox[i] + sy[c] * oy) + sz[c] * oz);
          }
        }
      }
    }
  }
}

// ---- restriction ------------------------------------------------------------------------------

void restrict_average(const FieldSet& fine, FieldSet& coarse, const Box& coarse_region, const IntVect& ratio,
                      int field_begin, int field_end) {
  check_ratio(ratio, "restrict_average");
  check_fields(coarse, field_begin, field_end, "restrict_average");
  check_fields(fine, field_begin, field_end, "restrict_average");
  if (coarse_region.empty() || field_begin == field_end) return;
  if (!coarse.grown().contains(coarse_region))
    throw std::invalid_argument("restrict_average: region outside the coarse patch");
  if (!fine.interior().contains(coarse_region.refined(ratio)))
    throw std::invalid_argument("restrict_average: region not covered by the fine interior");

  const Index r0 = ratio[0], r1 = ratio[1], r2 = ratio[2];
  const double inv_cells = 1.0 / double(r0 * r1 * r2);
  const Index ncx = coarse_region.length(0);
  std::vector<double> sum(at(ncx));
  const ArrayLayout& fl = fine.layout();
  const ArrayLayout& cl = coarse.layout();
  for (int f = field_begin; f < field_end; ++f) {
    const double* u = fine.field(f);
    double* v = coarse.field(f);
    for (Index kc = coarse_region.lo[2]; kc <= coarse_region.hi[2]; ++kc)
      for (Index jc = coarse_region.lo[1]; jc <= coarse_region.hi[1]; ++jc) {
        std::fill(sum.begin(), sum.end(), 0.0);
        // Fine rows of this coarse row, each summed in r0-cell groups.
        for (Index k = kc * r2; k < (kc + 1) * r2; ++k)
          for (Index j = jc * r1; j < (jc + 1) * r1; ++j) {
            const double* row = u + fl.index(coarse_region.lo[0] * r0, j, k);
            for (Index i = 0; i < ncx; ++i) {
              double s = 0.0;
              for (Index m = 0; m < r0; ++m) s += row[i * r0 + m];
              sum[at(i)] += s;
            }
          }
        double* out = v + cl.index(coarse_region.lo[0], jc, kc);
        for (Index i = 0; i < ncx; ++i) out[i] = sum[at(i)] * inv_cells;
      }
  }
}

// ---- time interpolation -------------------------------------------------------------------------

void interpolate_time(const FieldSet& old_state, const FieldSet& new_state, double alpha, FieldSet& out,
                      const Box& region) {
  if (old_state.num_fields() != out.num_fields() || new_state.num_fields() != out.num_fields())
    throw std::invalid_argument("interpolate_time: field sets differ in their fields");
  if (region.empty()) return;
  if (!old_state.grown().contains(region) || !new_state.grown().contains(region) || !out.grown().contains(region))
    throw std::invalid_argument("interpolate_time: region outside a field set");
  const double beta = 1.0 - alpha;
  const Index nx = region.length(0);
  for (int f = 0; f < out.num_fields(); ++f)
    for (Index k = region.lo[2]; k <= region.hi[2]; ++k)
      for (Index j = region.lo[1]; j <= region.hi[1]; ++j) {
        const double* a = old_state.field(f) + old_state.layout().index(region.lo[0], j, k);
        const double* b = new_state.field(f) + new_state.layout().index(region.lo[0], j, k);
        double* o = out.field(f) + out.layout().index(region.lo[0], j, k);
        for (Index i = 0; i < nx; ++i) o[i] = beta * a[i] + alpha * b[i];
      }
}

// ---- whole-level restriction ----------------------------------------------------------------------

void average_down(const Level& fine, Level& coarse, int field_begin, int field_end) {
  const IntVect ratio = refinement_ratio(coarse, fine);
  if (field_begin < 0 || field_end < field_begin || field_end > fine.num_fields() || field_end > coarse.num_fields())
    throw std::invalid_argument("average_down: field range outside the levels' fields");
  // Each fine patch is averaged on its own rank into a buffer over its coarsened box, and the
  // buffers are copied into the coarse patches they overlap (locally or by message).
  std::vector<FieldSet> averaged(at(fine.num_patches()));
  for (int p : fine.local_patches()) {
    if (!aligned_to_ratio(fine.box(p), ratio)) throw std::invalid_argument("average_down: fine box not aligned");
    const Box cbox = fine.box(p).coarsened(ratio);
    averaged[at(p)] = FieldSet(cbox, {0, 0, 0}, field_end);
    restrict_average(fine.data(p), averaged[at(p)], cbox, ratio, field_begin, field_end);
  }
  std::vector<CopyOp> ops;
  std::vector<int> near;
  for (int p = 0; p < fine.num_patches(); ++p) {
    const Box cbox = fine.box(p).coarsened(ratio);
    coarse.box_index().query(cbox, near);
    for (int q : near) {
      const Box region = intersect(cbox, coarse.box(q));
      if (!region.empty()) ops.push_back({p, q, region, {0, 0, 0}});
    }
  }
  exchange(
      ops, fine.owner(), [&](int p) { return fine.is_local(p) ? &averaged[at(p)] : nullptr; }, coarse.owner(),
      [&](int q) { return coarse.is_local(q) ? &coarse.data(q) : nullptr; }, field_begin, field_end, coarse.comm());
}

// ---- flux register ------------------------------------------------------------------------------

FluxRegister::FluxRegister(const std::vector<Box>& coarse_boxes, const std::vector<int>& coarse_owner,
                           const std::vector<Box>& fine_boxes, const std::vector<int>& fine_owner,
                           const IntVect& ratio, const Box& coarse_domain, const std::array<bool, 3>& periodic,
                           const std::array<double, 3>& coarse_dx, int num_fields, const Comm& comm)
    : ratio_(ratio), num_fields_(num_fields), comm_(comm) {
  check_ratio(ratio, "FluxRegister");
  if (num_fields < 1) throw std::invalid_argument("FluxRegister: no fields");
  if (coarse_owner.size() != coarse_boxes.size() || fine_owner.size() != fine_boxes.size())
    throw std::invalid_argument("FluxRegister: one owner per box");

  // Areas and volume: A_c = Π_{e≠d} Δx_e, A_f = Π_{e≠d} Δx_e / r_e, V_c = Π Δx_e.
  double volume = 1.0;
  for (int e = 0; e < 3; ++e) volume *= coarse_dx[at(e)];
  inv_volume_ = 1.0 / volume;
  for (int d = 0; d < 3; ++d) {
    coarse_area_[d] = 1.0;
    fine_area_[d] = 1.0;
    for (int e = 0; e < 3; ++e) {
      if (e == d) continue;
      coarse_area_[d] *= coarse_dx[at(e)];
      fine_area_[d] *= coarse_dx[at(e)] / double(ratio[e]);
    }
  }

  std::vector<Box> covered;  // the fine boxes in coarse index space
  for (const Box& b : fine_boxes) {
    if (!aligned_to_ratio(b, ratio)) throw std::invalid_argument("FluxRegister: fine box not aligned to the ratio");
    covered.push_back(b.coarsened(ratio));
  }
  // Periodic images: shifts by the domain length in the periodic dimensions.
  const std::vector<IntVect> shifts = periodic_shifts(periodic, coarse_domain);
  const BoxIndex coarse_index(coarse_boxes), covered_index(covered);
  std::vector<int> near;
  std::vector<Box> nearby;

  // The interface: for each fine patch and side, the layer of coarse cells just outside its
  // coarsened box, taken into the domain (periodic image or dropped), minus the covered cells, cut
  // by the coarse boxes.
  for (std::size_t p = 0; p < fine_boxes.size(); ++p) {
    const Box& cbox = covered[p];
    for (int dir = 0; dir < 3; ++dir) {
      if (ratio[dir] == 1) continue;
      for (int side = 0; side < 2; ++side) {
        Box layer = cbox;
        layer.lo[dir] = layer.hi[dir] = side == 0 ? cbox.lo[dir] - 1 : cbox.hi[dir] + 1;
        for (const IntVect& shift : shifts) {
          const Box inside = intersect(layer.shifted(shift), coarse_domain);
          if (inside.empty()) continue;
          covered_index.query(inside, near);
          nearby.clear();
          for (int q : near) nearby.push_back(covered[static_cast<std::size_t>(q)]);
          for (const Box& uncovered : subtract_boxes(inside, nearby)) {
            Index found = 0;
            coarse_index.query(uncovered, near);
            for (int qi : near) {
              const std::size_t q = static_cast<std::size_t>(qi);
              const Box cells = intersect(uncovered, coarse_boxes[q]);
              if (cells.empty()) continue;
              found += cells.cells();
              interfaces_.push_back({dir, side, static_cast<int>(p), static_cast<int>(q), cells, shift});
              coarse_owner_.push_back(coarse_owner[q]);
              fine_owner_.push_back(fine_owner[p]);
            }
            if (found != uncovered.cells())
              throw std::invalid_argument("FluxRegister: fine level not nested in the coarse level");
          }
        }
      }
    }
  }

  const int me = comm_.rank();
  by_coarse_.resize(coarse_boxes.size());
  by_fine_.resize(fine_boxes.size());
  coarse_sum_.resize(interfaces_.size());
  fine_at_coarse_.resize(interfaces_.size());
  fine_sum_.resize(interfaces_.size());
  for (std::size_t n = 0; n < interfaces_.size(); ++n) {
    const Interface& face = interfaces_[n];
    if (coarse_owner_[n] == me) {
      by_coarse_[at(face.coarse_patch)].push_back(static_cast<int>(n));
      coarse_sum_[n] = FieldSet(face.cells, {0, 0, 0}, num_fields_);
      fine_at_coarse_[n] = FieldSet(face.cells, {0, 0, 0}, num_fields_);
    }
    if (fine_owner_[n] == me) {
      by_fine_[at(face.fine_patch)].push_back(static_cast<int>(n));
      fine_sum_[n] = FieldSet(face.cells, {0, 0, 0}, num_fields_);
    }
  }
}

namespace {
std::array<bool, 3> periodic_dims(const Level& level) {
  const Geometry& g = level.geometry();
  return {g.active(0) && g.periodic(0), g.active(1) && g.periodic(1), g.active(2) && g.periodic(2)};
}
}  // namespace

FluxRegister::FluxRegister(const Level& coarse, const Level& fine, int num_fields)
    : FluxRegister(coarse.boxes(), coarse.owner(), fine.boxes(), fine.owner(), refinement_ratio(coarse, fine),
                   coarse.domain(), periodic_dims(coarse), {coarse.dx(0), coarse.dx(1), coarse.dx(2)}, num_fields,
                   coarse.comm()) {}

void FluxRegister::claim_memory(MemoryLedger* ledger, const std::string& kind) {
  memory_ = MemoryClaim(ledger);
  for (const auto* sums : {&coarse_sum_, &fine_at_coarse_, &fine_sum_})
    for (const FieldSet& f : *sums) memory_.add(kind, f.bytes());
}

Index FluxRegister::num_faces() const {
  Index n = 0;
  for (const Interface& face : interfaces_) n += face.cells.cells();
  return n;
}

void FluxRegister::reset() {
  for (auto* sums : {&coarse_sum_, &fine_at_coarse_, &fine_sum_})
    for (FieldSet& s : *sums) std::fill(s.raw().begin(), s.raw().end(), 0.0);
}

void FluxRegister::check_patch(const std::vector<std::vector<int>>& by_patch, int patch, int dir,
                               const char* what) const {
  if (patch < 0 || at(patch) >= by_patch.size())
    throw std::invalid_argument(std::string("FluxRegister::") + what + ": no such patch");
  if (dir < 0 || dir > 2) throw std::invalid_argument(std::string("FluxRegister::") + what + ": no such direction");
}

void FluxRegister::add_coarse(int coarse_patch, int dir, const Box& faces, const double* flux, double dt) {
  check_patch(by_coarse_, coarse_patch, dir, "add_coarse");
  const ArrayLayout fl(faces, {0, 0, 0});
  const Index field_stride = faces.cells();
  const double weight = dt * coarse_area_[dir];
  for (int n : by_coarse_[at(coarse_patch)]) {
    const Interface& face = interfaces_[at(n)];
    if (face.dir != dir) continue;
    // The face between the uncovered cell and the fine region: its high face on side 0, low on side 1.
    const IntVect to_face = face.side == 0 ? unit(dir) : IntVect{0, 0, 0};
    if (!faces.contains(face.cells.shifted(to_face)))
      throw std::invalid_argument("FluxRegister::add_coarse: flux array misses interface faces");
    FieldSet& sum = coarse_sum_[at(n)];
    for (int m = 0; m < num_fields_; ++m) {
      const double* fm = flux + m * field_stride;
      for_each_cell(face.cells, [&](Index i, Index j, Index k) {
        sum(m, i, j, k) += weight * fm[fl.index(i + to_face[0], j + to_face[1], k + to_face[2])];
      });
    }
  }
}

void FluxRegister::add_fine(int fine_patch, int dir, const Box& faces, const double* flux, double dt) {
  check_patch(by_fine_, fine_patch, dir, "add_fine");
  const ArrayLayout fl(faces, {0, 0, 0});
  const Index field_stride = faces.cells();
  const double weight = dt * fine_area_[dir];
  // The r^(d-1) fine faces on one coarse face: a 1 × r_e × r_e' box of faces.
  IntVect sub = ratio_;
  sub[dir] = 1;
  for (int n : by_fine_[at(fine_patch)]) {
    const Interface& face = interfaces_[at(n)];
    if (face.dir != dir) continue;
    // Coarse faces in the fine patch's (unshifted) coarsened index space, then fine faces.
    Box coarse_faces = face.cells.shifted(IntVect{0, 0, 0} - face.shift);
    if (face.side == 0) coarse_faces = coarse_faces.shifted(unit(dir));
    Box fine_faces = coarse_faces.refined(ratio_);
    fine_faces.lo[dir] = fine_faces.hi[dir] = coarse_faces.lo[dir] * ratio_[dir];
    if (!faces.contains(fine_faces))
      throw std::invalid_argument("FluxRegister::add_fine: flux array misses interface faces");
    const IntVect cells_to_faces = coarse_faces.lo - face.cells.lo;
    FieldSet& sum = fine_sum_[at(n)];
    for (int m = 0; m < num_fields_; ++m) {
      const double* fm = flux + m * field_stride;
      for_each_cell(face.cells, [&](Index i, Index j, Index k) {
        const IntVect first{(i + cells_to_faces[0]) * ratio_[0], (j + cells_to_faces[1]) * ratio_[1],
                            (k + cells_to_faces[2]) * ratio_[2]};
        double total = 0.0;
        for_each_cell(Box{first, first + sub - IntVect{1, 1, 1}},
                      [&](Index a, Index b, Index c) { total += fm[fl.index(a, b, c)]; });
        sum(m, i, j, k) += weight * total;
      });
    }
  }
}

void FluxRegister::communicate() {
  std::vector<CopyOp> ops;
  ops.reserve(interfaces_.size());
  for (std::size_t n = 0; n < interfaces_.size(); ++n)
    ops.push_back({static_cast<int>(n), static_cast<int>(n), interfaces_[n].cells, {0, 0, 0}});
  const int me = comm_.rank();
  exchange(
      ops, fine_owner_, [&](int n) { return fine_owner_[at(n)] == me ? &fine_sum_[at(n)] : nullptr; }, coarse_owner_,
      [&](int n) { return coarse_owner_[at(n)] == me ? &fine_at_coarse_[at(n)] : nullptr; }, 0, num_fields_, comm_);
}

void FluxRegister::apply(int coarse_patch, FieldSet& coarse, int field_begin) const {
  check_patch(by_coarse_, coarse_patch, 0, "apply");
  if (field_begin < 0 || field_begin + num_fields_ > coarse.num_fields())
    throw std::invalid_argument("FluxRegister::apply: field range outside the field set");
  for (int n : by_coarse_[at(coarse_patch)]) {
    const Interface& face = interfaces_[at(n)];
    if (!coarse.grown().contains(face.cells)) throw std::invalid_argument("FluxRegister::apply: wrong patch data");
    // The uncovered cell below the fine region lost dt·A·F_c through its high face and must lose
    // the fine flux instead: +(C − F)/V; above the fine region the signs flip.
    const double sign = face.side == 0 ? 1.0 : -1.0;
    const FieldSet& c_sum = coarse_sum_[at(n)];
    const FieldSet& f_sum = fine_at_coarse_[at(n)];
    for (int m = 0; m < num_fields_; ++m)
      for_each_cell(face.cells, [&](Index i, Index j, Index k) {
        coarse(field_begin + m, i, j, k) += sign * (c_sum(m, i, j, k) - f_sum(m, i, j, k)) * inv_volume_;
      });
  }
}

double FluxRegister::correction(int n, int m, Index i, Index j, Index k) const {
  if (n < 0 || at(n) >= interfaces_.size() || coarse_sum_[at(n)].num_fields() == 0)
    throw std::invalid_argument("FluxRegister::correction: interface not held here");
  const double sign = interfaces_[at(n)].side == 0 ? 1.0 : -1.0;
  return sign * (coarse_sum_[at(n)](m, i, j, k) - fine_at_coarse_[at(n)](m, i, j, k)) * inv_volume_;
}

Box FluxRegister::fine_cells(int n, const IntVect& cell) const {
  if (n < 0 || at(n) >= interfaces_.size()) throw std::invalid_argument("FluxRegister::fine_cells: no such interface");
  const Interface& face = interfaces_[at(n)];
  if (!face.cells.contains(cell)) throw std::invalid_argument("FluxRegister::fine_cells: cell not on the interface");
  const int dir = face.dir;
  // The cell's image next to the fine patch's coarsened box, then that coarse cell refined, cut to
  // the one fine layer across the face: the first fine layer above the cell (side 0), the last
  // below it (side 1).
  const IntVect image = cell - face.shift;
  Box fine = Box{image, image}.refined(ratio_);
  fine.lo[dir] = fine.hi[dir] = face.side == 0 ? (image[dir] + 1) * ratio_[dir] : image[dir] * ratio_[dir] - 1;
  return fine;
}

void FluxRegister::reflux(Level& coarse, int field_begin) {
  if (at(coarse.num_patches()) != by_coarse_.size())
    throw std::invalid_argument("FluxRegister::reflux: not the register's coarse level");
  communicate();
  for (int q : coarse.local_patches()) apply(q, coarse.data(q), field_begin);
}

}  // namespace strata
