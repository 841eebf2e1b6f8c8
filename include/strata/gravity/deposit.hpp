// Particle–mesh coupling (Hockney & Eastwood 1988, ch. 5): deposit of particle mass onto the
// cells of a level with a cloud-in-cell (CIC) or triangular-shaped-cloud (TSC) kernel, and the
// interpolation of a cell-centred field (the acceleration) back to the particles with the SAME
// kernel. Using one kernel both ways makes interpolation the transpose of the deposit, so with a
// symmetric Green's function and an antisymmetric gradient stencil a particle feels no force
// from its own mass and pair forces are equal and opposite (momentum is conserved).
//
// Kernels, per active dimension, in cell units s = (x − lo)/Δx with cell i centred at i + ½:
//   CIC: the two cells nearest x share 1 − f and f, f the offset from the left cell's centre;
//   TSC: the nearest cell i gets ¾ − u², its neighbours ½(½ ∓ u)², u = s − (i + ½) ∈ [−½, ½).
// Both reach one cell beyond the particle's own cell; unused dimensions (one cell, no ghosts)
// take weight 1 in their single cell, so 1D and 2D problems deposit and interpolate only along
// their active dimensions. Density is mass over the full cell volume Δx Δy Δz (the unused
// extents being the domain's), so Σ ρ ΔV over a level equals the deposited mass.
#pragma once

#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/mesh/level.hpp"
#include "strata/parallel/exchange.hpp"
#include "strata/particles/particles.hpp"

namespace strata::gravity {

enum class DepositKernel { CIC, TSC };

DepositKernel deposit_kernel_from_string(const std::string& name);  // "cic" | "tsc"; throws std::invalid_argument
const char* to_string(DepositKernel k);

// The cells one kernel reaches beyond a particle's cell (1 for CIC and TSC): the ghost width the
// interpolated field needs; the deposit's internal ghost layer is twice as wide (see deposit).
constexpr Index kernel_reach(DepositKernel) { return 1; }

// One dimension of the kernel at cell coordinate s (position in cell units from the level's lo),
// for a particle whose cell is `cell` (normally floor(s); see cell_of for the high-face rule):
// the weights go to cells first .. first + count − 1. Weights sum to 1 (to round-off) and are
// non-negative.
struct KernelWeights1D {
  Index first = 0;
  int count = 1;
  double w[3] = {1.0, 0.0, 0.0};
};
inline KernelWeights1D kernel_weights(DepositKernel kernel, double s, Index cell) {
  KernelWeights1D k;
  // Offset of the particle from the centre of its own cell, in cells: within [−½, ½) but for a
  // position rounded onto the high face (cell_of puts it in the last cell), hence the clamps.
  const double u = s - (double(cell) + 0.5);
  if (kernel == DepositKernel::TSC) {
    const double t = std::clamp(u, -0.5, 0.5);
    const double left = 0.5 - t, right = 0.5 + t;
    k.first = cell - 1;
    k.count = 3;
    k.w[0] = 0.5 * left * left;
    k.w[1] = 0.75 - t * t;
    k.w[2] = 0.5 * right * right;
  } else {
    // The two cells whose centres bracket the particle: f is the offset from the left centre.
    double f = u;
    k.first = cell;
    if (f < 0.0) {
      k.first = cell - 1;
      f += 1.0;
    }
    f = std::clamp(f, 0.0, 1.0);
    k.count = 2;
    k.w[0] = 1.0 - f;
    k.w[1] = f;
  }
  return k;
}


// Whether to overwrite the target field's interior or add the particle density to it (gas density
// already there: the total density of the Poisson source).
enum class DepositMode { Replace, Add };

// Collective over level.comm(). Deposits the mass of every particle whose cloud reaches a patch
// of `level` as density into field `field` of every local patch's interior:
//  1. each particle whose (periodically wrapped) cell lies in patch p of this level — its own
//     level's particles and those of finer levels, which lie inside coarser patches too — is
//     deposited into a scratch copy of p grown by 2 × kernel_reach ghost cells; a particle in no
//     patch but within kernel_reach cells of one (a coarser level's particle next to this level's
//     coarse–fine boundary, or such a boundary's periodic image) goes into the scratch of the
//     lowest-numbered such patch. Particles held by another rank than that patch's owner (finer
//     or coarser particles over a patch owned elsewhere) are sent there first;
//  2. the scratch ghost cells are added, once each, onto the interior cells they cover: of a
//     neighbour patch, of the patch itself or of a periodic image (exchange_add). Contributions
//     falling outside the level's patches (beyond a non-periodic face of the domain, or on the
//     coarse side of the level's coarse–fine boundary) belong to no cell of this level: dropped;
//  3. the scratch interior is written (Replace) or added (Add) into `field`. The target's ghost
//     cells are not touched; fill them with the level's ghost fill if they are needed.
// So the level's cells hold the contribution of every particle, whichever level owns it, and on
// a level covering the domain (the root) Σ ρ ΔV is the total particle mass (periodic domain).
// Determinism: within a patch particles are deposited in id order, and ghost contributions are
// added in a fixed (destination, source patch, periodic image) order, so the deposit of a level
// is bit-identical on any number of ranks for the same patches.
void deposit(Level& level, int field, const Particles& particles, DepositKernel kernel = DepositKernel::TSC,
             DepositMode mode = DepositMode::Replace);

// What a deposit needs of a level's layout alone — the patch look-up and the fold's copy plan —
// built once (per level, after each regrid) and reused for every deposit onto that layout;
// deposit() above builds one per call. The results are the same bits either way.
class DepositPlan {
 public:
  DepositPlan(const Level& level, DepositKernel kernel = DepositKernel::TSC);
  DepositKernel kernel() const { return kernel_; }
  // True when `level` has the patches and owners this plan was built for.
  bool matches(const Level& level) const;
  // As deposit(); throws std::invalid_argument unless matches(level).
  void deposit(Level& level, int field, const Particles& particles, DepositMode mode = DepositMode::Replace) const;

