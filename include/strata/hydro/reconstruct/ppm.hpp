// Piecewise-parabolic reconstruction with characteristic tracing to time-averaged interface states.
// Colella & Woodward 1984 (CW84): eqs. 1.6–1.10 parabolae, 1.14–1.17 steepening, A.1–A.7 flattening, §3 tracing.
#pragma once

#include <algorithm>
#include <cmath>

#include "strata/hydro/pencil.hpp"
#include "strata/hydro/reconstruct/limiters.hpp"

namespace strata::hydro {

// The pencil is processed in chunks of kChunk interfaces; each chunk keeps its parabolae, steepening
// and flattening coefficients in fixed-size stack buffers (about 20 kB), so reconstruct() allocates
// nothing and the loops over the contiguous index vectorise. Uniform grid spacing is assumed.
struct ReconPPM {
  static constexpr const char* name = "ppm";
  // Flattening of cell j reads p and u at j ± 2 for itself and its upwind neighbour: j ± 3, and the
  // first interface needs cell first − 1.
  static constexpr int ghosts = 4;
  // A pencil of 64 cells has 65 interfaces: one chunk. (With 64 the 65th interface was a chunk of
  // its own, every loop of it a scalar remainder.)
  static constexpr int kChunk = 72;

  // CW84's parameters for a γ-law gas: contact steepening (eqs. 1.16–1.17, and the pressure test
  // with K0) and flattening (Appendix: ω1, ε; ω2 is `hydro.ppm_flattening_omega2`, ctx.flattening_omega2).
  static constexpr double kEta1 = 20.0, kEta2 = 0.05, kSteepEpsilon = 0.01, kK0 = 0.1;
  static constexpr double kOmega1 = 0.75, kFlatEpsilon = 0.33;

  // Interface m lies between cells m−1 and m; fills left/right states for m in [first, last].
  static inline void reconstruct(const PencilView& w, int first, int last, const ReconContext& ctx, PencilView& left,
                                 PencilView& right) {
    // Chunks of equal length (each interface's states depend on its stencil alone, not on the chunking).
    const int count = last - first + 1;
    const int chunks = (count + kChunk - 1) / kChunk;
    const int size = (count + chunks - 1) / chunks;
    for (int m0 = first; m0 <= last; m0 += size) chunk(w, m0, std::min(m0 + size, last + 1), ctx, left, right);
  }

 private:
  // Per-chunk parabolae: cell k of the chunk is pencil cell j0 + k.
  struct Scratch {
    double lo[kMaxPencilVars][kChunk + 1];  // a_L (value at the cell's low edge)
    double hi[kMaxPencilVars][kChunk + 1];  // a_R (value at the cell's high edge)
    double steep[kChunk + 1];               // η_j
    double flat[kChunk + 1];                // f_j
    double sound[kChunk + 1];               // c_j
    double shock[kChunk + 3];               // f̃_j of cells j0 − 1 … j0 + n
    double slope[kChunk + 3];               // δ_m a_j of cells j0 − 1 … j0 + n
    double face[kChunk + 2];                // a_{j−1/2} of faces j0 … j0 + n
  };

