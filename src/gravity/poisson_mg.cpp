// The refined-level Poisson solver on hypre's structured interface (see poisson_mg.hpp).
#include "strata/gravity/poisson_mg.hpp"

#include <HYPRE.h>
#include <HYPRE_struct_ls.h>
#include <HYPRE_struct_mv.h>

#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>

#include "strata/mesh/geometry.hpp"
#include "strata/mesh/interlevel.hpp"
#include "strata/mesh/level.hpp"

namespace strata {

namespace {

// hypre 2.26 wants HYPRE_Init before its first call (it sets up its memory and, on GPU builds,
// the device); once per process, never finalised (hypre objects may outlive any one owner).
void init_hypre() {
  static std::once_flag once;
  std::call_once(once, [] { HYPRE_Init(); });
}

void check(HYPRE_Int code, const char* what) {
  // hypre's error flag also carries warnings (e.g. "did not converge" from the solvers); only
  // calls that build objects are checked, where any flag is a real failure.
  if (code != 0) {
    HYPRE_ClearAllErrors();
    throw std::runtime_error(std::string("PoissonMG: hypre failed in ") + what);
  }
}

HYPRE_StructGrid grid_of(void* p) { return static_cast<HYPRE_StructGrid>(p); }
HYPRE_StructStencil stencil_of(void* p) { return static_cast<HYPRE_StructStencil>(p); }
HYPRE_StructMatrix matrix_of(void* p) { return static_cast<HYPRE_StructMatrix>(p); }
HYPRE_StructVector vector_of(void* p) { return static_cast<HYPRE_StructVector>(p); }
HYPRE_StructSolver solver_of(void* p) { return static_cast<HYPRE_StructSolver>(p); }

// Stencil entry of the neighbour in direction (hypre dimension q, side): 0 is the centre.
int entry_of(int q, int side) { return 1 + 2 * q + side; }

}  // namespace

void PoissonMG::to_hypre(const Box& b, int* lower, int* upper) const {
  for (int q = 0; q < ndim_; ++q) {
    lower[q] = static_cast<int>(b.lo[dims_[static_cast<std::size_t>(q)]]);
    upper[q] = static_cast<int>(b.hi[dims_[static_cast<std::size_t>(q)]]);
  }
}

PoissonMG::PoissonMG(const Level& level, PoissonMGOptions options) : options_(options), comm_(level.comm()) {
  init_hypre();
  const Geometry& g = level.geometry();
  for (int d = 0; d < 3; ++d)
    if (g.active(d)) {
      dims_[static_cast<std::size_t>(ndim_++)] = d;
      inv_dx2_[static_cast<std::size_t>(d)] = 1.0 / (level.dx(d) * level.dx(d));
    }
  if (ndim_ == 0) throw std::invalid_argument("PoissonMG: no active dimension");
  active_dims_ = ndim_;
  // hypre's PFMG has no 1D operators (3-point stencils): a 1D problem is a 2D hypre problem of one
  // row, the second hypre dimension an unused strata one (boxes [0, 0] there, zero couplings).
  if (ndim_ == 1) dims_[static_cast<std::size_t>(ndim_++)] = dims_[0] == 0 ? 1 : 0;
  cells_ = level.cells();
  static_assert(sizeof(HYPRE_Int) == sizeof(int), "hypre built with 64-bit indices");

  // Which neighbours of each local patch are unknowns: the cells just outside each face, minus
  // every patch of the level and their periodic images. What remains is Dirichlet. A neighbour
  // found only through a non-zero periodic shift makes the hypre grid periodic in that dimension.
  const Box& domain = level.domain();
  const std::vector<IntVect> shifts = periodic_shifts(g, domain);
  std::vector<Box> images;
  std::vector<IntVect> image_shift;
  for (const Box& b : level.boxes())
    for (const IntVect& s : shifts) {
      images.push_back(b.shifted(s));
      image_shift.push_back(s);
    }
  std::array<bool, 3> wraps{false, false, false};
  for (int p : level.local_patches()) {
    const Box& box = level.box(p);
    local_boxes_.push_back(box);
    std::vector<DirichletFace> faces;
    for (int q = 0; q < active_dims_; ++q) {
      const int d = dims_[static_cast<std::size_t>(q)];
      for (int side = 0; side < 2; ++side) {
        Box layer = box;
        layer.lo[d] = layer.hi[d] = side == 0 ? box.lo[d] - 1 : box.hi[d] + 1;
        std::vector<Box> cover;
        for (std::size_t n = 0; n < images.size(); ++n)
          if (images[n].intersects(layer)) {
            cover.push_back(images[n]);
            for (int e = 0; e < 3; ++e)
              if (image_shift[n][e] != 0) wraps[static_cast<std::size_t>(e)] = true;
          }
        IntVect back{0, 0, 0};
        back[d] = side == 0 ? 1 : -1;
        for (const Box& open : subtract_boxes(layer, cover)) faces.push_back({q, side, open.shifted(back)});
      }
    }
    faces_.push_back(std::move(faces));
  }
  // Every rank must agree on the periodicity: reduce the flags.
  std::vector<std::int64_t> wrap_flags{wraps[0], wraps[1], wraps[2]};
  comm_.sum(wrap_flags);

  MPI_Comm mpi = comm_.raw();
  HYPRE_StructGrid grid = nullptr;
  check(HYPRE_StructGridCreate(mpi, ndim_, &grid), "GridCreate");
  grid_ = grid;
  int lower[3], upper[3];
  for (const Box& b : local_boxes_) {
    to_hypre(b, lower, upper);
    check(HYPRE_StructGridSetExtents(grid, lower, upper), "GridSetExtents");
  }
  int period[3] = {0, 0, 0};
  bool any_period = false;
  for (int q = 0; q < ndim_; ++q) {
    const int d = dims_[static_cast<std::size_t>(q)];
    if (wrap_flags[static_cast<std::size_t>(d)] > 0) {
      period[q] = static_cast<int>(domain.length(d));
      any_period = true;
    }
  }
  if (any_period) check(HYPRE_StructGridSetPeriodic(grid, period), "GridSetPeriodic");
  check(HYPRE_StructGridAssemble(grid), "GridAssemble");

  HYPRE_StructStencil stencil = nullptr;
  check(HYPRE_StructStencilCreate(ndim_, 2 * ndim_ + 1, &stencil), "StencilCreate");
  stencil_ = stencil;
  {
    int offset[3] = {0, 0, 0};
    check(HYPRE_StructStencilSetElement(stencil, 0, offset), "StencilSetElement");
    for (int q = 0; q < ndim_; ++q)
      for (int side = 0; side < 2; ++side) {
        int o[3] = {0, 0, 0};
        o[q] = side == 0 ? -1 : 1;
        check(HYPRE_StructStencilSetElement(stencil, entry_of(q, side), o), "StencilSetElement");
      }
  }

  // A = −L: diagonal Σ 2/Δx², off-diagonals −1/Δx², zero towards Dirichlet neighbours.
  HYPRE_StructMatrix A = nullptr;
  check(HYPRE_StructMatrixCreate(mpi, grid, stencil, &A), "MatrixCreate");
  matrix_ = A;
  check(HYPRE_StructMatrixInitialize(A), "MatrixInitialize");
  const int nentries = 2 * ndim_ + 1;
  std::vector<int> entries(static_cast<std::size_t>(nentries));
  for (int e = 0; e < nentries; ++e) entries[static_cast<std::size_t>(e)] = e;
  double diagonal = 0.0;
  for (int q = 0; q < ndim_; ++q)
    diagonal += 2.0 * inv_dx2_[static_cast<std::size_t>(dims_[static_cast<std::size_t>(q)])];
  for (std::size_t s = 0; s < local_boxes_.size(); ++s) {
    const Box& box = local_boxes_[s];
    std::vector<double> values(static_cast<std::size_t>(box.cells() * nentries));
    for (Index c = 0; c < box.cells(); ++c) {
      double* v = values.data() + c * nentries;
      v[0] = diagonal;
      for (int q = 0; q < ndim_; ++q)
        v[entry_of(q, 0)] = v[entry_of(q, 1)] = -inv_dx2_[static_cast<std::size_t>(dims_[static_cast<std::size_t>(q)])];
    }
    const Index sy = box.length(0), sz = box.length(0) * box.length(1);
    for (const DirichletFace& f : faces_[s])
      for_each_cell(f.cells, [&](Index i, Index j, Index k) {
        const Index c = (i - box.lo[0]) + sy * (j - box.lo[1]) + sz * (k - box.lo[2]);
        values[static_cast<std::size_t>(c * nentries + entry_of(f.dim, f.side))] = 0.0;
      });
    to_hypre(box, lower, upper);
    check(HYPRE_StructMatrixSetBoxValues(A, lower, upper, nentries, entries.data(), values.data()),
          "MatrixSetBoxValues");
  }
  check(HYPRE_StructMatrixAssemble(A), "MatrixAssemble");

  HYPRE_StructVector b = nullptr, x = nullptr, r = nullptr;
  check(HYPRE_StructVectorCreate(mpi, grid, &b), "VectorCreate");
  b_ = b;
  check(HYPRE_StructVectorCreate(mpi, grid, &x), "VectorCreate");
  x_ = x;
  check(HYPRE_StructVectorCreate(mpi, grid, &r), "VectorCreate");
  r_ = r;
  for (HYPRE_StructVector v : {b, x, r}) {
    check(HYPRE_StructVectorInitialize(v), "VectorInitialize");
    check(HYPRE_StructVectorSetConstantValues(v, 0.0), "VectorSetConstantValues");
    check(HYPRE_StructVectorAssemble(v), "VectorAssemble");
  }

  // The solver: PFMG V(1,1) cycles with red-black Gauss–Seidel smoothing and Galerkin coarse
  // operators; alone (red-black sweeps both ways down and up, the fastest cycle measured), or one
  // cycle as the preconditioner of CG on the residual's two-norm (symmetric smoothing: red-black
  // down, black-red up, so the preconditioner is symmetric as CG needs). At 64³ (tests/perf/
  // perf_gravity.cpp) PCG+PFMG takes 13 iterations and PFMG alone 19 to a 1e-10 residual, in
  // about the same time; PCG is the default for its robustness on irregular level unions.
  HYPRE_StructSolver pfmg = nullptr;
  check(HYPRE_StructPFMGCreate(mpi, &pfmg), "PFMGCreate");
  HYPRE_StructPFMGSetRelaxType(pfmg, options_.solver == PoissonMGOptions::Solver::Pfmg ? 3 : 2);
  HYPRE_StructPFMGSetRAPType(pfmg, 0);
  HYPRE_StructPFMGSetNumPreRelax(pfmg, 1);
  HYPRE_StructPFMGSetNumPostRelax(pfmg, 1);
  if (options_.solver == PoissonMGOptions::Solver::Pfmg) {
    solver_ = pfmg;
    HYPRE_StructPFMGSetTol(pfmg, options_.tolerance);
    HYPRE_StructPFMGSetMaxIter(pfmg, options_.max_iterations);
    HYPRE_StructPFMGSetRelChange(pfmg, 0);
    HYPRE_StructPFMGSetLogging(pfmg, 1);
    check(HYPRE_StructPFMGSetup(pfmg, A, b, x), "PFMGSetup");
  } else {
    precond_ = pfmg;
    HYPRE_StructPFMGSetTol(pfmg, 0.0);
    HYPRE_StructPFMGSetMaxIter(pfmg, 1);
    HYPRE_StructPFMGSetZeroGuess(pfmg);
    HYPRE_StructSolver pcg = nullptr;
    check(HYPRE_StructPCGCreate(mpi, &pcg), "PCGCreate");
    solver_ = pcg;
    HYPRE_StructPCGSetTol(pcg, options_.tolerance);
    HYPRE_StructPCGSetMaxIter(pcg, options_.max_iterations);
    HYPRE_StructPCGSetTwoNorm(pcg, 1);
    HYPRE_StructPCGSetRelChange(pcg, 0);
    HYPRE_StructPCGSetLogging(pcg, 1);
    HYPRE_StructPCGSetPrecond(pcg, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, pfmg);
    check(HYPRE_StructPCGSetup(pcg, A, b, x), "PCGSetup");
  }
}

PoissonMG::~PoissonMG() {
  if (options_.solver == PoissonMGOptions::Solver::Pfmg) {
    if (solver_ != nullptr) HYPRE_StructPFMGDestroy(solver_of(solver_));
  } else {
    if (solver_ != nullptr) HYPRE_StructPCGDestroy(solver_of(solver_));
    if (precond_ != nullptr) HYPRE_StructPFMGDestroy(solver_of(precond_));
  }
  for (void* v : {b_, x_, r_})
    if (v != nullptr) HYPRE_StructVectorDestroy(vector_of(v));
  if (matrix_ != nullptr) HYPRE_StructMatrixDestroy(matrix_of(matrix_));
  if (stencil_ != nullptr) HYPRE_StructStencilDestroy(stencil_of(stencil_));
  if (grid_ != nullptr) HYPRE_StructGridDestroy(grid_of(grid_));
}

PoissonMGResult PoissonMG::solve(const std::vector<const FieldSet*>& rhs, int rhs_field,
                                 const std::vector<FieldSet*>& phi, int phi_field) {
  if (rhs.size() != local_boxes_.size() || phi.size() != local_boxes_.size())
    throw std::invalid_argument("PoissonMG::solve: one rhs and one phi field set per local patch");
  HYPRE_StructVector b = vector_of(b_), x = vector_of(x_), r = vector_of(r_);
  int lower[3], upper[3];
  for (std::size_t s = 0; s < local_boxes_.size(); ++s) {
    const Box& box = local_boxes_[s];
    IntVect one{0, 0, 0};
    for (int q = 0; q < active_dims_; ++q) one[dims_[static_cast<std::size_t>(q)]] = 1;
    if (!rhs[s]->grown().contains(box) || !phi[s]->grown().contains(box.grown(one)) || rhs_field < 0 ||
        rhs_field >= rhs[s]->num_fields() || phi_field < 0 || phi_field >= phi[s]->num_fields())
      throw std::invalid_argument("PoissonMG::solve: a field set lacks its patch, one ghost cell or the field");
    const FieldSet& f = *rhs[s];
    const FieldSet& u = *phi[s];
    buffer_.resize(static_cast<std::size_t>(box.cells()));
    // b = −f + the Dirichlet neighbours' couplings (1/Δx² · φ_ghost).
    std::size_t n = 0;
    for_each_cell(box, [&](Index i, Index j, Index k) { buffer_[n++] = -f(rhs_field, i, j, k); });
    const Index sy = box.length(0), sz = box.length(0) * box.length(1);
    for (const DirichletFace& face : faces_[s]) {
      const int d = dims_[static_cast<std::size_t>(face.dim)];
      const double w = inv_dx2_[static_cast<std::size_t>(d)];
      for_each_cell(face.cells, [&](Index i, Index j, Index k) {
        IntVect g{i, j, k};
        g[d] += face.side == 0 ? -1 : 1;
        buffer_[static_cast<std::size_t>((i - box.lo[0]) + sy * (j - box.lo[1]) + sz * (k - box.lo[2]))] +=
            w * u(phi_field, g[0], g[1], g[2]);
      });
    }
    to_hypre(box, lower, upper);
    HYPRE_StructVectorSetBoxValues(b, lower, upper, buffer_.data());
    n = 0;
    for_each_cell(box, [&](Index i, Index j, Index k) { buffer_[n++] = u(phi_field, i, j, k); });
    HYPRE_StructVectorSetBoxValues(x, lower, upper, buffer_.data());
  }
  HYPRE_StructVectorAssemble(b);
  HYPRE_StructVectorAssemble(x);

  PoissonMGResult result;
  int iterations = 0;
  if (options_.solver == PoissonMGOptions::Solver::Pfmg) {
    HYPRE_StructPFMGSetNonZeroGuess(solver_of(solver_));
    HYPRE_StructPFMGSolve(solver_of(solver_), matrix_of(matrix_), b, x);
    HYPRE_StructPFMGGetNumIterations(solver_of(solver_), &iterations);
  } else {
    HYPRE_StructPCGSolve(solver_of(solver_), matrix_of(matrix_), b, x);
    HYPRE_StructPCGGetNumIterations(solver_of(solver_), &iterations);
  }
  HYPRE_ClearAllErrors();  // a "not converged" flag is reported through the result instead
  result.iterations = iterations;

  // The true residual b − A x of what is returned, whichever solver ran (r = A x first).
  HYPRE_StructMatrixMatvec(1.0, matrix_of(matrix_), x, 0.0, r);
  std::vector<double> norms{0.0, 0.0};  // ‖b − Ax‖², ‖b‖² (local)
  std::vector<double> ax;
  for (std::size_t s = 0; s < local_boxes_.size(); ++s) {
    const Box& box = local_boxes_[s];
    buffer_.resize(static_cast<std::size_t>(box.cells()));
    ax.resize(buffer_.size());
    to_hypre(box, lower, upper);
    HYPRE_StructVectorGetBoxValues(r, lower, upper, ax.data());
    HYPRE_StructVectorGetBoxValues(b, lower, upper, buffer_.data());
    for (std::size_t n = 0; n < buffer_.size(); ++n) {
      norms[0] += (buffer_[n] - ax[n]) * (buffer_[n] - ax[n]);
      norms[1] += buffer_[n] * buffer_[n];
    }
    HYPRE_StructVectorGetBoxValues(x, lower, upper, buffer_.data());
    std::size_t n = 0;
    FieldSet& u = *phi[s];
    for_each_cell(box, [&](Index i, Index j, Index k) { u(phi_field, i, j, k) = buffer_[n++]; });
  }
  comm_.sum(norms);
  result.relative_residual = norms[1] > 0.0 ? std::sqrt(norms[0] / norms[1]) : std::sqrt(norms[0]);
  result.converged = result.relative_residual <= options_.tolerance;
  return result;
}

}  // namespace strata
