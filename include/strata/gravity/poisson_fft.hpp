// The root-level Poisson solver: ∇²φ = f on the whole domain by FFT (FFTW's MPI interface, slab
// decomposition along the slowest active axis), periodic or isolated (Hockney & Eastwood 1988).
#pragma once

// Contract. The caller passes f already scaled (f = 4πG/a (ρ − ρ̄) for a periodic box: the mean
// must be removed, the k = 0 mode is set to zero whatever it holds; f = 4πG/a ρ for isolated
// boundaries). The solver reads the interior cells of f on the local patches of the root level,
// moves them into FFTW's slabs (one MPI_Alltoallv), multiplies the transform by the Green's
// function, transforms back and moves φ into the interior cells of the caller's FieldSets (the
// reverse Alltoallv). Ghost cells of φ are not touched: with periodic boundaries Level::fill_ghosts
// (sibling copies and periodic images) gives them the values of the global solution exactly; with
// isolated boundaries the caller chooses the rule for the ghosts beyond the domain faces (see
// extrapolate_domain_ghosts in accel.hpp).
//
// Green's functions.
//  - Periodic: the inverse eigenvalues of the discrete (2d+1)-point Laplacian,
//        G(k) = 1 / λ(k),   λ(k) = −Σ_d (2 − 2 cos(k_d Δx_d)) / Δx_d²,   G(0) = 0,
//    rather than −1/|k|². With it the FFT solution is the exact solution of the same
//    finite-difference equations the multigrid solver of the refined levels uses (to round-off):
//    the root and the refined levels see one discrete operator, so the potential and its
//    finite-difference acceleration are consistent across coarse–fine boundaries and a level
//    covering the whole root reproduces the root solution. The price is the usual second-order
//    error, ≈ (kΔx)²/12 relative for a single mode, instead of the spectral answer.
//  - Periodic, continuous (Green::Continuous, ENZO's root choice): G(k) = −1/|k|², k_d the signed
//    wave number of mode m (|m_d| ≤ N_d/2), nothing divided out. A single Fourier mode of f is
//    solved exactly (the spectral answer, to round-off) at every wave number up to the Nyquist;
//    it is not the multigrid levels' operator, so with refined levels the root and the levels see
//    different discrete operators at the cell scale (as in ENZO, whose refined levels also use a
//    7-point multigrid); the driver allows it with gas and refined levels (gravity.green_function).
//  - Periodic, deconvolved (Green::Deconvolved, the particle-mesh choice of GADGET's PM part and
//    of Hockney & Eastwood's PM codes): G(k) = −1/(|k|² W(k)), W(k) = Π_d sinc(k_d Δx_d/2)^p.
//    With p = 6 for TSC (p = 4 for CIC) it divides out the kernel's window twice, once for the
//    mass assignment and once for the force interpolation, so that with a fourth-order gradient
//    the force on a long-wavelength mode is exact to O((kΔx)⁴) instead of short by ≈ (kΔx)²/3
//    (second-order Laplacian and gradient, TSC both ways). It is right only when all the
//    gravitating mass was deposited with that kernel (particles only: a gas density is a cell
//    average, not a deposit), and it is not the operator of the multigrid levels: the driver
//    allows it on uniform particle-only grids (gravity.green_function).
//  - Isolated (every active face non-periodic): zero padding to twice the domain in each active
//    dimension and cyclic convolution with the free-space Green's function of a cell, sampled at
//    the minimum-image cell offsets of the padded grid and transformed once in the constructor:
//      3D: G(r) = −1/(4π r), self value −2.3800772/(4π Δx): the average of 1/r over a cube of
//          side Δx seen from its centre is (3 ln(2+√3) − π/2)/Δx;
//      2D: G(r) = ln(r)/(2π), self value (ln Δx − 1.0611755)/(2π): the cell average of ln r is
//          ln Δx + π/4 − 3/2 − ln(2)/2;
//      1D: G(x) = |x|/2, self value Δx/8 (the cell average of |x|/2).
//    φ_i = Σ_j G(x_i − x_j) f_j ΔV: on its own cell a cell's mass acts as a uniform cube (the
//    self value), on the others as a point at its centre, which is what a uniform cube gives
//    there to O(Δx⁴/r⁴) (cubic symmetry: no quadrupole). No periodic images. Isolated boundaries
//    need cubic cells.
//    In 2D the potential is defined up to a constant (that of this G); in 1D it grows as |x|.
//
// Plans are FFTW_ESTIMATE (no timing-dependent choice of algorithm): the same rank count gives
// the same bits run after run. Results on different rank counts agree to round-off.
#include <array>
#include <memory>
#include <vector>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"
#include "strata/parallel/comm.hpp"