  // Interfaces m0 … m1−1: their left states come from cells m0−1 … m1−2, right states from m0 … m1−1.
  static inline void chunk(const PencilView& w, int m0, int m1, const ReconContext& ctx, PencilView& left,
                           PencilView& right) {
    Scratch s;
    const int j0 = m0 - 1;
    const int n = m1 - m0 + 1;
    const double* __restrict rho = w.var[kRho];
    const double* __restrict vel = w.var[kVn];
    const double* __restrict pre = w.var[kP];
    const double gamma = ctx.gamma;

    // Shock detection and flattening (CW84 Appendix, eqs. A.1–A.7 for a uniform grid):
    // f̃_j = max(0, min(1, ω2 ((p_{j+1} − p_{j−1})/(p_{j+2} − p_{j−2}) − ω1))) where the pressure
    // jump is strong, |p_{j+1} − p_{j−1}| > ε min(p_{j+1}, p_{j−1}), and the flow converges, u_{j−1} > u_{j+1}.
    // The ratio of a monotone profile is at most 1, so ω2 = 2 (the default) flattens a captured
    // shock by at most f = 0.5 and CW84's ω2 = 10 to first order (docs/accuracy.md, the six tubes).
    const double omega2 = ctx.flattening_omega2;
    for (int k = 0; k < n + 2; ++k) {
      const int j = j0 - 1 + k;
      const double dp1 = pre[j + 1] - pre[j - 1];
      const double dp2 = pre[j + 2] - pre[j - 2];
      // (`&`, not `&&`: no branch in the loop.)
      const bool strong =
          (std::fabs(dp1) > kFlatEpsilon * std::min(pre[j + 1], pre[j - 1])) & (vel[j - 1] - vel[j + 1] > 0.0);
      const double ratio = dp2 != 0.0 ? dp1 / (dp2 != 0.0 ? dp2 : 1.0) : 1.0;
      const double f = std::max(0.0, std::min(1.0, omega2 * (ratio - kOmega1)));
      s.shock[k] = strong ? f : 0.0;
    }
    // f_j = max(f̃_j, f̃_{j+s_j}), with the neighbour on the low-pressure (pre-shock) side.
    for (int k = 0; k < n; ++k) {
      const int j = j0 + k;
      const double dp = pre[j + 1] - pre[j - 1];
      const double upwind = dp < 0.0 ? s.shock[k + 2] : (dp > 0.0 ? s.shock[k] : 0.0);
      s.flat[k] = std::max(s.shock[k + 1], upwind);
    }
    // Off (ENZO's default for cosmology, PPMFlatteningParameter = 0): CW84's shock test fires at
    // every symmetric pressure maximum of a converging flow (p_{j+2} − p_{j−2} → 0 there), so a
    // smooth collapse would be flattened to first order at its centre.
    if (!ctx.flattening)
      for (int k = 0; k < n; ++k) s.flat[k] = 0.0;
    // Contact detection (CW84 eqs. 1.16–1.17 on a uniform grid, δ²a_j = (a_{j+1} − 2a_j + a_{j−1})/6Δx²):
    // η̃_j = −(δ²ρ_{j+1} − δ²ρ_{j−1}) Δx² / (ρ_{j+1} − ρ_{j−1}) where the second derivative changes
    // sign and the jump is not negligible, |Δρ| > ε min(ρ_{j±1}); η_j = max(0, min(η1 (η̃_j − η2), 1)).
    // Only at a contact: γ K0 |Δρ|/min(ρ_{j±1}) ≥ |Δp|/min(p_{j±1}) (multiplied out, no division).
    for (int k = 0; k < n; ++k) {
      const int j = j0 + k;
      const double d2m = (rho[j] + rho[j - 2]) - 2.0 * rho[j - 1];
      const double d2p = (rho[j + 2] + rho[j]) - 2.0 * rho[j + 1];
      const double drho = rho[j + 1] - rho[j - 1];
      const double rho_min = std::min(rho[j + 1], rho[j - 1]);
      const double p_min = std::min(pre[j + 1], pre[j - 1]);
      const bool contact = gamma * kK0 * std::fabs(drho) * p_min >= std::fabs(pre[j + 1] - pre[j - 1]) * rho_min;
      const bool profile = (d2p * d2m < 0.0) & (std::fabs(drho) - kSteepEpsilon * rho_min > 0.0);
      const double eta_tilde = -(d2p - d2m) / (6.0 * (drho != 0.0 ? drho : 1.0));
      const double eta = std::max(0.0, std::min(kEta1 * (eta_tilde - kEta2), 1.0));
      s.steep[k] = (contact & profile) ? eta : 0.0;
    }
    // Off (hydro.ppm_steepening = false, ENZO's PPMSteepeningParameter = 0): η = 0 leaves the faces
    // as they are (a (1 − 0) + b 0 = a exactly for finite b).
    if (!ctx.steepening)
      for (int k = 0; k < n; ++k) s.steep[k] = 0.0;
    // Sound speeds on their own: sqrt may set errno, which keeps this loop from vectorising unless -fno-math-errno.
    for (int k = 0; k < n; ++k) s.sound[k] = std::sqrt(gamma * pre[j0 + k] / rho[j0 + k]);

    // Parabolae of every variable; density and the advected extras (which jump where density does
    // at a contact) are steepened, velocities and pressure are not.
    for (int q = 0; q < w.num_vars; ++q) {
      if (q == kRho || q >= kPencilBase)
        parabola<true>(w.var[q], j0, n, s, s.lo[q], s.hi[q]);
      else
        parabola<false>(w.var[q], j0, n, s, s.lo[q], s.hi[q]);
    }

    trace(w, m0, m1, ctx, s, left, right);
  }

