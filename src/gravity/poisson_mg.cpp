// The refined-level Poisson solver on hypre's structured interface (see poisson_mg.hpp).
#include "strata/gravity/poisson_mg.hpp"

#include <HYPRE.h>
#include <HYPRE_struct_ls.h>
#include <HYPRE_struct_mv.h>
#include <_hypre_struct_mv.h>

#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>

#include "strata/core/exact_sum.hpp"
#include "strata/mesh/geometry.hpp"
#include "strata/mesh/interlevel.hpp"
#include "strata/mesh/level.hpp"

namespace strata {

namespace {

// hypre 2.26 wants HYPRE_Init before its first call (it sets up its memory and, on GPU builds,
// the device); once per process, never finalised (hypre objects may outlive any one owner).
void init_hypre() {
  static std::once_flag once;
  std::call_once(once, [] {
    MpiSession::ensure();  // hypre runs on MPI: start a deferred MPI first
    HYPRE_Init();
  });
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

// The boxes of hypre's grid: the rank's patch boxes with every two whose union is a box joined
// (faces that abut with the same cross-section), repeatedly, so hypre sees fewer, larger boxes.
// hypre's costs grow with the number of grid boxes (each level of a PFMG hierarchy loops over
// them, their neighbour lists and communication packages are built per box, and setting a box of
// values searches the grid's boxes): with the level unions of cosmological runs (hundreds of
// patches of a few hundred cells) the set-up and every cycle cost much more than with the joined
// boxes. The grid's cells are the same. `members[g]`: the patch slots (into `boxes`) of grid box g.
std::vector<Box> joined_boxes(const std::vector<Box>& patches, std::vector<std::vector<std::size_t>>& members) {
  std::vector<Box> boxes = patches;
  members.assign(boxes.size(), {});
  for (std::size_t s = 0; s < boxes.size(); ++s) members[s] = {s};
  // The index of a box whose lower face in d abuts the upper face of box a exactly, or npos.
  const auto partner = [&](std::size_t a, int d) {
    const Box& lower = boxes[a];
    for (std::size_t b = 0; b < boxes.size(); ++b) {
      const Box& upper = boxes[b];
      bool same = b != a && lower.hi[d] + 1 == upper.lo[d];
      for (int e = 0; e < 3 && same; ++e)
        if (e != d) same = lower.lo[e] == upper.lo[e] && lower.hi[e] == upper.hi[e];
      if (same) return b;
    }
    return std::string::npos;
  };
  bool joined = true;
  while (joined) {
    joined = false;
    for (int d = 0; d < 3; ++d)
      for (std::size_t a = 0; a < boxes.size(); ++a)
        for (std::size_t b = partner(a, d); b != std::string::npos; b = partner(a, d)) {
          boxes[a].hi[d] = boxes[b].hi[d];
          members[a].insert(members[a].end(), members[b].begin(), members[b].end());
          boxes.erase(boxes.begin() + static_cast<std::ptrdiff_t>(b));
          members.erase(members.begin() + static_cast<std::ptrdiff_t>(b));
          if (b < a) --a;
          joined = true;
        }
  }
  return boxes;
}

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
  std::array<bool, 3> wraps{false, false, false};
  std::vector<int> near;
  Index offset = 0;
  for (int p : level.local_patches()) {
    const Box& box = level.box(p);
    local_boxes_.push_back(box);
    local_offsets_.push_back(offset);
    offset += box.cells();
    std::vector<DirichletFace> faces;
    for (int q = 0; q < active_dims_; ++q) {
      const int d = dims_[static_cast<std::size_t>(q)];
      for (int side = 0; side < 2; ++side) {
        Box layer = box;
        layer.lo[d] = layer.hi[d] = side == 0 ? box.lo[d] - 1 : box.hi[d] + 1;
        // The patches and images meeting the layer, through the level's box index (a search of
        // every image of every patch was O(P²) per level, a tenth of the set-up at 250 patches).
        std::vector<Box> cover;
        for (const IntVect& s : shifts) {
          level.box_index().query(layer.shifted(IntVect{0, 0, 0} - s), near);
          for (int q : near) {
            cover.push_back(level.box(q).shifted(s));
            for (int e = 0; e < 3; ++e)
              if (s[e] != 0) wraps[static_cast<std::size_t>(e)] = true;
          }
        }
        IntVect back{0, 0, 0};
        back[d] = side == 0 ? 1 : -1;
        for (const Box& open : subtract_boxes(layer, cover)) faces.push_back({q, side, open.shifted(back)});
      }
    }
    faces_.push_back(std::move(faces));
  }
  local_offsets_.push_back(offset);
  for (std::vector<double>* v : {&b_local_, &x_local_, &r_local_, &p_local_, &w_local_})
    v->assign(static_cast<std::size_t>(offset), 0.0);
  // Every rank must agree on the periodicity: reduce the flags.
  std::vector<std::int64_t> wrap_flags{wraps[0], wraps[1], wraps[2]};
  comm_.sum(wrap_flags);

  MPI_Comm mpi = comm_.raw();
  HYPRE_StructGrid grid = nullptr;
  check(HYPRE_StructGridCreate(mpi, ndim_, &grid), "GridCreate");
  grid_ = grid;
  int lower[3], upper[3];
  grid_boxes_ = joined_boxes(local_boxes_, grid_members_);
  for (const Box& b : grid_boxes_) {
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

  HYPRE_StructVector in = nullptr, out = nullptr;
  check(HYPRE_StructVectorCreate(mpi, grid, &in), "VectorCreate");
  in_ = in;
  check(HYPRE_StructVectorCreate(mpi, grid, &out), "VectorCreate");
  out_ = out;
  for (HYPRE_StructVector v : {in, out}) {
    check(HYPRE_StructVectorInitialize(v), "VectorInitialize");
    check(HYPRE_StructVectorSetConstantValues(v, 0.0), "VectorSetConstantValues");
    check(HYPRE_StructVectorAssemble(v), "VectorAssemble");
  }

  // A's product, set up once: HYPRE_StructMatrixMatvec creates, sets up and destroys one at every
  // call, and the set-up (the communication package: box-manager intersections, sorts) cost
  // about as much as the product on the level unions of cosmological runs. The same product.
  matvec_ = hypre_StructMatvecCreate();
  check(hypre_StructMatvecSetup(matvec_, A, in), "MatvecSetup");

  // The vectors' data in hypre's own layout (each grid box grown by the vector's ghost layers),
  // copied into and out of directly in 3D instead of through Set/GetBoxValues, which search the
  // grid's boxes for every box set. Each of our grid boxes is one of hypre's local boxes.
  if (ndim_ == 3) {
    hypre_BoxArray* boxes = hypre_StructGridBoxes(static_cast<hypre_StructGrid*>(grid));
    hypre_box_.assign(grid_boxes_.size(), -1);
    for (std::size_t g = 0; g < grid_boxes_.size(); ++g) {
      to_hypre(grid_boxes_[g], lower, upper);
      for (int h = 0; h < hypre_BoxArraySize(boxes) && hypre_box_[g] < 0; ++h) {
        const hypre_Box* box = hypre_BoxArrayBox(boxes, h);
        bool same = true;
        for (int q = 0; q < 3; ++q) same = same && hypre_BoxIMin(box)[q] == lower[q] && hypre_BoxIMax(box)[q] == upper[q];
        if (same) hypre_box_[g] = h;
      }
      if (hypre_box_[g] < 0) throw std::logic_error("PoissonMG: a grid box is not among hypre's boxes");
    }
  }

  // One PFMG V(1,1) cycle per call, red-black Gauss–Seidel smoothing, Galerkin coarse operators,
  // a zero tolerance (hypre computes no norm) and one iteration: a fixed, pointwise map of its
  // input. As the preconditioner of CG it starts from zero and smooths symmetrically (red-black
  // down, black-red up) as CG needs; alone it continues from the current iterate with red-black
  // sweeps both ways (the fastest cycle measured). At 64³ (tests/perf/perf_gravity.cpp) PCG+PFMG
  // takes 13 iterations and PFMG alone 19 to a 1e-10 residual, in about the same time; PCG is the
  // default for its robustness on irregular level unions.
  HYPRE_StructSolver pfmg = nullptr;
  check(HYPRE_StructPFMGCreate(mpi, &pfmg), "PFMGCreate");
  solver_ = pfmg;
  const bool alone = options_.solver == PoissonMGOptions::Solver::Pfmg;
  HYPRE_StructPFMGSetRelaxType(pfmg, alone ? 3 : 2);
  HYPRE_StructPFMGSetRAPType(pfmg, 0);
  HYPRE_StructPFMGSetNumPreRelax(pfmg, 1);
  HYPRE_StructPFMGSetNumPostRelax(pfmg, 1);
  HYPRE_StructPFMGSetTol(pfmg, 0.0);
  HYPRE_StructPFMGSetMaxIter(pfmg, 1);
  HYPRE_StructPFMGSetRelChange(pfmg, 0);
  HYPRE_StructPFMGSetLogging(pfmg, 0);
  if (alone)
    HYPRE_StructPFMGSetNonZeroGuess(pfmg);
  else
    HYPRE_StructPFMGSetZeroGuess(pfmg);
  check(HYPRE_StructPFMGSetup(pfmg, A, in, out), "PFMGSetup");
}

PoissonMG::~PoissonMG() {
  if (matvec_ != nullptr) hypre_StructMatvecDestroy(matvec_);
  if (solver_ != nullptr) HYPRE_StructPFMGDestroy(solver_of(solver_));
  for (void* v : {in_, out_})
    if (v != nullptr) HYPRE_StructVectorDestroy(vector_of(v));
  if (matrix_ != nullptr) HYPRE_StructMatrixDestroy(matrix_of(matrix_));
  if (stencil_ != nullptr) HYPRE_StructStencilDestroy(stencil_of(stencil_));
  if (grid_ != nullptr) HYPRE_StructGridDestroy(grid_of(grid_));
}

double PoissonMG::dot(const std::vector<double>& a, const std::vector<double>& b) const {
  // Per patch in cell order (four interleaved partial sums, combined in a fixed order, so that it
  // vectorises), then the exact sum of the patch sums over the ranks: a patch's sum does not
  // depend on where it lives and the exact sum not on the order, so every rank count gives the
  // same bits, in one reduction of a few hundred bytes whatever the number of patches
  // (docs/scaling.md; before, a vector of one double per patch of the level was reduced).
  ExactSum total;
  for (std::size_t s = 0; s < local_boxes_.size(); ++s) {
    const double* x = a.data() + local_offsets_[s];
    const double* y = b.data() + local_offsets_[s];
    const Index n = local_offsets_[s + 1] - local_offsets_[s];
    double q[4] = {0.0, 0.0, 0.0, 0.0};
    Index c = 0;
    for (; c + 4 <= n; c += 4)
      for (int t = 0; t < 4; ++t) q[t] += x[c + t] * y[c + t];
    for (int t = 0; c < n; ++c, ++t) q[t] += x[c] * y[c];
    total.add((q[0] + q[1]) + (q[2] + q[3]));
  }
  comm_.sum(total);
  return total.value();
}

void PoissonMG::pack(const std::vector<double>& v, std::size_t g) const {
  // The member patches' segments of v (each its box x fastest) into grid box g's order.
  const Box& box = grid_boxes_[g];
  pack_.resize(static_cast<std::size_t>(box.cells()));
  const Index gy = box.length(0), gz = box.length(0) * box.length(1);
  for (std::size_t s : grid_members_[g]) {
    const Box& b = local_boxes_[s];
    const double* from = v.data() + local_offsets_[s];
    const auto row = static_cast<std::size_t>(b.length(0));
    for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
      for (Index j = b.lo[1]; j <= b.hi[1]; ++j, from += row)
        std::copy(from, from + row, pack_.begin() + ((b.lo[0] - box.lo[0]) + gy * (j - box.lo[1]) + gz * (k - box.lo[2])));
  }
}

void PoissonMG::unpack(std::size_t g, std::vector<double>& v) const {
  const Box& box = grid_boxes_[g];
  const Index gy = box.length(0), gz = box.length(0) * box.length(1);
  for (std::size_t s : grid_members_[g]) {
    const Box& b = local_boxes_[s];
    double* to = v.data() + local_offsets_[s];
    const auto row = static_cast<std::size_t>(b.length(0));
    for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
      for (Index j = b.lo[1]; j <= b.hi[1]; ++j, to += row) {
        const auto at = pack_.begin() + ((b.lo[0] - box.lo[0]) + gy * (j - box.lo[1]) + gz * (k - box.lo[2]));
        std::copy(at, at + static_cast<std::ptrdiff_t>(row), to);
      }
  }
}

namespace {
// Copy between the segments of the local vectors (each patch box x fastest) and one hypre box's
// data (its data box: the grid box grown by the ghost layers, x fastest), patch by patch, row by row.
template <bool kIn>
void copy_box(const hypre_Box* data_box, double* data, const std::vector<std::size_t>& members,
              const std::vector<Box>& boxes, const std::vector<Index>& offsets, double* v) {
  const Index lo0 = hypre_BoxIMin(data_box)[0], lo1 = hypre_BoxIMin(data_box)[1], lo2 = hypre_BoxIMin(data_box)[2];
  const Index nx = hypre_BoxIMax(data_box)[0] - lo0 + 1, ny = hypre_BoxIMax(data_box)[1] - lo1 + 1;
  for (std::size_t s : members) {
    const Box& b = boxes[s];
    double* seg = v + offsets[s];
    const auto row = static_cast<std::size_t>(b.length(0));
    for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
      for (Index j = b.lo[1]; j <= b.hi[1]; ++j, seg += row) {
        double* at = data + (b.lo[0] - lo0) + nx * ((j - lo1) + ny * (k - lo2));
        if (kIn) std::copy(seg, seg + row, at);
        else std::copy(at, at + row, seg);
      }
  }
}
}  // namespace

void PoissonMG::to_hypre_vector(const std::vector<double>& v, void* h) const {
  if (!hypre_box_.empty()) {
    auto* vec = static_cast<hypre_StructVector*>(h);
    for (std::size_t g = 0; g < grid_boxes_.size(); ++g)
      copy_box<true>(hypre_StructVectorBox(vec, hypre_box_[g]), hypre_StructVectorBoxData(vec, hypre_box_[g]),
                     grid_members_[g], local_boxes_, local_offsets_, const_cast<double*>(v.data()));
    return;
  }
  int lower[3], upper[3];
  for (std::size_t g = 0; g < grid_boxes_.size(); ++g) {
    to_hypre(grid_boxes_[g], lower, upper);
    const std::vector<std::size_t>& members = grid_members_[g];
    if (members.size() == 1) {
      HYPRE_StructVectorSetBoxValues(vector_of(h), lower, upper, const_cast<double*>(v.data() + local_offsets_[members[0]]));
      continue;
    }
    pack(v, g);
    HYPRE_StructVectorSetBoxValues(vector_of(h), lower, upper, pack_.data());
  }
  HYPRE_StructVectorAssemble(vector_of(h));
}

void PoissonMG::from_hypre_vector(void* h, std::vector<double>& v) const {
  if (!hypre_box_.empty()) {
    auto* vec = static_cast<hypre_StructVector*>(h);
    for (std::size_t g = 0; g < grid_boxes_.size(); ++g)
      copy_box<false>(hypre_StructVectorBox(vec, hypre_box_[g]), hypre_StructVectorBoxData(vec, hypre_box_[g]),
                      grid_members_[g], local_boxes_, local_offsets_, v.data());
    return;
  }
  int lower[3], upper[3];
  for (std::size_t g = 0; g < grid_boxes_.size(); ++g) {
    to_hypre(grid_boxes_[g], lower, upper);
    const std::vector<std::size_t>& members = grid_members_[g];
    if (members.size() == 1) {
      HYPRE_StructVectorGetBoxValues(vector_of(h), lower, upper, v.data() + local_offsets_[members[0]]);
      continue;
    }
    pack_.resize(static_cast<std::size_t>(grid_boxes_[g].cells()));
    HYPRE_StructVectorGetBoxValues(vector_of(h), lower, upper, pack_.data());
    unpack(g, v);
  }
}

void PoissonMG::apply(const std::vector<double>& in, std::vector<double>& out) {
  to_hypre_vector(in, in_);
  hypre_StructMatvecCompute(matvec_, 1.0, matrix_of(matrix_), vector_of(in_), 0.0, vector_of(out_));
  from_hypre_vector(out_, out);
}

void PoissonMG::precondition(const std::vector<double>& in, std::vector<double>& out) {
  to_hypre_vector(in, in_);
  HYPRE_StructPFMGSolve(solver_of(solver_), matrix_of(matrix_), vector_of(in_), vector_of(out_));
  from_hypre_vector(out_, out);
}

PoissonMGResult PoissonMG::solve(const std::vector<const FieldSet*>& rhs, int rhs_field,
                                 const std::vector<FieldSet*>& phi, int phi_field) {
  if (rhs.size() != local_boxes_.size() || phi.size() != local_boxes_.size())
    throw std::invalid_argument("PoissonMG::solve: one rhs and one phi field set per local patch");
  PoissonMGResult result;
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
    std::copy(buffer_.begin(), buffer_.end(), b_local_.begin() + local_offsets_[s]);
    n = 0;
    double* x = x_local_.data() + local_offsets_[s];
    for_each_cell(box, [&](Index i, Index j, Index k) { x[n++] = u(phi_field, i, j, k); });
  }

  // The residual's two-norm against the right-hand side's, the test of hypre's PCG (two-norm, no
  // relative-change test), computed reproducibly (dot) so every rank count stops at the same step.
  std::vector<double>& b = b_local_;
  std::vector<double>& x = x_local_;
  std::vector<double>& r = r_local_;
  std::vector<double>& p = p_local_;
  std::vector<double>& w = w_local_;
  const std::size_t size = b.size();
  const double bb = dot(b, b);
  const double scale = bb > 0.0 ? std::sqrt(bb) : 1.0;
  const double target = options_.tolerance * scale;
  const auto residual = [&] {  // r = b − A x, returns ‖r‖²
    apply(x, w);
    for (std::size_t c = 0; c < size; ++c) r[c] = b[c] - w[c];
    return dot(r, r);
  };
  double rr = residual();
  int iterations = 0;
  if (options_.solver == PoissonMGOptions::Solver::Pfmg) {
    while (iterations < options_.max_iterations && std::sqrt(rr) > target) {
      to_hypre_vector(b, in_);
      to_hypre_vector(x, out_);
      HYPRE_StructPFMGSolve(solver_of(solver_), matrix_of(matrix_), vector_of(in_), vector_of(out_));
      from_hypre_vector(out_, x);
      rr = residual();
      ++iterations;
    }
  } else if (std::sqrt(rr) > target) {
    precondition(r, p);  // p = z = M r
    double rz = dot(r, p);
    while (iterations < options_.max_iterations) {
      apply(p, w);
      const double pw = dot(p, w);
      if (!(pw > 0.0) || !(rz > 0.0)) break;  // converged to round-off, or a breakdown
      const double alpha = rz / pw;
      for (std::size_t c = 0; c < size; ++c) {
        x[c] += alpha * p[c];
        r[c] -= alpha * w[c];
      }
      ++iterations;
      if (std::sqrt(dot(r, r)) <= target) break;
      precondition(r, w);  // w = z
      const double rz_new = dot(r, w);
      const double beta = rz_new / rz;
      rz = rz_new;
      for (std::size_t c = 0; c < size; ++c) p[c] = w[c] + beta * p[c];
    }
    rr = residual();  // the true residual of what is returned, not CG's recursive one
  }
  HYPRE_ClearAllErrors();
  result.iterations = iterations;
  result.relative_residual = std::sqrt(rr) / scale;
  result.converged = result.relative_residual <= options_.tolerance;

  for (std::size_t s = 0; s < local_boxes_.size(); ++s) {
    std::size_t n = 0;
    const double* xs = x.data() + local_offsets_[s];
    FieldSet& u = *phi[s];
    for_each_cell(local_boxes_[s], [&](Index i, Index j, Index k) { u(phi_field, i, j, k) = xs[n++]; });
  }
  return result;
}

}  // namespace strata
