// Cosmological initial conditions: a Gaussian random field of the linear density contrast δ on an
// N³ periodic grid, its Zel'dovich displacement (Zel'dovich 1970) and, optionally, the
// second-order Lagrangian (2LPT) displacement (Scoccimarro 1998; Crocce, Pueblas & Scoccimarro
// 2006), computed on a communicator with O(N³/ranks) memory per rank.
//
// Conventions (lengths in box units unless said otherwise, the box is [0,1)³):
//   δ(x) = Σ_k δ_k e^{ik·x},  k = 2π m, m ∈ Z³ (FFT index signed into [−N/2, N/2)),
//   <|δ_k|²> = P(|k|_phys) D(a)² / L³  with L the box in Mpc/h, k_phys = 2π|m|/L in h/Mpc,
//   P from LinearPower (normalised to σ8 today, D(1) = 1).
// Sample j of the grid is the field at x_j = j/N (the generator of cosmological_box places it at the
// cell centre (j + 1/2)/N: the realisation's origin is shifted by half a cell, which changes nothing
// statistically).
//
// Modes. Each mode's Gaussian pair (g1, g2) (Box–Muller) comes from a counter-based hash
// (splitmix64 chain) of (seed, m_x, m_y, m_z) of the canonical member of {m, −m}: the one whose
// first non-zero component in the order (m_z, m_y, m_x) is positive; δ_{−m} = conj(δ_m) (δ real).
// δ_m = D(a) sqrt(P/(2L³)) (g1 + i g2), so <|δ_m|²> = P D²/L³. A mode's value depends only on
// (seed, m), not on N nor on the number of ranks: the same seed at a higher resolution keeps the
// large-scale modes. The mode m = 0 is zero; so is every mode with a Nyquist component (|m_d| = N/2,
// N even: the "cube" cut, the default) and, with `sphere_cut`, every mode with |m| ≥ N/2 (N-GenIC's
// SphereMode = 1: isotropic, but it discards the corners of the cube).
//
// Displacements. First order: ψ1 = −∇φ1, ∇²φ1 = δ, i.e. ψ1_k = i k δ_k / k², so δ = −∇·ψ1.
// Second order (2LPT): x = q + ψ1 + ψ2 with
//   ∇²φ2 = Σ_{i<j} (φ1,ii φ1,jj − φ1,ij²)        (φ1 the linear potential at a, D1 included)
//   ψ2 = (D2/D1²) ∇φ2,  D2/D1² ≈ −(3/7) Ω_m(a)^(−1/143)   (Bouchet et al. 1995)
//   so ψ2_k = (3/7) Ω_m(a)^(−1/143) · i k S_k / k²  (S the right-hand side above).
// Velocities (peculiar, v = a dx/dt): v = a H (f1 ψ1 + f2 ψ2) with f1 = dlnD1/dlna (Cosmology::
// growth_rate) and f2 = dlnD2/dlna ≈ 2 Ω_m(a)^(6/11); in code units H = hubble0 E(a), so
//   velocity_factor1 = hubble0 · a E(a) f1(a),  velocity_factor2 = hubble0 · a E(a) f2(a).
//
// Bit identity. The 3D transforms are done as 1D FFTW transforms (one FFTW_ESTIMATE plan of length
// N, executed line by line through one aligned buffer) with explicit MPI_Alltoallv transposes
// between a z-slab layout in real space and a y-slab layout in Fourier space. Every line sees the
// same arithmetic whatever the rank count, so the field is bit-for-bit the same on any number of
// ranks. Slabs: rank r of P holds the planes [r N / P, (r + 1) N / P) (integer division); ranks
// may hold none when P > N.
#pragma once

#include <mpi.h>

#include <array>
#include <complex>
#include <cstdint>
#include <functional>
#include <vector>

#include "strata/cosmology/friedmann.hpp"
#include "strata/cosmology/transfer.hpp"

namespace strata::cosmology {

struct IcOptions {
  std::int64_t n = 64;       // grid cells per side (3D only)
  double box_mpc_h = 100.0;  // comoving box side, Mpc/h
  std::uint64_t seed = 12345;
  double scale_factor = 1.0;  // a at which δ, ψ and the velocity factors are given
  int lpt_order = 1;          // 1 (Zel'dovich) or 2 (2LPT)
  bool sphere_cut = false;    // zero |m| >= N/2 too (default: only the Nyquist planes)
  // Variance suppression (Angulo & Pontzen 2016): fixed sets every mode's amplitude to its
  // expectation, |δ_k|² = P(k)/V, keeping the random phase; inverted flips every phase by π
  // (δ → −δ). The pair (inverted = false, true) cancels the odd-order mode-coupling terms in the
  // mean of their power spectra.
  bool fixed_amplitude = false;
  bool inverted = false;
  double hubble0 = 1.0;       // H0 in the velocity unit wanted (CodeUnits::hubble0 for code units)
};

// One rank's slab of the real-space fields: planes z ∈ [z_start, z_start + z_count), each plane
// N × N with x fastest: element (i, j, k) at (k − z_start) N² + j N + i.
struct IcField {
  std::int64_t n = 0;
  std::int64_t z_start = 0, z_count = 0;
  std::vector<double> delta;                // linear δ at a
  std::array<std::vector<double>, 3> psi1;  // first-order displacement at a, box units
  std::array<std::vector<double>, 3> psi2;  // second-order displacement at a (empty if lpt_order 1)
  double velocity_factor1 = 0.0;            // v = factor1 ψ1 + factor2 ψ2
  double velocity_factor2 = 0.0;

  std::size_t size() const { return delta.size(); }
  double displacement(int d, std::size_t c) const {
    const auto u = static_cast<std::size_t>(d);
    return psi1[u][c] + (psi2[u].empty() ? 0.0 : psi2[u][c]);
  }
  double velocity(int d, std::size_t c) const {
    const auto u = static_cast<std::size_t>(d);
    return velocity_factor1 * psi1[u][c] + (psi2[u].empty() ? 0.0 : velocity_factor2 * psi2[u][c]);
  }
};

// The linear δ_m of one canonical mode (signed integer wavenumbers), D(a) included.
using ModeFunction = std::function<std::complex<double>(std::int64_t mx, std::int64_t my, std::int64_t mz)>;

// The slab of planes of rank r of `ranks` for an N grid.
inline std::int64_t slab_start(std::int64_t n, int r, int ranks) { return n * r / ranks; }

// The displacement fields of the linear field given mode by mode: `modes` is asked for canonical
// modes only (never m = 0 or a cut mode), Hermitian symmetry is imposed. Uses options n,
// scale_factor, lpt_order, sphere_cut, hubble0. Collective on `comm`. Throws InputError for
// n < 2 or lpt_order not 1 or 2.
IcField lpt_fields(const Cosmology& cosmology, const IcOptions& options, const ModeFunction& modes, MPI_Comm comm);

// The Gaussian random field of `power` (see above) and its displacements. Collective.
IcField gaussian_random_field(const LinearPower& power, const IcOptions& options, MPI_Comm comm);

// The pair of unit Gaussians of mode m for `seed` (exposed for tests).
std::array<double, 2> mode_gaussians(std::uint64_t seed, std::int64_t mx, std::int64_t my, std::int64_t mz);

}  // namespace strata::cosmology