  template <bool Steepen>
  static inline void parabola(const double* __restrict a, int j0, int n, Scratch& s, double* __restrict lo,
                              double* __restrict hi) {
    double* __restrict slope = s.slope;
    double* __restrict face = s.face;
    // Limited slopes δ_m a_j (CW84 eqs. 1.7–1.8) of cells j0 − 1 … j0 + n.
    for (int k = 0; k < n + 2; ++k) {
      const int j = j0 - 1 + k;
      slope[k] = LimiterMC::slope(a[j] - a[j - 1], a[j + 1] - a[j]);
    }
    // Fourth-order face values a_{j−1/2} = (a_{j−1} + a_j)/2 − (δ_m a_j − δ_m a_{j−1})/6 (CW84 eq. 1.6, uniform grid).
    for (int k = 0; k < n + 1; ++k) {
      const int j = j0 + k;
      face[k] = 0.5 * (a[j - 1] + a[j]) - (slope[k + 1] - slope[k]) * (1.0 / 6.0);
    }
    for (int k = 0; k < n; ++k) {
      const int j = j0 + k;
      const double mean = a[j];
      double al = face[k], ar = face[k + 1];
      if constexpr (Steepen) {
        // Contact steepening toward the discontinuous linear profiles of the neighbours (CW84 eqs. 1.14–1.15):
        // a_L ← a_L (1 − η) + (a_{j−1} + δ_m a_{j−1}/2) η, a_R ← a_R (1 − η) + (a_{j+1} − δ_m a_{j+1}/2) η.
        const double eta = s.steep[k];
        al = al * (1.0 - eta) + (a[j - 1] + 0.5 * slope[k]) * eta;
        ar = ar * (1.0 - eta) + (a[j + 1] - 0.5 * slope[k + 2]) * eta;
      }
      // Flattening toward the cell average near strong shocks (CW84 eq. A.1): a_{L,R} ← f a_j + (1 − f) a_{L,R}.
      const double f = s.flat[k];
      al = f * mean + (1.0 - f) * al;
      ar = f * mean + (1.0 - f) * ar;
      // Monotonicity (CW84 eq. 1.10): flat at a local extremum; otherwise move the edge on the side
      // where the parabola would overshoot so its derivative vanishes there.
      const double da = ar - al;
      const double a6 = 6.0 * (mean - 0.5 * (al + ar));
      const bool extremum = (ar - mean) * (mean - al) <= 0.0;
      const bool overshoot_lo = da * a6 > da * da;
      const bool overshoot_hi = -(da * da) > da * a6;
      lo[k] = extremum ? mean : (overshoot_lo ? 3.0 * mean - 2.0 * ar : al);
      hi[k] = extremum ? mean : (overshoot_hi ? 3.0 * mean - 2.0 * al : ar);
    }
  }

