// The directional sweep, templated on reconstruction and Riemann solver so the inner loops are
// compiled per combination with no branches on options (DESIGN.md §2, §5).
#pragma once

#include <algorithm>
#include <cmath>

#include "strata/core/box.hpp"
#include "strata/hydro/hydro.hpp"
#include "strata/hydro/riemann/hll.hpp"
#include "strata/hydro/state.hpp"

namespace strata::hydro {

// The first-order flux correction's test of one part of a cell's update (see sweep): the cell's
// state (ρ, v, its pressure p and total energy E) moved by s (F − F_cell) with F the face's flux,
// admissible: ρ > 0 and a positive, finite thermal energy (with dual energy ρ > 0 and E > 0).
// No branch and no division, so that a loop of it vectorises.
template <bool Dual>
inline bool flux_part_admissible(double d0, double vn, double v1, double v2, double p, double e0, double f_mass,
                                 double f_normal, double f_t1, double f_t2, double f_energy, double s) {
  const double mass = d0 * vn;
  const double d = d0 + s * (f_mass - mass);
  const double a = mass + s * (f_normal - (mass * vn + p));
  const double b = d0 * v1 + s * (f_t1 - mass * v1);
  const double q = d0 * v2 + s * (f_t2 - mass * v2);
  const double e = e0 + s * (f_energy - (e0 + p) * vn);
  const double thermal_d = e * d - 0.5 * (a * a + b * b + q * q);  // ρ × the thermal energy
  const bool energy_ok = Dual ? e > 0.0 : thermal_d > 0.0;
  return (d > 0.0) & energy_ok & (thermal_d < HUGE_VAL);
}

// ok[m] for faces m0 … m1: both parts through face m, of cell m − 1 at step −up[m − 1] and of cell
// m at step +down[m].
template <bool Dual>
void flux_first_test(const double* __restrict wr, const double* __restrict wv, const double* __restrict w1,
                     const double* __restrict w2, const double* __restrict wp, const double* __restrict ep,
                     const double* __restrict fr, const double* __restrict fv, const double* __restrict f1,
                     const double* __restrict f2, const double* __restrict fe, int m0, int m1,
                     const double* __restrict up, const double* __restrict down, unsigned char* __restrict ok) {
  for (int m = m0; m <= m1; ++m) {
    const bool below = flux_part_admissible<Dual>(wr[m - 1], wv[m - 1], w1[m - 1], w2[m - 1], wp[m - 1], ep[m - 1], fr[m],
                                                  fv[m], f1[m], f2[m], fe[m], -up[m - 1]);
    const bool above = flux_part_admissible<Dual>(wr[m], wv[m], w1[m], w2[m], wp[m], ep[m], fr[m], fv[m], f1[m], f2[m],
                                                  fe[m], down[m]);
    ok[m] = static_cast<unsigned char>(below & above);
  }
}

// A cell's weight where no weight keeps both of its no-flux half states admissible (a + b ≥ 1,
// a step beyond the CFL limit): shared in proportion to the two bounds.
inline double flux_forced_weight(double a, double b) {
  constexpr double kEdge = 0.05;
  const double sum = a + b;
  const double share = a / (sum > 1e-300 ? sum : 1.0);  // (a cold cell at rest: a = b = 0, feasible)
  return share < kEdge ? kEdge : share > 1.0 - kEdge ? 1.0 - kEdge : share;
}

// The bounds a cell's weight must keep (see sweep) and the widest steps its two parts can take,
// for cells c0 … c1: a[c] ≤ w_c ≤ 1 − b[c] with a = λ(βc_s − v)⁺/(1 − δ), b = λ(v + βc_s)⁺/(1 − δ),
// β = √((γ − 1)/2γ), so βc_s = √((γ − 1)p/2ρ); up[c] and down[c] are λ over the least w_c and
// 1 − w_c that the weight can take. Branch-free, so that the loop vectorises.
inline void flux_weight_bounds(const double* __restrict wr, const double* __restrict wv, const double* __restrict wp,
                               int c0, int c1, double dtdx, double gamma, double least, double* __restrict a,
                               double* __restrict b, double* __restrict up, double* __restrict down) {
  constexpr double kMargin = 0.99;  // 1 − δ
  const double half_gm1 = 0.5 * (gamma - 1.0);
  for (int c = c0; c <= c1; ++c) {
    const double q = std::sqrt(half_gm1 * std::fabs(wp[c]) / wr[c]);
    const double lo = dtdx * (q - wv[c] > 0.0 ? q - wv[c] : 0.0) / kMargin;
    const double hi = dtdx * (wv[c] + q > 0.0 ? wv[c] + q : 0.0) / kMargin;
    const double al = lo < HUGE_VAL ? lo : 0.0;  // a bad state (NaN) bounds nothing
    const double bh = hi < HUGE_VAL ? hi : 0.0;
    a[c] = al;
    b[c] = bh;
    const bool feasible = al + bh < 1.0;
    const double forced = flux_forced_weight(al, bh);
    const double w_least = feasible ? (1.0 - bh < least ? 1.0 - bh : least) : forced;
    const double v_least = feasible ? (1.0 - al < least ? 1.0 - al : least) : 1.0 - forced;
    up[c] = dtdx / w_least;
    down[c] = dtdx / v_least;
  }
}

// Conserved -> primitive along one pencil of plen cells from n0 (ghosts included), and E. The
// pencil buffers never alias the fields (restrict); with Unit (an x pencil) the loop is a vector loop.
template <bool Unit>
inline void pencil_primitives(const double* __restrict rho, const double* __restrict mn, const double* __restrict m1,
                              const double* __restrict m2, const double* __restrict en, Index n0, Index stride, int plen,
                              double gm1, double* __restrict wr, double* __restrict wv, double* __restrict w1,
                              double* __restrict w2, double* __restrict wp, double* __restrict ep) {
  for (int m = 0; m < plen; ++m) {
    const Index n = n0 + m * (Unit ? 1 : stride);
    const double d = rho[n];
    const double inv = 1.0 / d;
    const double vn = mn[n] * inv, v1 = m1[n] * inv, v2 = m2[n] * inv;
    wr[m] = d;
    wv[m] = vn;
    w1[m] = v1;
    w2[m] = v2;
    wp[m] = gm1 * (en[n] - 0.5 * d * (vn * vn + v1 * v1 + v2 * v2));
    ep[m] = en[n];
  }
}

// Conservative update U_i -= Δt/Δx (F_{i+1/2} − F_{i−1/2}) of cells m0 … m1−1 of one pencil.
template <bool Unit>
inline void pencil_update(double* __restrict rho, double* __restrict mn, double* __restrict m1, double* __restrict m2,
                          double* __restrict en, Index n0, Index stride, int m0, int m1_end, double dtdx,
                          const double* __restrict fr, const double* __restrict fv, const double* __restrict f1,
                          const double* __restrict f2, const double* __restrict fe) {
  for (int m = m0; m < m1_end; ++m) {
    const Index n = n0 + m * (Unit ? 1 : stride);
    rho[n] -= dtdx * (fr[m + 1] - fr[m]);
    mn[n] -= dtdx * (fv[m + 1] - fv[m]);
    m1[n] -= dtdx * (f1[m + 1] - f1[m]);
    m2[n] -= dtdx * (f2[m + 1] - f2[m]);
    en[n] -= dtdx * (fe[m + 1] - fe[m]);
  }
}

template <class Recon, class Solver>
void sweep(FieldSet& u, const Box& region, int dir, double dtdx, const HydroConfig& config, SweepScratch& scratch) {
  const ArrayLayout& layout = u.layout();
  const double gamma = config.gamma;
  constexpr int ng = Recon::ghosts;
  const int len = static_cast<int>(region.length(dir));
  const int plen = len + 2 * ng;
  // Advected extras: ρe (with dual energy) and the passive scalars, as specific quantities.
  const int first_extra = kNumBaseFields;
  const bool dual = config.fields.dual_energy;
  const double eta = config.dual_energy_eta;
  const int num_extra = u.num_fields() - first_extra;
  const int nv = kPencilBase + num_extra;
  scratch.cells.resize(nv, plen + 1);
  scratch.left.resize(nv, plen + 1);
  scratch.right.resize(nv, plen + 1);
  scratch.flux.resize(nv, plen + 1);
  PencilView& w = scratch.cells.view();
  PencilView& left = scratch.left.view();
  PencilView& right = scratch.right.view();
  PencilView& flux = scratch.flux.view();
  const ReconContext context{gamma, dtdx, config.ppm_flattening, config.ppm_flattening_omega2, config.ppm_steepening};

  const int t1 = (dir + 1) % 3, t2 = (dir + 2) % 3;
  double* rho = u.field(kDensity);
  double* mn = u.field(momentum(dir));
  double* m1 = u.field(momentum(t1));
  double* m2 = u.field(momentum(t2));
  double* en = u.field(kEnergy);
  const Index stride = layout.stride[dir];
  const double gm1 = gamma - 1.0;

  Box lines = region;
  lines.hi[dir] = lines.lo[dir];
  for_each_cell(lines, [&](Index i, Index j, Index k) {
    const Index n0 = layout.index(i, j, k) - ng * stride;
    // Conserved -> primitive along the pencil, ghosts included.
    double* wr = w.var[kRho];
    double* wv = w.var[kVn];
    double* w1 = w.var[kVt1];
    double* w2 = w.var[kVt2];
    double* wp = w.var[kP];
    scratch.pencil_energy.resize(static_cast<std::size_t>(plen));
    double* ep = scratch.pencil_energy.data();
    if (stride == 1)
      pencil_primitives<true>(rho, mn, m1, m2, en, n0, stride, plen, gm1, wr, wv, w1, w2, wp, ep);
    else
      pencil_primitives<false>(rho, mn, m1, m2, en, n0, stride, plen, gm1, wr, wv, w1, w2, wp, ep);
    if (dual) {
      // Where E − ρv²/2 is a small fraction of E, the pressure comes from ρe (Bryan et al. 1995).
      const double* ei = u.field(kNumBaseFields);
      for (int m = 0; m < plen; ++m) {
        const Index n = n0 + m * stride;
        const double from_internal = gm1 * ei[n];
        wp[m] = wp[m] > gm1 * eta * en[n] ? wp[m] : from_internal;
      }
    }
    for (int q = 0; q < num_extra; ++q) {
      const double* a = u.field(first_extra + q);
      double* b = w.var[kPencilBase + q];
      for (int m = 0; m < plen; ++m) {
        const Index n = n0 + m * stride;
        b[m] = a[n] / rho[n];
      }
    }

    Recon::reconstruct(w, ng, ng + len, context, left, right);

    // Interface fluxes; advected quantities take the upwind side of the mass flux.
    double* fr = flux.var[kRho];
    double* fv = flux.var[kVn];
    double* f1 = flux.var[kVt1];
    double* f2 = flux.var[kVt2];
    double* fe = flux.var[kP];
    // The pencil arrays never alias; telling GCC lets it vectorise the solver across interfaces.
#pragma GCC ivdep
    for (int m = ng; m <= ng + len; ++m) {
      const Prim l{left.var[kRho][m], left.var[kVn][m], left.var[kVt1][m], left.var[kVt2][m], left.var[kP][m]};
      const Prim r{right.var[kRho][m], right.var[kVn][m], right.var[kVt1][m], right.var[kVt2][m], right.var[kP][m]};
      const Flux f = Solver::flux(l, r, gamma);
      fr[m] = f.mass;
      fv[m] = f.momentum;
      f1[m] = f.momentum_t1;
      f2[m] = f.momentum_t2;
      fe[m] = f.energy;
    }
    for (int q = 0; q < num_extra; ++q) {
      const double* l = left.var[kPencilBase + q];
      const double* r = right.var[kPencilBase + q];
      double* f = flux.var[kPencilBase + q];
      for (int m = ng; m <= ng + len; ++m) f[m] = fr[m] * (fr[m] >= 0.0 ? l[m] : r[m]);
    }

    // First-order flux correction, decided per face from the cells around it. With F_i the
    // physical flux of cell i's own average, the update of cell i splits as
    //   U_i − λ(F_{i+1/2} − F_{i−1/2}) = w_i A_i^+ + (1 − w_i) A_i^−,
    //   A_i^+ = U_i − (λ/w_i)(F_{i+1/2} − F_i),   A_i^− = U_i + (λ/(1 − w_i))(F_{i−1/2} − F_i)
    // (after Hu, Adams & Shu 2013; F_i cancels, and measuring each face's flux against it keeps
    // the half states of a uniform flow equal to the cell's whatever its speed). The admissible
    // states (ρ > 0 and a positive, finite thermal energy; with dual energy ρ > 0 and E > 0, the
    // pressure then coming from ρe where E's thermal part is small) form a convex cone, so the
    // update of a cell is admissible when both of its half states are.
    // The weight w_i gives most of the cell's update to the face with the larger jump (relative
    // jumps of ρ, p and v_n between the two cells), from 0.2 to 0.8, ½ where neither face has
    // one, so that a cell emptying through one face (a rarefaction into near vacuum) is judged by
    // that face alone, as its whole update would be. It is then held within a_i ≤ w_i ≤ 1 − b_i,
    // a_i = λ(βc_i − v_i)⁺/(1 − δ), b_i = λ(v_i + βc_i)⁺/(1 − δ), β = √((γ − 1)/2γ), δ = 0.01:
    // the half state with no flux through its face, U_i ± (λ/w)F_i, is admissible exactly when
    // 1 ∓ (λ/w)(βc_i ∓ v_i) > 0 (its thermal energy is ρe (1 + sv)² − s²p²/2 for U + sF), so
    // within the bounds each cell's half states can always be made admissible from the face's
    // side, whatever the other face does. The bounds leave room whenever λ(|v| + c) < 1 (γ < 2).
    // Without them a cell moving at λ|v| = 0.7 could be given half its update for the face it
    // moves away from, whose half state then empties unless that face brings in enough: no
    // flux through the face could do (the random Riemann problems of the stress suite that
    // failed, docs/accuracy.md).
    // Face m, between cells m−1 and m, keeps its high-order flux when A_{m−1}^+ and A_m^− are
    // admissible; otherwise it takes the HLL flux of the two cell averages; where even that
    // fails, the mixing flux F* = (s⁻F_{m−1} + s⁺F_m + U_{m−1} − U_m)/(s⁻ + s⁺), s⁻ = λ/w_{m−1},
    // s⁺ = λ/(1 − w_m), which makes both half states the same multiple of the one state
    // Z = (U_{m−1}/s⁻ + F_{m−1}) + (U_m/s⁺ − F_m), the two half cells around the face after their
    // cells' own fluxes. (A flux F that makes both admissible exists exactly when Z is: the half
    // states are s⁻(X − F) and s⁺(F − Y) with Z = X − Y, and the cone holds sums; Z is the sum of
    // the two no-flux half states, admissible within the bounds above.) The face is closed for
    // the sweep (zero flux) only where even that fails, which the bounds leave to a step beyond
    // the CFL limit. The decision reads only the face's flux and cells m−2 … m+1, which both
    // patches that share a face hold (the first ghost cells are the neighbour's edge cells), so
    // both take the same flux: the update is conservative across patches, whatever the tiling or
    // the rank count. One pass, no cascade. Replaced faces of interior rows are counted once each
    // (by the cell above them). The advected ρe, which is not conserved (its p dV source is no
    // flux), does not decide fluxes: where its update alone would leave it non-positive, the cell
    // keeps its specific internal energy instead (below).
    // Most faces pass a cheaper test first: each part at the largest step its cell's weight can
    // take (λ/0.2 unless the bounds allow less). The admissible set is convex and holds the
    // cell's own state, so a part admissible at that step is admissible at every smaller one,
    // whatever the weight; only a face that fails it has the weights of its two cells computed.
    static_assert(ng >= 2, "the flux correction's weights read two cells beyond the interior");
    constexpr double kLeast = 0.2;  // the jump weights run from kLeast to 1 − kLeast
    scratch.weight_bounds.resize(static_cast<std::size_t>(4 * (plen + 1)));
    double* drain_a = scratch.weight_bounds.data();
    double* drain_b = drain_a + (plen + 1);
    double* step_up = drain_b + (plen + 1);
    double* step_down = step_up + (plen + 1);
    flux_weight_bounds(wr, wv, wp, ng - 1, ng + len, dtdx, gamma, kLeast, drain_a, drain_b, step_up, step_down);
    const auto jump = [&](int m) {  // between cells m − 1 and m
      const double dr = std::fabs(wr[m] - wr[m - 1]) / (std::fabs(wr[m]) + std::fabs(wr[m - 1]));
      const double dp = std::fabs(wp[m] - wp[m - 1]) / (std::fabs(wp[m]) + std::fabs(wp[m - 1]));
      const double cs = std::sqrt(gamma * std::fabs(wp[m]) / wr[m]) + std::sqrt(gamma * std::fabs(wp[m - 1]) / wr[m - 1]);
      const double dv = std::fabs(wv[m] - wv[m - 1]) / (std::fabs(wv[m]) + std::fabs(wv[m - 1]) + cs);
      const double j = dr + dp + dv;
      return j < HUGE_VAL ? j : 0.0;  // a bad state (0/0) weighs nothing; its face is judged as it is
    };
    const auto weight = [&](int c) {  // w_c: the share of cell c's update given to its upper face
      const double below = jump(c), above = jump(c + 1), sum = below + above;
      const double by_jumps = sum > 0.0 ? kLeast + (1.0 - 2.0 * kLeast) * above / sum : 0.5;
      const double a = drain_a[c], b = drain_b[c];
      if (a + b < 1.0) return std::min(std::max(by_jumps, a), 1.0 - b);
      return flux_forced_weight(a, b);
    };
    // The part of the cell at pencil index c through face m at the signed step s (s < 0: its
    // upper face, m = c + 1; s > 0: its lower face, m = c): the cell's state from the pencil (ρ,
    // ρv from the primitives, E itself), the same on both patches of a face.
    const auto part_ok = [&](int c, int m, double s) {
      return dual ? flux_part_admissible<true>(wr[c], wv[c], w1[c], w2[c], wp[c], ep[c], fr[m], fv[m], f1[m], f2[m], fe[m], s)
                  : flux_part_admissible<false>(wr[c], wv[c], w1[c], w2[c], wp[c], ep[c], fr[m], fv[m], f1[m], f2[m], fe[m], s);
    };
    std::vector<unsigned char>& first = scratch.face_ok;
    first.resize(static_cast<std::size_t>(plen + 1));
    unsigned char* ok = first.data();
    if (dual)
      flux_first_test<true>(wr, wv, w1, w2, wp, ep, fr, fv, f1, f2, fe, ng, ng + len, step_up, step_down, ok);
    else
      flux_first_test<false>(wr, wv, w1, w2, wp, ep, fr, fv, f1, f2, fe, ng, ng + len, step_up, step_down, ok);
    bool interior_row = true;
    {
      const IntVect at{i, j, k};
      for (int d = 0; d < 3; ++d)
        if (d != dir && (at[d] < u.interior().lo[d] || at[d] > u.interior().hi[d])) interior_row = false;
    }
    const auto set_flux = [&](int m, const double* f) {
      fr[m] = f[0];
      fv[m] = f[1];
      f1[m] = f[2];
      f2[m] = f[3];
      fe[m] = f[4];
      for (int q = 0; q < num_extra; ++q)
        flux.var[kPencilBase + q][m] = f[0] * (f[0] >= 0.0 ? w.var[kPencilBase + q][m - 1] : w.var[kPencilBase + q][m]);
    };
    for (int m = ng; m <= ng + len; ++m) {
      if (ok[m]) continue;
      const double w_below = weight(m - 1), w_above = weight(m);
      const double s_below = dtdx / w_below, s_above = dtdx / (1.0 - w_above);
      const auto parts_ok = [&] { return part_ok(m - 1, m, -s_below) && part_ok(m, m, s_above); };
      if (parts_ok()) continue;
      if (interior_row && m < ng + len) ++scratch.fallback_faces;
      {
        const Prim l{wr[m - 1], wv[m - 1], w1[m - 1], w2[m - 1], wp[m - 1]};
        const Prim r{wr[m], wv[m], w1[m], w2[m], wp[m]};
        const Flux f = RiemannHLL::flux(l, r, gamma);
        const double hll[5] = {f.mass, f.momentum, f.momentum_t1, f.momentum_t2, f.energy};
        set_flux(m, hll);
      }
      if (parts_ok()) continue;
      {
        // The mixing flux: both parts become the same multiple of one state, the two half cells
        // around the face after their cells' own fluxes F_{m−1}, F_m (admissible whenever any
        // flux can make both parts so; see above).
        double mix[5];
        const double ul[5] = {wr[m - 1], wr[m - 1] * wv[m - 1], wr[m - 1] * w1[m - 1], wr[m - 1] * w2[m - 1], ep[m - 1]};
        const double ur[5] = {wr[m], wr[m] * wv[m], wr[m] * w1[m], wr[m] * w2[m], ep[m]};
        const double fl[5] = {ul[1], ul[1] * wv[m - 1] + wp[m - 1], ul[1] * w1[m - 1], ul[1] * w2[m - 1],
                              (ep[m - 1] + wp[m - 1]) * wv[m - 1]};
        const double fq[5] = {ur[1], ur[1] * wv[m] + wp[m], ur[1] * w1[m], ur[1] * w2[m], (ep[m] + wp[m]) * wv[m]};
        for (int q = 0; q < 5; ++q) mix[q] = (s_below * fl[q] + s_above * fq[q] + ul[q] - ur[q]) / (s_below + s_above);
        set_flux(m, mix);
      }
      if (parts_ok()) continue;
      const double closed[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
      set_flux(m, closed);
    }

    // Face fluxes of interior rows for the flux registers (refluxing at coarse-fine faces).
    if (scratch.capture) {
      const Box& faces = scratch.capture_faces;
      const IntVect at{i, j, k};
      if (interior_row) {
        const Index fx = faces.length(0), fy = faces.length(1), count = faces.cells();
        IntVect c = at;
        c[dir] = faces.lo[dir];
        const Index base = (c[0] - faces.lo[0]) + fx * ((c[1] - faces.lo[1]) + fy * (c[2] - faces.lo[2]));
        const Index step = dir == 0 ? 1 : dir == 1 ? fx : fx * fy;
        double* out = scratch.capture->data();
        const double* by_field[kMaxPencilVars];
        by_field[kDensity] = fr;
        by_field[momentum(dir)] = fv;
        by_field[momentum(t1)] = f1;
        by_field[momentum(t2)] = f2;
        by_field[kEnergy] = fe;
        for (int q = 0; q < num_extra; ++q) by_field[first_extra + q] = flux.var[kPencilBase + q];
        for (int f = 0; f < u.num_fields(); ++f)
          for (int m = ng; m <= ng + len; ++m) out[f * count + base + (m - ng) * step] = by_field[f][m];
      }
    }

    // Conservative update U_i -= Δt/Δx (F_{i+1/2} − F_{i−1/2}).
    if (stride == 1)
      pencil_update<true>(rho, mn, m1, m2, en, n0, stride, ng, ng + len, dtdx, fr, fv, f1, f2, fe);
    else
      pencil_update<false>(rho, mn, m1, m2, en, n0, stride, ng, ng + len, dtdx, fr, fv, f1, f2, fe);
    for (int q = 0; q < num_extra; ++q) {
      double* a = u.field(first_extra + q);
      const double* f = flux.var[kPencilBase + q];
      for (int m = ng; m < ng + len; ++m) a[n0 + m * stride] -= dtdx * (f[m + 1] - f[m]);
    }
    if (dual) {
      // ∂(ρe)/∂t + ∇·(ρe v) = −p ∇·v with p = (γ−1)ρe, the pressure of ρe itself: over the sweep,
      // after the advection, ρe ← ρe exp(−(γ−1) Δt ∇·v) with ∇·v from the interface velocities
      // F_mass / ρ of the upwind cell's average (continuous through F_mass = 0, where colliding
      // flows meet, and bounded, unlike a mass flux over a reconstructed density that may be near
      // zero). Exact for a uniform divergence and positive whatever the expansion (a linear update
      // with the E-based pressure of a cell where E is trusted can drive ρe negative in the cold,
      // diverging flows of cosmology).
      double* ei = u.field(kNumBaseFields);
      const double* e_old = w.var[kPencilBase];  // ρe/ρ at the start of the sweep
      const auto face_velocity = [&](int m) { return fr[m] / (fr[m] >= 0.0 ? wr[m - 1] : wr[m]); };
      for (int m = ng; m < ng + len; ++m) {
        const Index n = n0 + m * stride;
        // Where the advection alone left ρe non-positive (cold gas beside much hotter gas), the
        // cell keeps its specific internal energy: ρe = ρ_new e_old (counted; ρe is no conserved
        // quantity, and the decision reads only this cell's faces, the same in every tiling).
        if (!(ei[n] > 0.0)) {
          ei[n] = rho[n] * e_old[m];
          if (interior_row) ++scratch.internal_energy_fixes;
        }
        const double ul = face_velocity(m);
        const double ur = face_velocity(m + 1);
        ei[n] *= std::exp(-gm1 * dtdx * (ur - ul));
      }
    }
  });
}

}  // namespace strata::hydro
