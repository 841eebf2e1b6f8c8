// The root-level FFT Poisson solver: redistribution patches ↔ FFTW slabs, Green's functions,
// transforms (see poisson_fft.hpp for the method and the contract).
#include "strata/gravity/poisson_fft.hpp"

#include <fftw3-mpi.h>

#include <cmath>
#include <cstring>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>

#include "strata/mesh/level.hpp"
#include "strata/mesh/slab_transfer.hpp"

namespace strata {

namespace {

fftw_plan as_plan(void* p) { return static_cast<fftw_plan>(p); }

void init_fftw_mpi() {
  static std::once_flag once;
  std::call_once(once, [] {
    MpiSession::ensure();  // FFTW's MPI interface needs MPI running
    fftw_mpi_init();
  });
}

}  // namespace

PoissonFFT::PoissonFFT(const Level& root, Boundaries boundaries, Green green, int window_power)
    : boundaries_(boundaries), green_kind_(green), window_power_(window_power), comm_(root.comm()),
      domain_(root.domain()) {
  if (green == Green::Deconvolved && boundaries != Boundaries::Periodic)
    throw std::invalid_argument("PoissonFFT: the deconvolved Green's function is for periodic boundaries");
  if (green == Green::Continuous && boundaries != Boundaries::Periodic)
    throw std::invalid_argument("PoissonFFT: the continuous Green's function is for periodic boundaries");
  if (window_power < 0 || window_power > 8)
    throw std::invalid_argument("PoissonFFT: the window power must lie in [0, 8]");
  init_fftw_mpi();
  const Geometry& g = root.geometry();
  // The patches must tile the domain: inside it, and (being disjoint, as a Level's are) as many
  // cells as it has.
  Index cells = 0;
  for (const Box& b : root.boxes()) {
    if (!domain_.contains(b)) throw std::invalid_argument("PoissonFFT: a patch lies outside the domain");
    cells += b.cells();
  }
  if (cells != domain_.cells() || domain_.lo != IntVect{0, 0, 0})
    throw std::invalid_argument("PoissonFFT: the patches do not tile the root domain");
  for (int d = 0; d < 3; ++d) {
    dx_[static_cast<std::size_t>(d)] = root.dx(d);
    if (!g.active(d)) continue;
    const bool periodic = g.periodic(d) && g.boundary[static_cast<std::size_t>(d)][1] == Boundary::Periodic;
    if (boundaries == Boundaries::Periodic && !periodic)
      throw std::invalid_argument("PoissonFFT: periodic solve on a domain with a non-periodic face in dimension " +
                                  std::to_string(d));
    if (boundaries == Boundaries::Isolated && g.periodic(d))
      throw std::invalid_argument("PoissonFFT: isolated solve on a domain periodic in dimension " + std::to_string(d));
  }
  for (int d = 0; d < 3; ++d)
    dims_[d] = domain_.length(d) * ((boundaries == Boundaries::Isolated && g.active(d)) ? 2 : 1);
  if (boundaries == Boundaries::Isolated)
    for (int d = 0; d < 3; ++d)
      for (int e = 0; e < 3; ++e)
        if (g.active(d) && g.active(e) &&
            std::abs(dx_[static_cast<std::size_t>(d)] / dx_[static_cast<std::size_t>(e)] - 1.0) > 1e-12)
          throw std::invalid_argument("PoissonFFT: isolated boundaries need cubic cells");

  // FFTW's row-major dimensions, slowest first: (z, y, x) in 3D, (y, x) otherwise (a 1D problem
  // is a 1 × N transform: FFTW's MPI interface has no distributed 1D real transforms). FFTW
  // distributes the first of them: the strata dimension rank_ − 1.
  rank_ = dims_[2] > 1 ? 3 : 2;
  slab_dim_ = rank_ - 1;
  ptrdiff_t n[3], nc[3];
  for (int q = 0; q < rank_; ++q) n[q] = static_cast<ptrdiff_t>(dims_[rank_ - 1 - q]);
  for (int q = 0; q < rank_; ++q) nc[q] = n[q];
  nc[rank_ - 1] = n[rank_ - 1] / 2 + 1;
  ptrdiff_t local_n0 = 0, local_0_start = 0, local_n1 = 0, local_1_start = 0;
  const ptrdiff_t alloc =
      fftw_mpi_local_size_transposed(rank_, nc, comm_.raw(), &local_n0, &local_0_start, &local_n1, &local_1_start);
  // The buffer holds this rank's real slab and its part of the transposed complex array, whose
  // sizes differ in general (either may be the larger): FFTW's `alloc` covers both.
  buffer_doubles_ = static_cast<std::size_t>(2 * std::max<ptrdiff_t>(alloc, 1));
  real_ = fftw_alloc_real(buffer_doubles_);
  if (real_ == nullptr) throw std::bad_alloc();
  if (local_n0 > 0) {
    slab_ = Box{{0, 0, 0}, {dims_[0] - 1, dims_[1] - 1, dims_[2] - 1}};
    slab_.lo[slab_dim_] = local_0_start;
    slab_.hi[slab_dim_] = local_0_start + local_n0 - 1;
  }
  const Index nx_padded = 2 * (dims_[0] / 2 + 1);  // FFTW's in-place padding of the last dimension
  slab_stride_[1] = nx_padded;
  slab_stride_[2] = nx_padded * (rank_ == 3 ? dims_[1] : Index(local_n0));

  // Complex layout after the transposed forward transform: the first two FFTW dimensions
  // swapped, the (new) first one distributed: (ky, kz, kx) in 3D, (kx, ky) otherwise.
  complex_n1_ = local_n1;
  complex_1_start_ = local_1_start;
  Index complex_count = Index(local_n1);
  for (int q = 0; q < rank_; ++q)
    if (q != 1) complex_count *= Index(nc[q]);
  green_.assign(static_cast<std::size_t>(complex_count), 0.0);

  auto* complex_view = reinterpret_cast<fftw_complex*>(real_);
  plan_forward_ =
      fftw_mpi_plan_dft_r2c(rank_, n, real_, complex_view, comm_.raw(), FFTW_ESTIMATE | FFTW_MPI_TRANSPOSED_OUT);
  plan_backward_ =
      fftw_mpi_plan_dft_c2r(rank_, n, complex_view, real_, comm_.raw(), FFTW_ESTIMATE | FFTW_MPI_TRANSPOSED_IN);
  if (plan_forward_ == nullptr || plan_backward_ == nullptr)
    throw std::runtime_error("PoissonFFT: FFTW planning failed");

  // Redistribution plan between the patches and the slabs (mesh/slab_transfer.hpp).
  for (int p : root.local_patches()) local_boxes_.push_back(root.box(p));
  transfer_ = std::make_unique<SlabTransfer>(root, slab_);

  if (boundaries == Boundaries::Periodic)
    build_green_periodic();
  else
    build_green_isolated();
}

PoissonFFT::~PoissonFFT() {
  if (plan_forward_ != nullptr) fftw_destroy_plan(as_plan(plan_forward_));
  if (plan_backward_ != nullptr) fftw_destroy_plan(as_plan(plan_backward_));
  if (real_ != nullptr) fftw_free(real_);
}

// Visit every local complex element of the transposed layout with its wave-number indices
// (mx, my, mz) on the FFT grid and its position in the complex array.
template <class F>
void PoissonFFT::for_each_mode(F&& f) const {
  const Index nxc = dims_[0] / 2 + 1;
  std::size_t n = 0;
  if (rank_ == 3) {
    for (Index my = complex_1_start_; my < complex_1_start_ + complex_n1_; ++my)
      for (Index mz = 0; mz < dims_[2]; ++mz)
        for (Index mx = 0; mx < nxc; ++mx) f(mx, my, mz, n++);
  } else {
    for (Index mx = complex_1_start_; mx < complex_1_start_ + complex_n1_; ++mx)
      for (Index my = 0; my < dims_[1]; ++my) f(mx, my, Index(0), n++);
  }
}

void PoissonFFT::build_green_periodic() {
  // Discrete: G(k) = 1/λ(k) with λ the eigenvalue of the discrete Laplacian on mode m.
  // Continuous: G(k) = −1/|k|², with k_d the signed wave number of mode m (|m| ≤ N/2).
  // Deconvolved: G(k) = −1/(|k|² W(k)), W = Π_d sinc(k_d Δx_d / 2)^p. Unused dimensions (one cell, m = 0) contribute nothing. The 1/N
  // of FFTW's unnormalised inverse is folded in.
  const double total = double(dims_[0]) * double(dims_[1]) * double(dims_[2]);
  const bool deconvolved = green_kind_ == Green::Deconvolved;
  const bool spectral = deconvolved || green_kind_ == Green::Continuous;  // −|k|² rather than λ(k)
  std::array<std::vector<double>, 3> part, window;
  for (int d = 0; d < 3; ++d) {
    auto& v = part[static_cast<std::size_t>(d)];
    auto& w = window[static_cast<std::size_t>(d)];
    v.resize(static_cast<std::size_t>(dims_[d]));
    w.resize(static_cast<std::size_t>(dims_[d]));
    const double h = dx_[static_cast<std::size_t>(d)];
    for (Index m = 0; m < dims_[d]; ++m) {
      const Index signed_m = 2 * m <= dims_[d] ? m : m - dims_[d];
      const double theta = std::numbers::pi * double(signed_m) / double(dims_[d]);  // k Δx / 2
      const double sinc = signed_m == 0 ? 1.0 : std::sin(theta) / theta;
      const double k = 2.0 * theta / h;
      v[static_cast<std::size_t>(m)] =
          spectral ? -k * k : -(2.0 - 2.0 * std::cos(2.0 * std::numbers::pi * double(m) / double(dims_[d]))) / (h * h);
      w[static_cast<std::size_t>(m)] = std::pow(sinc, window_power_);
    }
  }
  for_each_mode([&](Index mx, Index my, Index mz, std::size_t n) {
    const auto x = static_cast<std::size_t>(mx), y = static_cast<std::size_t>(my), z = static_cast<std::size_t>(mz);
    const double lambda = part[0][x] + part[1][y] + part[2][z];
    const double w = deconvolved ? window[0][x] * window[1][y] * window[2][z] : 1.0;
    green_[n] = (mx == 0 && my == 0 && mz == 0) ? 0.0 : 1.0 / (lambda * w * total);
  });
}

void PoissonFFT::build_green_isolated() {
  // The free-space Green's function of one cell at the minimum-image offsets of the padded grid
  // (offsets −N..N−1 per dimension), times the cell volume, transformed once. The kernel is real
  // and even, so its transform is real: keep the real part.
  int dim = 0;
  double volume = 1.0;
  for (int d = 0; d < 3; ++d)
    if (dims_[d] > 1) {
      ++dim;
      volume *= dx_[static_cast<std::size_t>(d)];
    }
  double h = 0.0;
  for (int d = 0; d < 3; ++d)
    if (dims_[d] > 1) h = dx_[static_cast<std::size_t>(d)];
  const double pi = std::numbers::pi;
  auto kernel = [&](double r) {
    if (dim == 3) return r == 0.0 ? -2.380077363979553 / (4.0 * pi * h) : -1.0 / (4.0 * pi * r);
    if (dim == 2) return r == 0.0 ? (std::log(h) - 1.0611754056889242) / (2.0 * pi) : std::log(r) / (2.0 * pi);
    return r == 0.0 ? h / 8.0 : 0.5 * r;
  };
  std::memset(real_, 0, sizeof(double) * buffer_doubles_);
  if (!slab_.empty())
    for_each_cell(slab_, [&](Index i, Index j, Index k) {
      const Index c[3] = {i, j, k};
      double r2 = 0.0;
      for (int d = 0; d < 3; ++d) {
        if (dims_[d] == 1) continue;
        const Index half = dims_[d] / 2;
        const Index o = c[d] < half ? c[d] : c[d] - dims_[d];
        const double x = double(o) * dx_[static_cast<std::size_t>(d)];
        r2 += x * x;
      }
      slab_at(i, j, k) = volume * kernel(std::sqrt(r2));
    });
  fftw_execute(as_plan(plan_forward_));
  const double total = double(dims_[0]) * double(dims_[1]) * double(dims_[2]);
  for (std::size_t n = 0; n < green_.size(); ++n) green_[n] = real_[2 * n] / total;
}

void PoissonFFT::solve(const std::vector<const FieldSet*>& rhs, int rhs_field, const std::vector<FieldSet*>& phi,
                       int phi_field) {
  if (rhs.size() != local_boxes_.size() || phi.size() != local_boxes_.size())
    throw std::invalid_argument("PoissonFFT::solve: one rhs and one phi field set per local patch");
  for (std::size_t s = 0; s < local_boxes_.size(); ++s)
    if (!rhs[s]->grown().contains(local_boxes_[s]) || !phi[s]->grown().contains(local_boxes_[s]) || rhs_field < 0 ||
        rhs_field >= rhs[s]->num_fields() || phi_field < 0 || phi_field >= phi[s]->num_fields())
      throw std::invalid_argument("PoissonFFT::solve: a field set does not hold its patch or the field");

  // Patches → slabs. The isolated grid's padding must be zero again (the inverse transform of the
  // previous solve filled it); FFTW's in-place row padding is never read.
  const SlabView view{real_, slab_, slab_stride_[1], slab_stride_[2]};
  if (boundaries_ == Boundaries::Isolated) std::memset(real_, 0, sizeof(double) * buffer_doubles_);
  std::vector<ConstPatchArray> in;
  for (const FieldSet* f : rhs) in.push_back({&f->layout(), f->field(rhs_field)});
  transfer_->to_slab(in, view);

  fftw_execute(as_plan(plan_forward_));
  for (std::size_t n = 0; n < green_.size(); ++n) {
    real_[2 * n] *= green_[n];
    real_[2 * n + 1] *= green_[n];
  }
  fftw_execute(as_plan(plan_backward_));

  // Slabs → patches: the same pieces the other way.
  std::vector<PatchArray> out;
  for (FieldSet* f : phi) out.push_back({&f->layout(), f->field(phi_field)});
  transfer_->to_patches(view, out);
}

}  // namespace strata
