// Inter-level operators of the AMR hierarchy: limited conservative prolongation, restriction by
// volume average, time interpolation, and the flux register for refluxing (Berger & Colella 1989).
#pragma once

// Every field of a FieldSet is treated as a conserved cell average; which fields are passed (and
// whether they are conserved quantities) is the caller's business. A refinement ratio has r[d] > 1
// in the active dimensions (2 or 4) and 1 in the unused ones; "active" below means r[d] > 1.

#include <array>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"
#include "strata/core/memory.hpp"
#include "strata/parallel/comm.hpp"

namespace strata {

class Level;

// ---- index helpers ----------------------------------------------------------------------------

// The faces of the cells of `cells` normal to `dir`: face index i along dir is the low face of cell
// i, so the face box is `cells` with hi[dir] + 1.
Box face_box(const Box& cells, int dir);

// a \ b as at most six disjoint boxes (a itself when they do not meet, nothing when b covers a).
std::vector<Box> box_difference(const Box& a, const Box& b);

// a minus the union of `cut`, as disjoint boxes.
std::vector<Box> subtract_boxes(const Box& a, const std::vector<Box>& cut);

// True when `fine` is a whole number of coarse cells: fine == fine.coarsened(r).refined(r).
bool aligned_to_ratio(const Box& fine, const IntVect& ratio);

// The ratio between two levels, per dimension (fine.ratio_to_root / coarse.ratio_to_root).
IntVect refinement_ratio(const Level& coarse, const Level& fine);

// ---- operators on one patch's arrays ----------------------------------------------------------

// Conservative, limited, linear interpolation from the coarse cells to the fine cells of
// `fine_region` (fine index space, any part of fine's grown box), fields [field_begin, field_end).
// Per coarse cell and field: the MC-limited central slope in each active dimension, then all slopes
// scaled by one factor ≤ 1 so that no fine value leaves the [min, max] of the coarse cell's 3^d
// neighbourhood. The r^d fine values of a coarse cell average to it (to round-off) and linear data
// are reproduced exactly. `coarse` must hold fine_region.coarsened(ratio) grown by 1 cell in the
// active dimensions. Throws std::invalid_argument on a bad region, ratio or field range.
void prolong(const FieldSet& coarse, FieldSet& fine, const Box& fine_region, const IntVect& ratio,
             int field_begin, int field_end);
// The same for several disjoint regions: the fine values of prolong of each region in turn, bit for
// bit, with the slopes of the coarse cells computed once over the bounding box of the regions'
// coarse cells (so `coarse` must hold that box grown by 1 cell; the values of its cells outside
// the regions' stencils are read but do not reach any fine cell). Worth it when the regions are
// small and close (one call instead of one per region), not when the box is mostly empty.
void prolong(const FieldSet& coarse, FieldSet& fine, const std::vector<Box>& fine_regions, const IntVect& ratio,
             int field_begin, int field_end);
void prolong(const FieldSet& coarse, FieldSet& fine, const Box* fine_regions, std::size_t num_regions,
             const IntVect& ratio, int field_begin, int field_end);

// Volume average of the fine cells onto the coarse cells of `coarse_region` (coarse index space),
// fields [field_begin, field_end). coarse_region.refined(ratio) must lie in fine's interior.
void restrict_average(const FieldSet& fine, FieldSet& coarse, const Box& coarse_region, const IntVect& ratio,
                      int field_begin, int field_end);

// out = (1 - alpha) old_state + alpha new_state on `region`, every field (ghost zones at a fine
// time between two coarse times). The three sets have the same number of fields and hold region.
void interpolate_time(const FieldSet& old_state, const FieldSet& new_state, double alpha, FieldSet& out,
                      const Box& region);

// ---- operators on whole levels (through the exchange interface) -------------------------------

// Restriction of every fine patch onto the coarse cells it covers, fields [field_begin, field_end),
// whichever ranks own the patches. Collective over the levels' communicator.
void average_down(const Level& fine, Level& coarse, int field_begin, int field_end);

// ---- refluxing --------------------------------------------------------------------------------

// The flux register of one coarse–fine interface set (fine level L+1 and its parent L). For every
// coarse face between a coarse cell covered by L+1 and an uncovered one it accumulates
//   C = Σ (coarse steps)           dt_c · A_c · F_c
//   F = Σ (fine sub-steps, faces)  dt_f · A_f · F_f   (the r^(d-1) fine faces on the coarse face),
// and reflux adds ±(C − F) / V_c to the uncovered coarse cell (V_c its volume), which replaces the
// coarse flux by the fine one there: with restriction of the covered cells, the composite solution
// changes only by the fluxes through the domain boundary (exact conservation, to round-off).
//
// Flux arrays (add_coarse / add_fine): the fluxes of one patch in direction `dir` in +dir
// orientation, on a face box `faces` (normally face_box(patch box, dir)), face i along dir being the
// low face of cell i; num_fields() arrays one after another, each faces.cells() long, x fastest:
//   flux[n * faces.cells() + (i - lo0) + nx * ((j - lo1) + ny * (k - lo2))]   for field n.
// `dt` is the weight of the flux in the update (the time step, times any factor such as 1/a).
//
// Use per coarse step: reset(); add_coarse for each local coarse patch and direction; for each fine
// sub-step add_fine for each local fine patch and direction; after restriction reflux(coarse level).
// Fine and coarse patches may live on different ranks: reflux (communicate) moves the fine sums to
// the owners of the coarse cells. Periodic images are followed across periodic faces.
class FluxRegister {
 public:
  // One piece of the interface: the uncovered coarse cells `cells` (coarse patch coarse_patch's
  // index space, inside the domain) whose face normal to `dir` borders fine patch fine_patch, on
  // that patch's `side` (0: the cells are below the fine patch, 1: above). `shift` is the periodic
  // image: cells - shift are the cells next to the fine patch's coarsened box.
  struct Interface {
    int dir = 0;
    int side = 0;
    int fine_patch = 0;
    int coarse_patch = 0;
    Box cells;
    IntVect shift{0, 0, 0};
  };

