// The refined-level Poisson solver: ∇²φ = f over all patches of one level as a single problem,
// with hypre's structured interface (one grid box per patch, PFMG multigrid, optionally as the
// preconditioner of conjugate gradients), Dirichlet values from the caller's ghost layer.
//
// Reproducibility. The result does not depend on how the level's patches are distributed over
// ranks, bit for bit. hypre's grid is the same set of boxes on any rank count, and what is used of
// it is pointwise: the stencil product, the Galerkin coarse operators and the red–black
// Gauss–Seidel smoothing of a PFMG V-cycle (with a zero tolerance, so it computes no norm). The
// Krylov iteration around it is Strata's own: every inner product is summed per patch in cell
// order, and the per-patch sums in patch order (hypre's own PCG reduces rank-local sums, whose
// order follows the partition), so the iterates, the stopping test and the iteration count are
// the same on any number of ranks.
#pragma once

// Discretisation. The (2d+1)-point Laplacian on the cell centres, the operator of the root FFT
// solver (poisson_fft.hpp), in the active dimensions (a 1D problem runs as a one-row 2D hypre
// problem: PFMG has no 1D operators):
//     Σ_d (φ_{i+e_d} − 2φ_i + φ_{i−e_d}) / Δx_d² = f_i
// The unknowns are the interior cells of every patch of the level; siblings are coupled through the
// hypre grid (one global problem, not per-patch solves), and so are patches touching across a
// periodic face of the domain (hypre's grid periodicity, set only in the dimensions where the
// level has such a neighbour; some hypre solvers then need a power-of-two period). A neighbour
// cell that no patch of the level covers (nor a periodic image of one) is a Dirichlet value: it is
// read from the ghost cell of φ next to the face, which the caller fills first — normally with the
// parent potential interpolated to the fine ghost cells (Hierarchy::fill_ghosts on the potential),
// or across a physical face with the boundary rule of the problem. Its coupling is moved to the
// right-hand side, which keeps the matrix symmetric positive definite (hypre solves −∇²φ = −f).
//
// A level with no Dirichlet cell at all (covering a fully periodic domain) has a singular matrix;
// that is the root's problem and the FFT solver's job.
#include <array>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"
#include "strata/parallel/comm.hpp"

namespace strata {

class Level;

struct PoissonMGOptions {
  enum class Solver {
    PcgPfmg,  // conjugate gradients preconditioned by one PFMG V-cycle (the default)
    Pfmg,     // PFMG V-cycles alone (the stopping test after each cycle, reproducible as above)
  };
  Solver solver = Solver::PcgPfmg;
  double tolerance = 1e-10;  // on ‖b − A φ‖₂ / ‖b‖₂
  int max_iterations = 100;
};

struct PoissonMGResult {
  int iterations = 0;
  double relative_residual = 0.0;  // ‖b − A φ‖₂ / ‖b‖₂ of the returned φ, computed after the solve
  bool converged = false;          // relative_residual <= tolerance
};

class PoissonMG {
 public:
  // Collective over the level's communicator: builds the hypre grid (one box per patch, each rank
  // adding its local ones), the matrix with the Dirichlet couplings removed, and the solver set-up,
  // all reused by every solve. Keeps the boxes and owners of `level`, not the level itself. φ's
  // field sets in solve() must have at least one ghost cell in every active dimension.
  explicit PoissonMG(const Level& level, PoissonMGOptions options = {});
  ~PoissonMG();
  PoissonMG(const PoissonMG&) = delete;
  PoissonMG& operator=(const PoissonMG&) = delete;

  // Collective. `rhs[n]`, `phi[n]`: the field sets of the n-th local patch of the level
  // (Level::local_patches() order); they may be the same. On entry the interior of φ is the
  // initial guess (zero it for a cold start; the previous step's φ is a good one) and the ghost
  // cells next to the level's outer faces hold the Dirichlet values; on exit the interior holds
  // the solution. Ghost cells are not written.
  PoissonMGResult solve(const std::vector<const FieldSet*>& rhs, int rhs_field, const std::vector<FieldSet*>& phi,
                        int phi_field);

  const PoissonMGOptions& options() const { return options_; }
  Index cells() const { return cells_; }  // unknowns of the whole level

 private:
  // The interior cells of a local patch whose neighbour in direction (dim, side) is a Dirichlet value.
  struct DirichletFace {
    int dim = 0;
    int side = 0;  // 0: neighbour below (−e_dim), 1: above
    Box cells;
  };

  void to_hypre(const Box& b, int* lower, int* upper) const;
  // The local vectors are the level's local patches one after another, each box x fastest (the
  // order of hypre's box values), in local_boxes_ order.
  double dot(const std::vector<double>& a, const std::vector<double>& b) const;  // reproducible, collective
  void to_hypre_vector(const std::vector<double>& v, void* h) const;
  void pack(const std::vector<double>& v, std::size_t g) const;    // v's cells of grid box g into pack_
  void unpack(std::size_t g, std::vector<double>& v) const;        // and back
  void from_hypre_vector(void* h, std::vector<double>& v) const;
  void apply(const std::vector<double>& in, std::vector<double>& out);     // out = A in
  void precondition(const std::vector<double>& in, std::vector<double>& out);  // out = one V-cycle on A out = in

  PoissonMGOptions options_;
  Comm comm_;
  int ndim_ = 0;               // hypre's dimensions (2 for a 1D problem)
  int active_dims_ = 0;        // active strata dimensions, the first of dims_
  std::array<int, 3> dims_{};  // hypre dimension q ↔ strata dimension dims_[q]
  std::array<double, 3> inv_dx2_{};
  Index cells_ = 0;
  std::vector<Box> local_boxes_;                   // local_patches order
  std::vector<Index> local_offsets_;               // start of each local box in the local vectors
  std::vector<double> b_local_, x_local_, r_local_, p_local_, w_local_;  // the Krylov vectors
  std::vector<std::vector<DirichletFace>> faces_;  // per local patch
  std::vector<double> buffer_;
  // hypre's grid boxes: the local patch boxes joined where two make a box (see joined_boxes), and
  // the patch slots each is made of; the vectors go to and from hypre per grid box.
  std::vector<Box> grid_boxes_;
  std::vector<std::vector<std::size_t>> grid_members_;
  // For each grid box, its index among hypre's grid boxes, whose data the vectors are copied into
  // and out of directly (3D, where hypre's dimensions are strata's); empty: through hypre's
  // Set/GetBoxValues (1D and 2D problems).
  std::vector<int> hypre_box_;
  mutable std::vector<double> pack_;
  void* grid_ = nullptr;  // hypre handles (opaque here so the header needs no hypre)
  void* stencil_ = nullptr;
  void* matrix_ = nullptr;
  void* in_ = nullptr;   // hypre vectors: the operand of a product or a V-cycle's right-hand side,
  void* out_ = nullptr;  // and its result
  void* solver_ = nullptr;
  void* matvec_ = nullptr;  // A's product, set up once (its communication package) for in_ → out_
};

}  // namespace strata