  // Characteristic tracing (CW84 §3, direct Eulerian form, eqs. 3.5–3.11), with the eigenvectors of
  // the primitive Jacobian at the cell average (as Colella 1990 and Stone et al. 2008 §4.2.2).
  // The average of the parabola over the domain of dependence of a wave of speed λ is (CW84 eq. 1.12)
  //   high edge, λ > 0, y = λΔt/Δx:  f_R(y) = a_R − (y/2)(Δa − (1 − 2y/3) a6)
  //   low edge,  λ < 0, y = −λΔt/Δx: f_L(y) = a_L + (y/2)(Δa + (1 − 2y/3) a6)
  // with Δa = a_R − a_L, a6 = 6(a − (a_L + a_R)/2). The reference state is the average over the domain
  // of the fastest wave toward the interface (u + c at the high edge, u − c at the low edge); each
  // slower wave that also reaches the interface corrects it by β_k r_k, β_k = l_k·(W_ref − f(y_k));
  // waves moving away contribute nothing.
  static inline void trace(const PencilView& w, int m0, int m1, const ReconContext& ctx, const Scratch& s,
                           PencilView& left, PencilView& right) {
    const double dtdx = ctx.dtdx;
    const double* __restrict rho = w.var[kRho];
    const double* __restrict vel = w.var[kVn];
    const double* __restrict pre = w.var[kP];
    const int j0 = m0 - 1;

    // Density, normal velocity, pressure: the three acoustic and entropy waves.
    trace_high(rho, vel, pre, s.sound, s.lo[kRho], s.hi[kRho], s.lo[kVn], s.hi[kVn], s.lo[kP], s.hi[kP], left.var[kRho],
               left.var[kVn], left.var[kP], m0, m1, j0, dtdx);
    trace_low(rho, vel, pre, s.sound, s.lo[kRho], s.hi[kRho], s.lo[kVn], s.hi[kVn], s.lo[kP], s.hi[kP], right.var[kRho],
              right.var[kVn], right.var[kP], m0, m1, j0, dtdx);

    // Transverse velocities and extras: advected with u (the entropy wave's speed). The state is the
    // average over the domain of the u-wave if it reaches the interface, else the reference state.
    for (int q = kVt1; q < w.num_vars; ++q) {
      if (q == kP) continue;
      trace_advected(w.var[q], vel, s.sound, s.lo[q], s.hi[q], left.var[q], right.var[q], m0, m1, j0, dtdx);
    }
  }

  // One advected quantity, interfaces m0 … m1−1 (restrict parameters: no run-time alias checks).
  static inline void trace_advected(const double* __restrict a, const double* __restrict vel,
                                    const double* __restrict sound, const double* __restrict alo,
                                    const double* __restrict ahi, double* __restrict l, double* __restrict r, int m0,
                                    int m1, int j0, double dtdx) {
    constexpr double two_thirds = 2.0 / 3.0;
    for (int m = m0; m < m1; ++m) {
      const int k = m - 1 - j0, j = m - 1;
      const double u = vel[j], c = sound[k];
      const double da = ahi[k] - alo[k], a6 = 6.0 * (a[j] - 0.5 * (alo[k] + ahi[k]));
      const double y = u > 0.0 ? dtdx * u : dtdx * std::max(u + c, 0.0);
      l[m] = ahi[k] - (0.5 * y) * (da - (1.0 - two_thirds * y) * a6);
    }
    for (int m = m0; m < m1; ++m) {
      const int k = m - j0, j = m;
      const double u = vel[j], c = sound[k];
      const double da = ahi[k] - alo[k], a6 = 6.0 * (a[j] - 0.5 * (alo[k] + ahi[k]));
      const double y = u < 0.0 ? -(dtdx * u) : dtdx * std::max(c - u, 0.0);
      r[m] = alo[k] + (0.5 * y) * (da + (1.0 - two_thirds * y) * a6);
    }
  }

