// Gaussian random fields and LPT displacements on slabs (see initial_conditions.hpp).
#include "strata/cosmology/initial_conditions.hpp"

#include <fftw3.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "strata/core/error.hpp"
#include "strata/parallel/comm.hpp"

namespace strata::cosmology {

namespace {

using cplx = std::complex<double>;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// A uniform deviate in (0, 1], 53 bits.
double unit_open(std::uint64_t bits) { return double((bits >> 11) + 1) * 0x1.0p-53; }

// Signed wavenumber of FFT index m of an N grid: [−N/2, N/2) for even N.
std::int64_t signed_mode(std::int64_t m, std::int64_t n) { return 2 * m < n ? m : m - n; }

// The 3D complex FFT on slabs: real space [z_local][y][x], Fourier space [ky_local][kz][kx], both
// split by slab_start. Unnormalised; backward = sign +1 (δ(x) = Σ δ_k e^{ik·x}).
class SlabFft {
 public:
  SlabFft(std::int64_t n, MPI_Comm comm) : n_(n), comm_(comm) {
    MPI_Comm_rank(comm, &rank_);
    MPI_Comm_size(comm, &ranks_);
    start_.resize(static_cast<std::size_t>(ranks_) + 1);
    for (int r = 0; r <= ranks_; ++r) start_[static_cast<std::size_t>(r)] = slab_start(n, r, ranks_);
    line_ = fftw_alloc_complex(static_cast<std::size_t>(n));
    if (line_ == nullptr) throw std::bad_alloc();
    forward_ = fftw_plan_dft_1d(int(n), line_, line_, FFTW_FORWARD, FFTW_ESTIMATE);
    backward_ = fftw_plan_dft_1d(int(n), line_, line_, FFTW_BACKWARD, FFTW_ESTIMATE);
    if (forward_ == nullptr || backward_ == nullptr)
      throw std::runtime_error("initial conditions: FFTW planning failed");
  }
  ~SlabFft() {
    fftw_destroy_plan(forward_);
    fftw_destroy_plan(backward_);
    fftw_free(line_);
  }
  SlabFft(const SlabFft&) = delete;
  SlabFft& operator=(const SlabFft&) = delete;

  std::int64_t first() const { return start_[static_cast<std::size_t>(rank_)]; }
  std::int64_t count() const { return start_[static_cast<std::size_t>(rank_) + 1] - first(); }
  std::size_t local_size() const { return static_cast<std::size_t>(count() * n_ * n_); }

  // Fourier [ky_l][kz][kx] → real part of the field, [z_l][y][x].
  std::vector<double> backward(std::vector<cplx> a) {
    const std::int64_t n = n_, c = count();
    for (std::int64_t p = 0; p < c; ++p) {
      cplx* plane = a.data() + p * n * n;
      for (std::int64_t kz = 0; kz < n; ++kz) transform(plane + kz * n, 1, backward_);  // along x
      for (std::int64_t x = 0; x < n; ++x) transform(plane + x, n, backward_);          // along z
    }
    std::vector<cplx> b = transpose(a);  // [z_l][ky][x]
    for (std::int64_t p = 0; p < c; ++p)
      for (std::int64_t x = 0; x < n; ++x) transform(b.data() + p * n * n + x, n, backward_);  // along y
    std::vector<double> out(b.size());
    for (std::size_t i = 0; i < b.size(); ++i) out[i] = b[i].real();
    return out;
  }

  // Real field [z_l][y][x] → Fourier [ky_l][kz][kx] (unnormalised).
  std::vector<cplx> forward(const std::vector<double>& f) {
    const std::int64_t n = n_, c = count();
    std::vector<cplx> a(f.begin(), f.end());
    for (std::int64_t p = 0; p < c; ++p) {
      cplx* plane = a.data() + p * n * n;
      for (std::int64_t y = 0; y < n; ++y) transform(plane + y * n, 1, forward_);  // along x
      for (std::int64_t x = 0; x < n; ++x) transform(plane + x, n, forward_);      // along y
    }
    std::vector<cplx> b = transpose(a);  // [ky_l][z][kx]
    for (std::int64_t p = 0; p < c; ++p)
      for (std::int64_t x = 0; x < n; ++x) transform(b.data() + p * n * n + x, n, forward_);  // along z
    return b;
  }

 private:
  void transform(cplx* base, std::int64_t stride, fftw_plan plan) {
    auto* l = reinterpret_cast<cplx*>(line_);
    for (std::int64_t i = 0; i < n_; ++i) l[i] = base[i * stride];
    fftw_execute_dft(plan, line_, line_);
    for (std::int64_t i = 0; i < n_; ++i) base[i * stride] = l[i];
  }

