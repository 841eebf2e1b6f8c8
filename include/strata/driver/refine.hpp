// Refinement criteria: which cells of a level are to be covered by the next finer level. The
// criteria read the gas state (so they live with the driver, not in the mesh, which only clusters
// the flags); a cell is flagged when any enabled criterion flags it (ENZO's rule).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "strata/core/field.hpp"
#include "strata/core/params.hpp"
#include "strata/hydro/hydro.hpp"
#include "strata/mesh/cluster.hpp"

namespace strata {

// Per-level thresholds are lists: level l uses entry min(l, size − 1); an empty list is "off".
struct RefineCriteria {
  // Relative slope 0.5 |q(i+1) − q(i−1)| / |q(i)| along any active dimension above the threshold,
  // for q in slope_fields ("density", "pressure").
  std::vector<std::string> slope_fields;
  std::vector<double> slope_threshold;
  // Shocks: a pressure jump |p(i+1) − p(i−1)| / min(p(i±1)) above the threshold with converging
  // flow along the same dimension, v(i+1) − v(i−1) < 0.
  std::vector<double> shock_threshold;
  // Gas mass in the cell above overdensity × ρ̄ × (root cell volume) × r^(l · mass_exponent)
  // (ENZO's MinimumOverDensityForRefinement with MinimumMassForRefinementLevelExponent).
  std::vector<double> overdensity;
  // The same for the particle mass of the cell (a CIC deposit onto the level), against the mean
  // particle density: ENZO's dark-matter mass criterion.
  std::vector<double> particle_overdensity;
  double mass_exponent = 0.0;
  // Fewer than jeans_cells cells per Jeans length λ_J = sqrt(π c_s² / (G ρ)).
  std::vector<double> jeans_cells;
  double gravitational_constant = 1.0;
  // Static regions: 6 numbers per level (lo xyz, hi xyz); level l < regions/6 flags every cell
  // whose centre lies inside its region.
  std::vector<double> regions;

  bool any() const;
  // The largest stencil reach of the enabled criteria, in cells (ghost cells the flagging reads).
  int stencil() const;
};

// The criteria of the [amr.criteria] tables.
RefineCriteria refine_criteria_from(const Params& params);

// What the flagging of one level needs to know of it besides its data.
struct FlagContext {
  int level = 0;
  std::array<bool, 3> active{true, true, true};
  std::array<double, 3> dx{1, 1, 1};
  std::array<double, 3> lo{0, 0, 0};  // domain's lower corner (cell centres lo + (i + 1/2) dx)
  double mean_density = 1.0;          // ρ̄ of the whole box (the overdensity criterion)
  double mean_particle_density = 1.0; // the particles' mean density (particle overdensity criterion)
  double root_cell_volume = 1.0;
  double ratio = 2.0;                 // refinement ratio between levels
};

// Flag the cells of `box` (the patch interior; u must have its ghost cells filled) that the
// criteria select, in `flags` (whose box contains `box`). `particle_density`, needed when the
// particle criterion is on, holds the particles' deposited density in its field 0 on `box`.
void flag_cells(const FieldSet& u, const Box& box, const hydro::HydroConfig& config, const RefineCriteria& criteria,
                const FlagContext& context, FlagField& flags, const FieldSet* particle_density = nullptr);

}  // namespace strata
