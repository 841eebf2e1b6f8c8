// Hydro operator on a patch: run-time choice of sweep (once), split update, CFL rate, checks.
#include "strata/hydro/hydro.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "hydro/sweep_impl.hpp"
#include "strata/hydro/reconstruct/limiters.hpp"
#include "strata/hydro/reconstruct/pcm.hpp"
#include "strata/hydro/reconstruct/plm.hpp"
#include "strata/hydro/reconstruct/ppm.hpp"
#include "strata/hydro/riemann/exact.hpp"
#include "strata/hydro/riemann/hll.hpp"
#include "strata/hydro/riemann/hllc.hpp"
#include "strata/hydro/riemann/two_shock.hpp"

namespace strata::hydro {

Reconstruction reconstruction_from_string(const std::string& s) {
  if (s == "pcm") return Reconstruction::PCM;
  if (s == "plm") return Reconstruction::PLM;
  if (s == "ppm") return Reconstruction::PPM;
  throw std::invalid_argument("unknown reconstruction \"" + s + "\"");
}
Limiter limiter_from_string(const std::string& s) {
  if (s == LimiterMinmod::name) return Limiter::Minmod;
  if (s == LimiterVanLeer::name) return Limiter::VanLeer;
  if (s == LimiterMC::name) return Limiter::MC;
  throw std::invalid_argument("unknown slope limiter \"" + s + "\"");
}
RiemannSolver riemann_from_string(const std::string& s) {
  if (s == "hll") return RiemannSolver::HLL;
  if (s == "hllc") return RiemannSolver::HLLC;
  if (s == "exact") return RiemannSolver::Exact;
  if (s == "two_shock") return RiemannSolver::TwoShock;
  throw std::invalid_argument("unknown Riemann solver \"" + s + "\"");
}
const char* to_string(Reconstruction r) {
  switch (r) {
    case Reconstruction::PCM: return ReconPCM::name;
    case Reconstruction::PLM: return "plm";
    case Reconstruction::PPM: return ReconPPM::name;
  }
  return "?";
}
const char* to_string(Limiter l) {
  switch (l) {
    case Limiter::Minmod: return LimiterMinmod::name;
    case Limiter::VanLeer: return LimiterVanLeer::name;
    case Limiter::MC: return LimiterMC::name;
  }
  return "?";
}
const char* to_string(RiemannSolver r) {
  switch (r) {
    case RiemannSolver::HLL: return RiemannHLL::name;
    case RiemannSolver::HLLC: return RiemannHLLC::name;
    case RiemannSolver::Exact: return "exact";  // RiemannExact declares no name
    case RiemannSolver::TwoShock: return RiemannTwoShock::name;
  }
  return "?";
}
int stencil_ghosts(Reconstruction r) {
  switch (r) {
    case Reconstruction::PCM: return ReconPCM::ghosts;
    case Reconstruction::PLM: return ReconPLM<LimiterMC, true>::ghosts;
    case Reconstruction::PPM: return ReconPPM::ghosts;
  }
  return 0;
}

namespace {
template <class Recon>
SweepFunction pick_solver(RiemannSolver s) {
  switch (s) {
    case RiemannSolver::HLL: return &sweep<Recon, RiemannHLL>;
    case RiemannSolver::HLLC: return &sweep<Recon, RiemannHLLC>;
    case RiemannSolver::Exact: return &sweep<Recon, RiemannExact>;
    case RiemannSolver::TwoShock: return &sweep<Recon, RiemannTwoShock>;
  }
  throw std::logic_error("no sweep for this Riemann solver");
}
template <class Limiter>
SweepFunction pick_plm_variant(const HydroConfig& c) {
  return c.characteristic ? pick_solver<ReconPLM<Limiter, true>>(c.riemann)
                          : pick_solver<ReconPLM<Limiter, false>>(c.riemann);
}
SweepFunction pick_plm(const HydroConfig& c) {
  switch (c.limiter) {
    case Limiter::Minmod: return pick_plm_variant<LimiterMinmod>(c);
    case Limiter::VanLeer: return pick_plm_variant<LimiterVanLeer>(c);
    case Limiter::MC: return pick_plm_variant<LimiterMC>(c);
  }
  throw std::logic_error("no sweep for this slope limiter");
}
SweepFunction pick_sweep(const HydroConfig& c) {
  switch (c.reconstruction) {
    case Reconstruction::PCM: return pick_solver<ReconPCM>(c.riemann);
    case Reconstruction::PLM: return pick_plm(c);
    case Reconstruction::PPM: return pick_solver<ReconPPM>(c.riemann);
  }
  throw std::logic_error("no sweep for this reconstruction");
}
}  // namespace

HydroSolver::HydroSolver(const HydroConfig& config) : config_(config), sweep_(pick_sweep(config)) {}

void HydroSolver::advance(FieldSet& u, const std::array<int, 3>& order, int ndirs, double dt,
                          const std::array<double, 3>& dx, SweepScratch& scratch, const FluxSink& on_fluxes) const {
  begin_step(u, order, ndirs, scratch);
  for (int s = 0; s < ndirs; ++s) sweep(u, order, s, dt, dx, scratch, on_fluxes);
  end_step(u, scratch);
}

void HydroSolver::begin_step(FieldSet& u, const std::array<int, 3>& order, int ndirs, SweepScratch& scratch) const {
  scratch.eta2_step = config_.fields.dual_energy && config_.dual_energy_eta2 > 0.0;
  if (!scratch.eta2_step) return;
  // The largest E over each interior cell and its face neighbours along the swept directions,
  // before the step (the ghosts are filled, so this is the same whatever the tiling).
  const ArrayLayout& L = u.layout();
  const double* en = u.field(kEnergy);
  scratch.neighbour_energy.assign(static_cast<std::size_t>(u.field_size()), 0.0);
  double* m = scratch.neighbour_energy.data();
  const Box& b = u.interior();
  for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
    for (Index j = b.lo[1]; j <= b.hi[1]; ++j) {
      const Index n0 = L.index(b.lo[0], j, k);
      for (Index n = n0; n < n0 + b.length(0); ++n) m[n] = en[n];
      for (int s = 0; s < ndirs; ++s) {
        const Index st = L.stride[order[static_cast<std::size_t>(s)]];
        for (Index n = n0; n < n0 + b.length(0); ++n) m[n] = std::max(m[n], std::max(en[n - st], en[n + st]));
      }
    }
}

void HydroSolver::sweep(FieldSet& u, const std::array<int, 3>& order, int s, double dt, const std::array<double, 3>& dx,
                        SweepScratch& scratch, const FluxSink& on_fluxes) const {
  // Sweep s updates cells interior along the directions already swept and along its own, and
  // the ghost zones along the directions still to come, which those later sweeps read.
  Box region = u.grown();
  for (int t = 0; t <= s; ++t) {
    const int e = order[static_cast<std::size_t>(t)];
    region.lo[e] = u.interior().lo[e];
    region.hi[e] = u.interior().hi[e];
  }
  const int d = order[static_cast<std::size_t>(s)];
  if (on_fluxes) {
    scratch.capture = &scratch.captured;
    scratch.capture_faces = u.interior();
    scratch.capture_faces.hi[d] += 1;
    scratch.captured.assign(static_cast<std::size_t>(scratch.capture_faces.cells() * u.num_fields()), 0.0);
  }
  sweep_(u, region, d, dt / dx[static_cast<std::size_t>(d)], config_, scratch);
  scratch.capture = nullptr;
  if (on_fluxes) on_fluxes(d, scratch.capture_faces, scratch.captured);
}

void HydroSolver::end_step(FieldSet& u, SweepScratch& scratch) const {
  synchronise_internal_energy(u, config_, scratch.eta2_step ? scratch.neighbour_energy.data() : nullptr);
}

namespace {
// The signal rate of each cell of one row, n0 ≤ n < n1, into r[n − n0]: branch-free, so that the
// loop vectorises (the sqrt and the division are most of the cost). A bad cell (density or
// pressure not positive, or anything not finite) gets +inf.
template <bool Dual>
void row_signal_rates(const double* rho, const double* mx, const double* my, const double* mz, const double* en,
                      const double* ei, Index n0, Index n1, double gamma, double eta, double ix, double iy, double iz,
                      double* r) {
  const double gm1 = gamma - 1.0;
  for (Index n = n0; n < n1; ++n) {
    const double d = rho[n], inv = 1.0 / d;
    const double vx = mx[n] * inv, vy = my[n] * inv, vz = mz[n] * inv;
    double p = gm1 * (en[n] - 0.5 * d * (vx * vx + vy * vy + vz * vz));
    if constexpr (Dual) p = p > gm1 * eta * en[n] ? p : gm1 * ei[n];
    const double c = std::sqrt(gamma * std::fabs(p) * inv);
    const double rx = (std::fabs(vx) + c) * ix, ry = (std::fabs(vy) + c) * iy, rz = (std::fabs(vz) + c) * iz;
    const double rxy = rx > ry ? rx : ry;
    const double rate = rxy > rz ? rxy : rz;
    const bool good = d > 0.0 && p > 0.0 && rate <= 1e300;  // false for NaN too
    r[n - n0] = good ? rate : HUGE_VAL;
  }
}
}  // namespace

double HydroSolver::signal_rate(const FieldSet& u, const std::array<bool, 3>& active,
                                const std::array<double, 3>& dx) const {
  // One pass over the interior, row by row with the contiguous index innermost: the rates of a row
  // (vectorised), then their maximum. A cell with a non-positive or non-finite density or pressure
  // makes the result infinite, so the time step doubles as the state check and the costly search
  // for the bad cell only runs when there is one.
  const bool dual = config_.fields.dual_energy;
  const ArrayLayout& L = u.layout();
  const double* rho = u.field(kDensity);
  const double* mx = u.field(kMomentumX);
  const double* my = u.field(kMomentumY);
  const double* mz = u.field(kMomentumZ);
  const double* en = u.field(kEnergy);
  const double* ei = dual ? u.field(config_.fields.internal_energy()) : en;
  const double ix = active[0] ? 1.0 / dx[0] : 0.0, iy = active[1] ? 1.0 / dx[1] : 0.0,
               iz = active[2] ? 1.0 / dx[2] : 0.0;
  double rate = 0.0;
  const Box& b = u.interior();
  constexpr Index kChunk = 256;
  double r[kChunk];
  for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
    for (Index j = b.lo[1]; j <= b.hi[1]; ++j) {
      const Index row0 = L.index(b.lo[0], j, k), row1 = row0 + b.length(0);
      for (Index n0 = row0; n0 < row1; n0 += kChunk) {
        const Index n1 = std::min(row1, n0 + kChunk);
        if (dual)
          row_signal_rates<true>(rho, mx, my, mz, en, ei, n0, n1, config_.gamma, config_.dual_energy_eta, ix, iy, iz, r);
        else
          row_signal_rates<false>(rho, mx, my, mz, en, ei, n0, n1, config_.gamma, 0.0, ix, iy, iz, r);
        for (Index q = 0; q < n1 - n0; ++q) rate = r[q] > rate ? r[q] : rate;
      }
    }
  return rate;  // +inf when a cell was bad
}

double admissible_fraction(const double* state, const double* change, const HydroConfig& config, double keep) {
  const int ie = config.fields.internal_energy();
  const auto pressure = [&](double a) {
    const auto at = [&](int f) { return state[f] + a * change[f]; };
    const double d = at(kDensity);
    return (config.gamma - 1.0) * d *
           specific_internal_energy(d, at(kMomentumX), at(kMomentumY), at(kMomentumZ), at(kEnergy), ie >= 0 ? at(ie) : 0.0,
                                    config.fields.dual_energy, config.dual_energy_eta);
  };
  if (state[kDensity] + change[kDensity] > 0.0 && pressure(1.0) > 0.0) return 1.0;
  const double d0 = state[kDensity], p0 = pressure(0.0);
  // {ρ ≥ κρ0, ρe(u) ≥ κ ρ0 e0} is convex in u (ρe = E − m²/2ρ is concave), so along the segment the
  // admissible α form one interval from 0: bisect its end (to 2^-50).
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (state[kDensity] + mid * change[kDensity] >= keep * d0 && pressure(mid) >= keep * p0) lo = mid;
    else hi = mid;
  }
  return lo;
}