  // [a_l][b][x] split along a → [b_l][a][x] split along b (both by start_).
  std::vector<cplx> transpose(const std::vector<cplx>& in) {
    const std::int64_t n = n_, mine = first(), c = count();
    std::vector<cplx> send(in.size()), out(in.size());
    std::vector<int> sc(static_cast<std::size_t>(ranks_)), sd(sc.size()), rc(sc.size()), rd(sc.size());
    std::size_t pos = 0;
    auto as_int = [](std::int64_t v) {
      if (v > std::numeric_limits<int>::max())
        throw std::length_error("initial conditions: slab too large for MPI counts");
      return static_cast<int>(v);
    };
    for (int r = 0; r < ranks_; ++r) {
      const std::int64_t b0 = start_[static_cast<std::size_t>(r)], b1 = start_[static_cast<std::size_t>(r) + 1];
      sd[static_cast<std::size_t>(r)] = as_int(std::int64_t(pos) * 2);
      for (std::int64_t al = 0; al < c; ++al)
        for (std::int64_t b = b0; b < b1; ++b) {
          std::memcpy(&send[pos], &in[static_cast<std::size_t>((al * n + b) * n)], sizeof(cplx) * std::size_t(n));
          pos += static_cast<std::size_t>(n);
        }
      sc[static_cast<std::size_t>(r)] = as_int(2 * c * (b1 - b0) * n);
      const std::int64_t a0 = start_[static_cast<std::size_t>(r)], a1 = start_[static_cast<std::size_t>(r) + 1];
      rc[static_cast<std::size_t>(r)] = as_int(2 * (a1 - a0) * c * n);
    }
    for (int r = 1; r < ranks_; ++r)
      rd[static_cast<std::size_t>(r)] = rd[static_cast<std::size_t>(r) - 1] + rc[static_cast<std::size_t>(r) - 1];
    std::vector<cplx> recv(in.size());
    Comm(comm_).count_all_to_all(sc.data(), sizeof(double));
    MPI_Alltoallv(send.data(), sc.data(), sd.data(), MPI_DOUBLE, recv.data(), rc.data(), rd.data(), MPI_DOUBLE, comm_);
    pos = 0;
    for (int r = 0; r < ranks_; ++r) {
      const std::int64_t a0 = start_[static_cast<std::size_t>(r)], a1 = start_[static_cast<std::size_t>(r) + 1];
      for (std::int64_t a = a0; a < a1; ++a)
        for (std::int64_t bl = 0; bl < c; ++bl) {
          std::memcpy(&out[static_cast<std::size_t>((bl * n + a) * n)], &recv[pos], sizeof(cplx) * std::size_t(n));
          pos += static_cast<std::size_t>(n);
        }
    }
    (void)mine;
    return out;
  }

  std::int64_t n_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  std::vector<std::int64_t> start_;
  fftw_complex* line_ = nullptr;
  fftw_plan forward_ = nullptr, backward_ = nullptr;
};

// Visit this rank's Fourier elements [ky_l][kz][kx] with signed wavenumbers and position.
template <class F>
void for_each_mode(std::int64_t n, std::int64_t ky0, std::int64_t nky, F&& f) {
  std::size_t c = 0;
  for (std::int64_t ky = ky0; ky < ky0 + nky; ++ky)
    for (std::int64_t kz = 0; kz < n; ++kz)
      for (std::int64_t kx = 0; kx < n; ++kx, ++c) f(signed_mode(kx, n), signed_mode(ky, n), signed_mode(kz, n), c);
}

// Whether a mode is kept: not m = 0, no Nyquist component, and (sphere cut) |m| < N/2.
bool kept(std::int64_t mx, std::int64_t my, std::int64_t mz, std::int64_t n, bool sphere) {
  if (mx == 0 && my == 0 && mz == 0) return false;
  if (n % 2 == 0 && (2 * mx == -n || 2 * my == -n || 2 * mz == -n)) return false;
  if (sphere && 4 * (mx * mx + my * my + mz * mz) >= n * n) return false;
  return true;
}

bool canonical(std::int64_t mx, std::int64_t my, std::int64_t mz) {
  if (mz != 0) return mz > 0;
  if (my != 0) return my > 0;
  return mx > 0;
}

}  // namespace

std::array<double, 2> mode_gaussians(std::uint64_t seed, std::int64_t mx, std::int64_t my, std::int64_t mz) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ static_cast<std::uint64_t>(mx));
  h = splitmix64(h ^ static_cast<std::uint64_t>(my));
  h = splitmix64(h ^ static_cast<std::uint64_t>(mz));
  const double u1 = unit_open(splitmix64(h ^ 0x5851f42d4c957f2dULL));
  const double u2 = unit_open(splitmix64(h ^ 0x14057b7ef767814fULL));
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double t = 2.0 * std::numbers::pi * u2;
  return {r * std::cos(t), r * std::sin(t)};
}

