// Gravitational accelerations g = −∇φ by finite differences of the potential, per patch.
#pragma once

// Central differences on the cell centres, in the active dimensions only:
//   second order  g_d = −(φ_{i+1} − φ_{i−1}) / (2Δx_d)                          (1 ghost cell)
//   fourth order  g_d = −(−φ_{i+2} + 8φ_{i+1} − 8φ_{i−1} + φ_{i−2}) / (12Δx_d)  (2 ghost cells)
// The ghost cells of φ must be filled first (Level::fill_ghosts, the coarse–fine fill of a refined
// level, or extrapolate_domain_ghosts below at isolated faces). Components of unused dimensions
// are set to zero.
#include <array>

#include "strata/core/box.hpp"
#include "strata/core/field.hpp"

namespace strata {

enum class GradientOrder { Second = 2, Fourth = 4 };

// Fields [accel_field, accel_field + 3) of `accel` receive (g_x, g_y, g_z) on accel.interior(),
// from field `phi_field` of `phi`, whose grown box must hold accel.interior() grown by the stencil
// half-width in the active dimensions (`active[d]`; cell sizes `dx`). Throws std::invalid_argument
// when it does not or the fields are out of range.
void compute_acceleration(const FieldSet& phi, int phi_field, FieldSet& accel, int accel_field,
                          const std::array<double, 3>& dx, const std::array<bool, 3>& active,
                          GradientOrder order = GradientOrder::Second);

// Fills the ghost cells of field `field` of `data` that lie outside `domain` across the faces of
// the active dimensions by quadratic extrapolation along the face normal from the three nearest
// interior cells (exact for a quadratic potential): the ghost rule for isolated boundaries, where
// the potential continues smoothly beyond the domain. Faces are treated x, y, z in turn, so edge
// and corner ghosts are extrapolated from already extrapolated values. Needs data.interior() at
// least 3 cells wide along each active dimension with such a face.
void extrapolate_domain_ghosts(FieldSet& data, int field, const Box& domain, const std::array<bool, 3>& active);

}  // namespace strata