 private:
  DepositKernel kernel_;
  std::vector<Box> boxes_;
  std::vector<int> owner_;
  PatchLocator locator_;
  PatchLocator halo_;              // patches grown by the reach, with periodic images
  std::vector<int> halo_patch_;    // the patch of each of halo_'s boxes
  std::vector<IntVect> halo_shift_;  // and its periodic image
  std::vector<CopyOp> fold_;  // scratch ghosts → interiors, in summation order
  // Blocks of cells (about a root cell each) that meet a patch or its halo, one bit each: a
  // particle whose cell lies in an unmarked block reaches no patch and skips both look-ups (most
  // of a finer level's deposit: every particle of the hierarchy is visited, few are near it).
  IntVect block_{1, 1, 1}, blocks_{1, 1, 1};
  std::vector<std::uint64_t> near_;
  bool near(const IntVect& cell, const Box& domain) const;
};

// Interpolates fields [first_field, first_field + n) of `level` (cell-centred, ghost cells
// filled at least kernel_reach deep, e.g. by the level's ghost fill) to the positions of the
// particles owned by this level (Particles::level(i) == level.index(), as of the last
// assign_to_hierarchy, which also puts each on the rank owning its patch), with the kernel of
// the deposit: out[c][i] = Σ_cells W(cell, x_i) field_c(cell). out[c] is resized to the number of
// particles; entries of particles of other levels are left as they were (0 when newly sized).
// Throws std::logic_error when a particle has left its patch since the assignment.
void interpolate_to_particles(const Level& level, int first_field, int n, const Particles& particles,
                              std::vector<std::vector<double>>& out, DepositKernel kernel = DepositKernel::TSC);

// The three components of the acceleration (fields first_field .. first_field + 2) in the form
// Particles::kick takes.
void interpolate_acceleration(const Level& level, int first_field, const Particles& particles,
                              std::array<std::vector<double>, 3>& g, DepositKernel kernel = DepositKernel::TSC);

}  // namespace strata::gravity