IcField lpt_fields(const Cosmology& cosmology, const IcOptions& o, const ModeFunction& modes, MPI_Comm comm) {
  const std::int64_t n = o.n;
  if (n < 2 || n > (std::int64_t(1) << 20))
    throw InputError("initial conditions: the grid needs 2 <= N <= 2^20 cells per side");
  if (o.lpt_order != 1 && o.lpt_order != 2) throw InputError("initial conditions: lpt_order must be 1 or 2");
  if (!(o.scale_factor > 0.0)) throw InputError("initial conditions: the scale factor must be > 0");
  SlabFft fft(n, comm);
  const std::int64_t first = fft.first(), count = fft.count();
  const double two_pi = 2.0 * std::numbers::pi;

  // δ_k on this rank's Fourier slab, Hermitian by construction.
  std::vector<cplx> dk(fft.local_size());
  for_each_mode(n, first, count, [&](std::int64_t mx, std::int64_t my, std::int64_t mz, std::size_t c) {
    if (!kept(mx, my, mz, n, o.sphere_cut)) return;
    dk[c] = canonical(mx, my, mz) ? modes(mx, my, mz) : std::conj(modes(-mx, -my, -mz));
  });

  IcField out;
  out.n = n;
  out.z_start = first;
  out.z_count = count;
  // ψ_k = i k δ_k / k² = i m δ_k / (2π |m|²): the spectral derivative −∇∇⁻².
  auto component = [&](const std::vector<cplx>& src, int d, double scale) {
    std::vector<cplx> t(src.size());
    for_each_mode(n, first, count, [&](std::int64_t mx, std::int64_t my, std::int64_t mz, std::size_t c) {
      if (src[c] == cplx(0.0, 0.0)) return;
      const std::int64_t m[3] = {mx, my, mz};
      const double m2 = double(mx * mx + my * my + mz * mz);
      t[c] = cplx(0.0, scale * double(m[d]) / (two_pi * m2)) * src[c];
    });
    return fft.backward(std::move(t));
  };
  out.delta = fft.backward(dk);
  for (int d = 0; d < 3; ++d) out.psi1[static_cast<std::size_t>(d)] = component(dk, d, 1.0);

  const double a = o.scale_factor;
  const double om = cosmology.omega_m_at(a);
  out.velocity_factor1 = o.hubble0 * a * cosmology.E(a) * cosmology.growth_rate(a);
  if (o.lpt_order == 2) {
    // φ1,ij = inverse of (k_i k_j / k²) δ_k (φ1_k = −δ_k/k², ∂_i∂_j ↔ −k_i k_j).
    std::array<std::vector<double>, 6> h;
    const int pairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    for (int q = 0; q < 6; ++q) {
      std::vector<cplx> t(dk.size());
      for_each_mode(n, first, count, [&](std::int64_t mx, std::int64_t my, std::int64_t mz, std::size_t c) {
        const std::int64_t m[3] = {mx, my, mz};
        const double m2 = double(mx * mx + my * my + mz * mz);
        if (m2 > 0) t[c] = dk[c] * (double(m[pairs[q][0]]) * double(m[pairs[q][1]]) / m2);
      });
      h[static_cast<std::size_t>(q)] = fft.backward(std::move(t));
    }
    std::vector<double> s(out.delta.size());
    for (std::size_t c = 0; c < s.size(); ++c)
      s[c] = h[0][c] * h[1][c] + h[0][c] * h[2][c] + h[1][c] * h[2][c] - h[3][c] * h[3][c] - h[4][c] * h[4][c] -
             h[5][c] * h[5][c];
    std::vector<cplx> sk = fft.forward(s);
    const double norm = 1.0 / (double(n) * double(n) * double(n));
    for_each_mode(n, first, count, [&](std::int64_t mx, std::int64_t my, std::int64_t mz, std::size_t c) {
      sk[c] = kept(mx, my, mz, n, o.sphere_cut) ? sk[c] * norm : cplx(0.0, 0.0);
    });
    // ψ2 = (D2/D1²) ∇φ2 with ∇²φ2 = S: ψ2_k = −(D2/D1²) i k S_k / k² = (3/7) Ω^(−1/143) i k S_k/k².
    const double c2 = (3.0 / 7.0) * std::pow(om, -1.0 / 143.0);
    for (int d = 0; d < 3; ++d) out.psi2[static_cast<std::size_t>(d)] = component(sk, d, c2);
    out.velocity_factor2 = o.hubble0 * a * cosmology.E(a) * 2.0 * std::pow(om, 6.0 / 11.0);
  }
  return out;
}

IcField gaussian_random_field(const LinearPower& power, const IcOptions& o, MPI_Comm comm) {
  if (!(o.box_mpc_h > 0.0)) throw InputError("initial conditions: the box size must be > 0");
  const Cosmology& cosmology = power.cosmology();
  const double growth = cosmology.growth_factor(o.scale_factor);
  const double volume = o.box_mpc_h * o.box_mpc_h * o.box_mpc_h;
  const double kf = 2.0 * std::numbers::pi / o.box_mpc_h;
  const ModeFunction modes = [&](std::int64_t mx, std::int64_t my, std::int64_t mz) {
    const double k = kf * std::sqrt(double(mx * mx + my * my + mz * mz));
    const double amplitude = growth * std::sqrt(power(k) / (2.0 * volume));
    auto g = mode_gaussians(o.seed, mx, my, mz);
    double scale = o.inverted ? -amplitude : amplitude;
    // ⟨g0² + g1²⟩ = 2: a fixed mode has exactly that modulus.
    if (o.fixed_amplitude) scale *= std::sqrt(2.0) / std::hypot(g[0], g[1]);
    return cplx(scale * g[0], scale * g[1]);
  };
  return lpt_fields(cosmology, o, modes, comm);
}

}  // namespace strata::cosmology