namespace strata {

class Level;
class SlabTransfer;

class PoissonFFT {
 public:
  enum class Boundaries { Periodic, Isolated };
  enum class Green { DiscreteLaplacian, Continuous, Deconvolved };

  // `root` is a level whose patches tile the whole domain (the root level); only its boxes,
  // owners, cell sizes and communicator are read (and kept: the solver does not hold the level).
  // Throws std::invalid_argument when the patches do not tile the domain, when `Periodic` is asked
  // of a domain with a non-periodic active face (or `Isolated` of one with a periodic active
  // face), or when isolated cells are not cubic. Collective: builds the FFTW plans (and, for
  // isolated boundaries, the transformed Green's function).
  // `green` and `window_power` (p above) choose the periodic Green's function (p is read only by
  // Deconvolved); Continuous or Deconvolved with isolated boundaries throws std::invalid_argument, as does p outside [0, 8].
  PoissonFFT(const Level& root, Boundaries boundaries, Green green = Green::DiscreteLaplacian, int window_power = 0);
  ~PoissonFFT();
  PoissonFFT(const PoissonFFT&) = delete;
  PoissonFFT& operator=(const PoissonFFT&) = delete;

  // Collective. `rhs[n]` and `phi[n]` are the field sets of the n-th local patch of the root
  // (Level::local_patches() order); field `rhs_field` of the first holds f on (at least) the
  // patch's interior, field `phi_field` of the second receives φ on the interior. They may be the
  // same FieldSet (two fields of a patch's data).
  void solve(const std::vector<const FieldSet*>& rhs, int rhs_field, const std::vector<FieldSet*>& phi, int phi_field);

  Boundaries boundaries() const { return boundaries_; }
  // The FFT grid (the domain, or the padded domain for isolated boundaries) and this rank's slab.
  const IntVect& fft_dims() const { return dims_; }
  const Box& local_slab() const { return slab_; }
  // Bytes this rank's solver holds: FFTW's in-place slab buffer and the Green's function.
  std::size_t bytes() const { return (buffer_doubles_ + green_.capacity()) * sizeof(double); }

 private:
  void build_green_periodic();
  void build_green_isolated();
  template <class F>
  void for_each_mode(F&& f) const;
  double& slab_at(Index i, Index j, Index k) {
    return real_[static_cast<std::size_t>((i - slab_.lo[0]) + slab_stride_[1] * (j - slab_.lo[1]) +
                                          slab_stride_[2] * (k - slab_.lo[2]))];
  }

  Boundaries boundaries_;
  Green green_kind_;
  int window_power_;
  Comm comm_;
  Box domain_;                  // the root's index box
  IntVect dims_;                // FFT grid, per dimension (1 in unused ones)
  std::array<double, 3> dx_{};  // root cell size
  int rank_ = 0;                // of the FFTW transform (2 or 3)
  int slab_dim_ = 0;            // the strata dimension FFTW distributes (the slowest, 1 or 2)
  Box slab_;                    // this rank's real slab in FFT-grid indices (may be empty)
  Index slab_stride_[3] = {1, 0, 0};
  Index complex_n1_ = 0, complex_1_start_ = 0;  // this rank's part of the transposed complex array
  std::vector<Box> local_boxes_;                // boxes of the local patches, local_patches order
  std::unique_ptr<SlabTransfer> transfer_;      // patches ↔ slabs
  double* real_ = nullptr;  // FFTW's in-place buffer (real view)
  std::size_t buffer_doubles_ = 0;
  std::vector<double> green_;     // per local complex element, normalisation included
  void* plan_forward_ = nullptr;  // fftw_plan
  void* plan_backward_ = nullptr;
};

}  // namespace strata
