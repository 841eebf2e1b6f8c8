// The directional sweep, templated on reconstruction and Riemann solver so the inner loops are
// compiled per combination with no branches on options (DESIGN.md §2, §5).
#pragma once

#include <cmath>

#include "strata/core/box.hpp"
#include "strata/hydro/hydro.hpp"
#include "strata/hydro/riemann/hll.hpp"
#include "strata/hydro/state.hpp"

namespace strata::hydro {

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
  const ReconContext context{gamma, dtdx, config.ppm_flattening};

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
    for (int m = 0; m < plen; ++m) {
      const Index n = n0 + m * stride;
      const double d = rho[n];
      const double inv = 1.0 / d;
      const double vn = mn[n] * inv, v1 = m1[n] * inv, v2 = m2[n] * inv;
      wr[m] = d;
      wv[m] = vn;
      w1[m] = v1;
      w2[m] = v2;
      wp[m] = gm1 * (en[n] - 0.5 * d * (vn * vn + v1 * v1 + v2 * v2));
    }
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

    // First-order flux correction (as Athena++'s FOFC): where this update would leave a cell with
    // a non-positive or non-finite density or pressure, the fluxes through both its faces become
    // HLL fluxes of the cell averages, which keep a 1D update positive at CFL ≤ 1. A replaced flux
    // serves both cells that share it, so the update stays conservative; repeated until all pass.
    // With dual energy the advected ρe (the first extra field) must stay positive too.
    std::vector<unsigned char>& redo = scratch.flags;
    redo.assign(static_cast<std::size_t>(plen + 1), 0);
    const double* rho_e = dual ? u.field(first_extra) : nullptr;
    const double* f_rho_e = dual ? flux.var[kPencilBase] : nullptr;
    for (int pass = 0; pass < 8; ++pass) {
      bool any = false;
      for (int m = ng; m < ng + len; ++m) {
        const Index n = n0 + m * stride;
        const double d = rho[n] - dtdx * (fr[m + 1] - fr[m]);
        const double a = mn[n] - dtdx * (fv[m + 1] - fv[m]);
        const double b = m1[n] - dtdx * (f1[m + 1] - f1[m]);
        const double c = m2[n] - dtdx * (f2[m + 1] - f2[m]);
        const double e = en[n] - dtdx * (fe[m + 1] - fe[m]);
        const double thermal = e - 0.5 * (a * a + b * b + c * c) / d;
        const bool ok = d > 0.0 && (dual ? e > 0.0 && rho_e[n] - dtdx * (f_rho_e[m + 1] - f_rho_e[m]) > 0.0 : thermal > 0.0) &&
                        thermal < HUGE_VAL;
        if (ok) continue;
        // First the HLL fluxes of the cell averages; where even they fail (a local Courant
        // number above 1, e.g. a nearly empty cell next to fast inflow from coarse ghosts) the
        // faces of the cell are closed for this sweep: zero flux keeps its start-of-sweep state,
        // which is positive, and a shared zero flux is still conservative. Counted with the others.
        unsigned char& lo = redo[static_cast<std::size_t>(m)];
        unsigned char& hi = redo[static_cast<std::size_t>(m + 1)];
        if (lo == 0 || hi == 0) {
          if (lo == 0) lo = 2;
          if (hi == 0) hi = 2;
          any = true;
        } else if (lo != 4 || hi != 4) {
          if (lo != 4) lo = 3;
          if (hi != 4) hi = 3;
          any = true;
        }
      }
      if (!any) break;
      for (int m = ng; m <= ng + len; ++m) {
        if (redo[static_cast<std::size_t>(m)] == 3) {
          redo[static_cast<std::size_t>(m)] = 4;
          ++scratch.fallback_faces;
          fr[m] = fv[m] = f1[m] = f2[m] = fe[m] = 0.0;
          for (int q = 0; q < num_extra; ++q) flux.var[kPencilBase + q][m] = 0.0;
          continue;
        }
        if (redo[static_cast<std::size_t>(m)] != 2) continue;
        redo[static_cast<std::size_t>(m)] = 1;
        ++scratch.fallback_faces;
        const Prim l{wr[m - 1], wv[m - 1], w1[m - 1], w2[m - 1], wp[m - 1]};
        const Prim r{wr[m], wv[m], w1[m], w2[m], wp[m]};
        const Flux f = RiemannHLL::flux(l, r, gamma);
        fr[m] = f.mass;
        fv[m] = f.momentum;
        f1[m] = f.momentum_t1;
        f2[m] = f.momentum_t2;
        fe[m] = f.energy;
        for (int q = 0; q < num_extra; ++q)
          flux.var[kPencilBase + q][m] = f.mass * (f.mass >= 0.0 ? w.var[kPencilBase + q][m - 1] : w.var[kPencilBase + q][m]);
      }
    }

    // Face fluxes of interior rows for the flux registers (refluxing at coarse-fine faces).
    if (scratch.capture) {
      const Box& faces = scratch.capture_faces;
      const IntVect at{i, j, k};
      bool interior_row = true;
      for (int d = 0; d < 3; ++d)
        if (d != dir && (at[d] < faces.lo[d] || at[d] > faces.hi[d])) interior_row = false;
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
    for (int m = ng; m < ng + len; ++m) {
      const Index n = n0 + m * stride;
      rho[n] -= dtdx * (fr[m + 1] - fr[m]);
      mn[n] -= dtdx * (fv[m + 1] - fv[m]);
      m1[n] -= dtdx * (f1[m + 1] - f1[m]);
      m2[n] -= dtdx * (f2[m + 1] - f2[m]);
      en[n] -= dtdx * (fe[m + 1] - fe[m]);
    }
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
      const auto face_velocity = [&](int m) { return fr[m] / (fr[m] >= 0.0 ? wr[m - 1] : wr[m]); };
      for (int m = ng; m < ng + len; ++m) {
        const double ul = face_velocity(m);
        const double ur = face_velocity(m + 1);
        ei[n0 + m * stride] *= std::exp(-gm1 * dtdx * (ur - ul));
      }
    }
  });
}

}  // namespace strata::hydro
