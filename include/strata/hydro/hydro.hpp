// The hydro operator on one patch: the directionally split update of DESIGN.md §2 (sweeps in a
// given order, each updating interior cells along its direction and the transverse ghost zones
// the later sweeps will read), the CFL time-step limit, and the state checks.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "strata/core/field.hpp"
#include "strata/hydro/fields.hpp"
#include "strata/hydro/pencil.hpp"

namespace strata::hydro {

enum class Reconstruction { PCM, PLM, PPM };
enum class Limiter { Minmod, VanLeer, MC };  // slope limiter of PLM (PPM always uses MC, CW84 eq. 1.8)
enum class RiemannSolver { HLL, HLLC, Exact, TwoShock };

Reconstruction reconstruction_from_string(const std::string& s);  // throws std::invalid_argument
RiemannSolver riemann_from_string(const std::string& s);
Limiter limiter_from_string(const std::string& s);  // "minmod", "van_leer", "mc"
const char* to_string(Reconstruction r);
const char* to_string(RiemannSolver r);
const char* to_string(Limiter l);
int stencil_ghosts(Reconstruction r);  // ghost cells the reconstruction needs per side

struct HydroConfig {
  double gamma = 1.4;
  Reconstruction reconstruction = Reconstruction::PCM;
  RiemannSolver riemann = RiemannSolver::HLL;
  Limiter limiter = Limiter::MC;   // PLM slope limiter
  bool characteristic = true;       // PLM: limit and trace in characteristic fields (else primitive MUSCL–Hancock)
  bool ppm_flattening = true;       // PPM: flatten the parabolae near strong shocks (CW84 appendix)
  double ppm_flattening_omega2 = 2.0;  // PPM: the flattening's ramp f = min(1, ω2 (ratio − ω1)); CW84's ω2 is 10
  bool ppm_steepening = true;       // PPM: contact steepening (CW84 eqs. 1.14–1.17); ENZO's PPMSteepeningParameter
  FieldMap fields;                 // fields.dual_energy switches the dual-energy formalism on
  double dual_energy_eta = 1e-3;   // Bryan et al. 1995: use ρe where e_from_E < η E/ρ
  // Bryan et al. 1995 (ENZO's η2): ρe is reset from E only where the thermal energy from E is also
  // at least this fraction of the largest total energy among the cell and its neighbours (at the
  // start of the step), so kinetic energy a converging flow dissipates numerically is not taken
  // for heat where the flow is hypersonic nearby. 0 (the default) switches the neighbour test off;
  // the cosmological problems use ENZO's 0.1. A non-positive ρe is always reset.
  double dual_energy_eta2 = 0.0;
  double density_floor = 0.0;      // 0: off
  double pressure_floor = 0.0;     // 0: off
};

// Scratch reused across patches and pencils (one per thread of work).
struct SweepScratch {
  PencilBuffer cells, left, right, flux;
  // When set, the sweep writes the final fluxes through every face of the interior rows into
  // `capture`: all fields (FieldSet order, momenta in absolute directions), each on
  // `capture_faces` = the patch interior with hi[dir] + 1, x fastest (the FluxRegister layout).
  std::vector<double>* capture = nullptr;
  Box capture_faces;
  std::vector<double> captured;  // HydroSolver::sweep's capture buffer
  bool eta2_step = false;         // begin_step filled neighbour_energy for this step
  std::vector<double> pencil_energy;      // E along the pencil (the flux correction's test reads it contiguously)
  std::vector<unsigned char> face_ok;    // the flux correction's first test, per face
  std::vector<double> weight_bounds;     // the flux correction's weight bounds and widest steps, per cell
  std::vector<double> neighbour_energy;  // dual energy: max E over each cell and its neighbours
  long long internal_energy_fixes = 0;  // dual energy: cells whose advected ρe kept its specific value
  long long fallback_faces = 0;  // faces of interior rows whose flux fell back to HLL or zero (reported, never silent)
};

// One sweep along `dir` over the cells `region` (interior along dir; transverse extent as the
// caller needs), with dt/dx for this direction.
using SweepFunction = void (*)(FieldSet& u, const Box& region, int dir, double dtdx, const HydroConfig& config,
                               SweepScratch& scratch);

class HydroSolver {
 public:
  explicit HydroSolver(const HydroConfig& config);  // chooses the sweep once

  const HydroConfig& config() const { return config_; }
  int ghosts() const { return stencil_ghosts(config_.reconstruction); }