double pressure_of(const FieldSet& u, const HydroConfig& config, Index n) {
  const double d = u.field(kDensity)[n];
  const int ie = config.fields.internal_energy();
  const double e = specific_internal_energy(d, u.field(kMomentumX)[n], u.field(kMomentumY)[n], u.field(kMomentumZ)[n],
                                            u.field(kEnergy)[n], ie >= 0 ? u.field(ie)[n] : 0.0,
                                            config.fields.dual_energy, config.dual_energy_eta);
  return (config.gamma - 1.0) * d * e;
}

void synchronise_internal_energy(FieldSet& u, const HydroConfig& config, const double* neighbour_energy) {
  if (!config.fields.dual_energy) return;
  const double eta = config.dual_energy_eta, eta2 = config.dual_energy_eta2;
  double* rho = u.field(kDensity);
  double* mx = u.field(kMomentumX);
  double* my = u.field(kMomentumY);
  double* mz = u.field(kMomentumZ);
  double* en = u.field(kEnergy);
  double* ei = u.field(config.fields.internal_energy());
  const ArrayLayout& L = u.layout();
  const Box& b = u.interior();
  for (Index k = b.lo[2]; k <= b.hi[2]; ++k)
    for (Index j = b.lo[1]; j <= b.hi[1]; ++j) {
      const Index n0 = L.index(b.lo[0], j, k);
      for (Index n = n0; n < n0 + b.length(0); ++n) {
        const double kinetic = 0.5 * (mx[n] * mx[n] + my[n] * my[n] + mz[n] * mz[n]) / rho[n];
        const double thermal = en[n] - kinetic;
        const bool trusted =
            thermal > eta * en[n] && (!neighbour_energy || thermal >= eta2 * neighbour_energy[n] || !(ei[n] > 0.0));
        ei[n] = trusted ? thermal : ei[n];
      }
    }
}