  // Boxes and owners of both levels (fine boxes in fine index space, aligned to `ratio`), the coarse
  // domain box and its periodic dimensions, and the coarse cell size (for A_c, A_f and V_c).
  // Throws std::invalid_argument if a fine box is not aligned or the fine level is not nested in the
  // coarse one (an interface cell inside the domain that no coarse box covers).
  FluxRegister(const std::vector<Box>& coarse_boxes, const std::vector<int>& coarse_owner,
               const std::vector<Box>& fine_boxes, const std::vector<int>& fine_owner, const IntVect& ratio,
               const Box& coarse_domain, const std::array<bool, 3>& periodic, const std::array<double, 3>& coarse_dx,
               int num_fields, const Comm& comm);
  // The same from two levels of a hierarchy (periodic where the geometry is, in active dimensions).
  FluxRegister(const Level& coarse, const Level& fine, int num_fields);

  const std::vector<Interface>& interfaces() const { return interfaces_; }
  // Claim the bytes of the register's sums in `ledger` under `kind` (given back when the register
  // goes); a register never claimed is not counted.
  void claim_memory(MemoryLedger* ledger, const std::string& kind);
  Index num_faces() const;  // coarse faces on the interface, all ranks
  int num_fields() const { return num_fields_; }
  const IntVect& ratio() const { return ratio_; }
  // Whether local coarse (fine) patch p has faces on the interface: only then need its fluxes be
  // captured and added.
  bool has_coarse_faces(int p) const { return !by_coarse_[static_cast<std::size_t>(p)].empty(); }
  bool has_fine_faces(int p) const { return !by_fine_[static_cast<std::size_t>(p)].empty(); }

  // Zero every sum (start of a coarse step).
  void reset();
  // Accumulate dt · A_c · flux of local coarse patch `coarse_patch` on its interface faces.
  void add_coarse(int coarse_patch, int dir, const Box& faces, const double* flux, double dt);
  // Accumulate dt · A_f · flux of local fine patch `fine_patch` (one sub-step) on its interface faces.
  void add_fine(int fine_patch, int dir, const Box& faces, const double* flux, double dt);
  // Collective: bring the fine sums to the owners of the coarse cells.
  void communicate();
  // Add the corrections of local coarse patch `coarse_patch` to fields [field_begin, field_begin +
  // num_fields()) of `coarse` (its data), after communicate().
  void apply(int coarse_patch, FieldSet& coarse, int field_begin = 0) const;
  // Collective: communicate(), then apply() on every local patch of `coarse`.
  void reflux(Level& coarse, int field_begin = 0);
  // The sums of interface n on its coarse owner, over its cells (after communicate()): C, the
  // coarse Σ dt·A_c·flux, and F, the fine Σ dt·A_f·flux brought there; 1/V_c. For corrections
  // that are not a flux difference (the mass-flux gravity energy source, src/driver/gravity.cpp).
  const FieldSet& coarse_sum(int n) const { return coarse_sum_[static_cast<std::size_t>(n)]; }
  const FieldSet& fine_sum_at_coarse(int n) const { return fine_at_coarse_[static_cast<std::size_t>(n)]; }
  double inverse_coarse_volume() const { return inv_volume_; }
  // The correction apply() adds to field m of coarse cell (i, j, k) of interface n, on its coarse
  // owner after communicate(): ±(C − F)/V_c.
  double correction(int n, int m, Index i, Index j, Index k) const;
  // The fine cells (in fine patch interfaces()[n].fine_patch's index space) just inside the fine
  // level behind the face of interface n's coarse cell `cell`: the 1 × r × r layer whose fine
  // faces make up that coarse face. A conserved amount moved across the face goes to them.
  Box fine_cells(int n, const IntVect& cell) const;

 private:
  void check_patch(const std::vector<std::vector<int>>& by_patch, int patch, int dir, const char* what) const;

  IntVect ratio_;
  int num_fields_ = 0;
  Comm comm_;
  double coarse_area_[3] = {0, 0, 0};  // A_c per direction
  double fine_area_[3] = {0, 0, 0};    // A_f per direction
  double inv_volume_ = 0;              // 1 / V_c
  std::vector<Interface> interfaces_;
  std::vector<int> coarse_owner_;  // per interface
  std::vector<int> fine_owner_;    // per interface
  std::vector<std::vector<int>> by_coarse_;  // interfaces of each coarse patch (filled where local)
  std::vector<std::vector<int>> by_fine_;    // interfaces of each fine patch (filled where local)
  // Per interface, over its cells (num_fields each): C and the received F on the coarse owner,
  // the accumulating F on the fine owner; empty elsewhere.
  std::vector<FieldSet> coarse_sum_;
  std::vector<FieldSet> fine_at_coarse_;
  std::vector<FieldSet> fine_sum_;
  MemoryClaim memory_;
};

}  // namespace strata