  // Advance one patch by dt with sweeps in `order` (active dimensions only, count = ndirs).
  // The patch's ghost zones must be filled over the whole grown box. In a comoving run dt is
  // Δt/a (the 1/a of every flux term). When `on_fluxes` is given, it receives after each sweep
  // the direction, the face box and the face fluxes of the patch interior (see SweepScratch).
  using FluxSink = std::function<void(int dir, const Box& faces, const std::vector<double>& flux)>;
  void advance(FieldSet& u, const std::array<int, 3>& order, int ndirs, double dt, const std::array<double, 3>& dx,
               SweepScratch& scratch, const FluxSink& on_fluxes = {}) const;
  // advance in its pieces, for a caller that times each direction: begin_step, then sweep(s) for
  // s = 0, ..., ndirs − 1 (the s-th direction of `order`), then end_step, on the same patch and
  // scratch; the same arithmetic as advance.
  void begin_step(FieldSet& u, const std::array<int, 3>& order, int ndirs, SweepScratch& scratch) const;
  void sweep(FieldSet& u, const std::array<int, 3>& order, int s, double dt, const std::array<double, 3>& dx,
             SweepScratch& scratch, const FluxSink& on_fluxes = {}) const;
  void end_step(FieldSet& u, SweepScratch& scratch) const;

  // max over cells and active dimensions of (|v_d| + c) / dx_d: the CFL step is cfl / rate.
  // Infinite when a cell has a non-positive or non-finite density or pressure.
  double signal_rate(const FieldSet& u, const std::array<bool, 3>& active, const std::array<double, 3>& dx) const;

 private:
  HydroConfig config_;
  SweepFunction sweep_;
};

// The first cell of the interior with a non-finite value, or non-positive density or pressure.
struct BadCell {
  bool found = false;
  IntVect cell;
  double density = 0, pressure = 0, velocity[3] = {0, 0, 0};
};
BadCell find_bad_cell(const FieldSet& u, const HydroConfig& config);

// A change of one cell's conserved state (every field of config.fields, FieldSet order) that might
// leave it inadmissible: 1 if state + change has positive density and pressure, else the largest
// α in [0, 1) found (by bisection) for which state + α·change keeps at least the fraction `keep`
// of the state's density and pressure. The state must be admissible.
double admissible_fraction(const double* state, const double* change, const HydroConfig& config, double keep);

// Specific internal energy of a conserved state: from E − ρv²/2, or from the separately evolved ρe
// where the dual-energy formalism selects it (DESIGN.md §1).
inline double specific_internal_energy(double density, double mx, double my, double mz, double energy,
                                       double internal_energy_density, bool dual_energy, double eta) {
  const double inv = 1.0 / density;
  const double e_total = energy * inv;
  const double e_from_total = e_total - 0.5 * (mx * mx + my * my + mz * mz) * inv * inv;
  if (!dual_energy) return e_from_total;
  return e_from_total > eta * e_total ? e_from_total : internal_energy_density * inv;
}

// Pressure of a conserved state (from E, or from ρe when dual energy selects it).
double pressure_of(const FieldSet& u, const HydroConfig& config, Index n);

// After a step: with dual energy, reset ρe from E where E is trusted: e_from_E ≥ η E/ρ and, when
// `neighbour_energy` is given (one value per cell of u's array, see HydroConfig::dual_energy_eta2),
// ρ e_from_E ≥ η2 · neighbour_energy.
void synchronise_internal_energy(FieldSet& u, const HydroConfig& config, const double* neighbour_energy = nullptr);

// Comoving expansion sources of DESIGN.md §1 over dt at a constant Hubble rate H = ȧ/a, integrated
// exactly: ρv ∝ e^{−H dt}, the kinetic energy ∝ e^{−2H dt}, the thermal energy and ρe ∝
// e^{−3(γ−1)H dt} (so T ∝ a⁻² for γ = 5/3), E their sum. The 1/a on the fluxes is the sweep's
// Δt → Δt/a. Only cosmological runs call this; with a = 1 nothing is spent.
void apply_expansion(FieldSet& u, const HydroConfig& config, double dt, double hubble);

// Raise density and pressure to the floors where they fall below; returns how many cells were
// raised (reported by the driver; never silent). No-op when both floors are 0.
long long apply_floors(FieldSet& u, const HydroConfig& config);

}  // namespace strata::hydro