  // Left state of interface m (m0 ≤ m < m1) from the high edge of cell m − 1; restrict parameters
  // so the loop vectorises without run-time alias checks.
  static inline void trace_high(const double* __restrict rho, const double* __restrict vel,
                                const double* __restrict pre, const double* __restrict sound,
                                const double* __restrict dlo, const double* __restrict dhi,
                                const double* __restrict ulo, const double* __restrict uhi,
                                const double* __restrict plo, const double* __restrict phi, double* __restrict ld,
                                double* __restrict lu, double* __restrict lp, int m0, int m1, int j0, double dtdx) {
    constexpr double two_thirds = 2.0 / 3.0;
    for (int m = m0; m < m1; ++m) {
      const int k = m - 1 - j0, j = m - 1;
      const double d = rho[j], u = vel[j], p = pre[j], c = sound[k];
      const double dd = dhi[k] - dlo[k], d6 = 6.0 * (d - 0.5 * (dlo[k] + dhi[k]));
      const double du = uhi[k] - ulo[k], u6 = 6.0 * (u - 0.5 * (ulo[k] + uhi[k]));
      const double dp = phi[k] - plo[k], p6 = 6.0 * (p - 0.5 * (plo[k] + phi[k]));
      auto avg = [two_thirds](double edge, double delta, double a6, double y) {
        return edge - (0.5 * y) * (delta - (1.0 - two_thirds * y) * a6);
      };
      const double y_ref = dtdx * std::max(u + c, 0.0);
      const double y_0 = dtdx * u, y_m = dtdx * (u - c);
      const double d_ref = avg(dhi[k], dd, d6, y_ref), u_ref = avg(uhi[k], du, u6, y_ref),
                   p_ref = avg(phi[k], dp, p6, y_ref);
      // β− = l−·(W_ref − f(y−)) if u − c > 0; β0 = l0·(W_ref − f(y0)) if u > 0.
      const double inv_c2 = 1.0 / (c * c), rho_over_c = d / c;
      const double beta_m =
          0.5 * ((p_ref - avg(phi[k], dp, p6, y_m)) * inv_c2 - rho_over_c * (u_ref - avg(uhi[k], du, u6, y_m)));
      const double beta_0 = (d_ref - avg(dhi[k], dd, d6, y_0)) - (p_ref - avg(phi[k], dp, p6, y_0)) * inv_c2;
      const double bm = u - c > 0.0 ? beta_m : 0.0;
      const double b0 = u > 0.0 ? beta_0 : 0.0;
      // W = W_ref − β− r− − β0 r0 (CW84 eqs. 3.10–3.11); a non-positive density or pressure falls back to the cell
      // value.
      const double dl = d_ref - (b0 + bm);
      const double pl = p_ref - (c * c) * bm;
      ld[m] = dl > 0.0 ? dl : d;
      lu[m] = u_ref + (c / d) * bm;
      lp[m] = pl > 0.0 ? pl : p;
    }
  }

  // Right state of interface m (m0 ≤ m < m1) from the low edge of cell m: the mirror image of trace_high.
  static inline void trace_low(const double* __restrict rho, const double* __restrict vel, const double* __restrict pre,
                               const double* __restrict sound, const double* __restrict dlo,
                               const double* __restrict dhi, const double* __restrict ulo, const double* __restrict uhi,
                               const double* __restrict plo, const double* __restrict phi, double* __restrict rd,
                               double* __restrict ru, double* __restrict rp, int m0, int m1, int j0, double dtdx) {
    constexpr double two_thirds = 2.0 / 3.0;
    for (int m = m0; m < m1; ++m) {
      const int k = m - j0, j = m;
      const double d = rho[j], u = vel[j], p = pre[j], c = sound[k];
      const double dd = dhi[k] - dlo[k], d6 = 6.0 * (d - 0.5 * (dlo[k] + dhi[k]));
      const double du = uhi[k] - ulo[k], u6 = 6.0 * (u - 0.5 * (ulo[k] + uhi[k]));
      const double dp = phi[k] - plo[k], p6 = 6.0 * (p - 0.5 * (plo[k] + phi[k]));
      auto avg = [two_thirds](double edge, double delta, double a6, double y) {
        return edge + (0.5 * y) * (delta + (1.0 - two_thirds * y) * a6);
      };
      const double y_ref = dtdx * std::max(c - u, 0.0);
      const double y_0 = -(dtdx * u), y_p = -(dtdx * (u + c));
      const double d_ref = avg(dlo[k], dd, d6, y_ref), u_ref = avg(ulo[k], du, u6, y_ref),
                   p_ref = avg(plo[k], dp, p6, y_ref);
      // β+ = l+·(W_ref − f(y+)) if u + c < 0; β0 = l0·(W_ref − f(y0)) if u < 0.
      const double inv_c2 = 1.0 / (c * c), rho_over_c = d / c;
      const double beta_p =
          0.5 * ((p_ref - avg(plo[k], dp, p6, y_p)) * inv_c2 + rho_over_c * (u_ref - avg(ulo[k], du, u6, y_p)));
      const double beta_0 = (d_ref - avg(dlo[k], dd, d6, y_0)) - (p_ref - avg(plo[k], dp, p6, y_0)) * inv_c2;
      const double bp = u + c < 0.0 ? beta_p : 0.0;
      const double b0 = u < 0.0 ? beta_0 : 0.0;
      const double dr = d_ref - (b0 + bp);
      const double pr = p_ref - (c * c) * bp;
      rd[m] = dr > 0.0 ? dr : d;
      ru[m] = u_ref - (c / d) * bp;
      rp[m] = pr > 0.0 ? pr : p;
    }
  }
};

}  // namespace strata::hydro