void apply_expansion(FieldSet& u, const HydroConfig& config, double dt, double hubble) {
  const double momentum_factor = std::exp(-hubble * dt);
  const double kinetic_factor = momentum_factor * momentum_factor;
  const double thermal_factor = std::exp(-3.0 * (config.gamma - 1.0) * hubble * dt);
  const int ie = config.fields.internal_energy();
  const double gm1 = config.gamma - 1.0;
  for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
    const Index n = u.layout().index(i, j, k);
    const double d = u.field(kDensity)[n];
    // The thermal energy as the dual-energy rule sees it, so a cold hypersonic cell keeps its ρe.
    const double thermal = pressure_of(u, config, n) / gm1;
    double kinetic = 0.0;
    for (int c = 0; c < 3; ++c) {
      double& m = u.field(momentum(c))[n];
      kinetic += 0.5 * m * m / d;
      m *= momentum_factor;
    }
    u.field(kEnergy)[n] = kinetic * kinetic_factor + thermal * thermal_factor;
    if (ie >= 0) u.field(ie)[n] *= thermal_factor;
  });
}

long long apply_floors(FieldSet& u, const HydroConfig& config) {
  const double dfloor = config.density_floor, pfloor = config.pressure_floor;
  if (dfloor <= 0.0 && pfloor <= 0.0) return 0;
  long long raised = 0;
  const double gm1 = config.gamma - 1.0;
  const int ie = config.fields.internal_energy();
  for_each_cell(u.interior(), [&](Index i, Index j, Index k) {
    const Index n = u.layout().index(i, j, k);
    double& d = u.field(kDensity)[n];
    bool hit = false;
    if (d < dfloor) {
      // Keep the velocity: scale the momenta with the density.
      const double scale = dfloor / d;
      for (int c = 0; c < 3; ++c) u.field(momentum(c))[n] *= d > 0 ? scale : 0.0;
      d = dfloor;
      hit = true;
    }
    const double p = pressure_of(u, config, n);
    if (p < pfloor) {
      u.field(kEnergy)[n] += (pfloor - p) / gm1;
      if (ie >= 0) u.field(ie)[n] = std::max(u.field(ie)[n], pfloor / gm1);
      hit = true;
    }
    raised += hit ? 1 : 0;
  });
  return raised;
}

BadCell find_bad_cell(const FieldSet& u, const HydroConfig& config) {
  BadCell bad;
  const ArrayLayout& L = u.layout();
  const Box& b = u.interior();
  for (Index k = b.lo[2]; k <= b.hi[2] && !bad.found; ++k)
    for (Index j = b.lo[1]; j <= b.hi[1] && !bad.found; ++j)
      for (Index i = b.lo[0]; i <= b.hi[0]; ++i) {
        const Index n = L.index(i, j, k);
        const double d = u.field(kDensity)[n];
        const double p = pressure_of(u, config, n);
        bool ok = d > 0.0 && p > 0.0 && std::isfinite(d) && std::isfinite(p);
        for (int f = 0; f < u.num_fields() && ok; ++f) ok = std::isfinite(u.field(f)[n]);
        if (!ok) {
          bad.found = true;
          bad.cell = {i, j, k};
          bad.density = d;
          bad.pressure = p;
          for (int c = 0; c < 3; ++c) bad.velocity[c] = u.field(momentum(c))[n] / d;
          break;
        }
      }
  return bad;
}

}  // namespace strata::hydro
