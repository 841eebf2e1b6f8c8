// Accelerations from the potential by central differences; ghost extrapolation at isolated faces.
#include "strata/gravity/accel.hpp"

#include <stdexcept>

namespace strata {

void compute_acceleration(const FieldSet& phi, int phi_field, FieldSet& accel, int accel_field,
                          const std::array<double, 3>& dx, const std::array<bool, 3>& active, GradientOrder order) {
  const Index width = order == GradientOrder::Fourth ? 2 : 1;
  const Box region = accel.interior();
  IntVect halo{0, 0, 0};
  for (int d = 0; d < 3; ++d)
    if (active[static_cast<std::size_t>(d)]) halo[d] = width;
  if (!phi.grown().contains(region.grown(halo)))
    throw std::invalid_argument("compute_acceleration: the potential lacks the ghost cells of the stencil");
  if (phi_field < 0 || phi_field >= phi.num_fields() || accel_field < 0 || accel_field + 3 > accel.num_fields())
    throw std::invalid_argument("compute_acceleration: field out of range");

  const ArrayLayout& pl = phi.layout();
  const ArrayLayout& al = accel.layout();
  const double* p = phi.field(phi_field);
  for (int d = 0; d < 3; ++d) {
    double* g = accel.field(accel_field + d);
    if (!active[static_cast<std::size_t>(d)]) {
      for_each_cell(region, [&](Index i, Index j, Index k) { g[al.index(i, j, k)] = 0.0; });
      continue;
    }
    const Index s = pl.stride[d];
    const double h = dx[static_cast<std::size_t>(d)];
    // Row by row along x so the inner loop runs over contiguous memory and vectorises.
    for (Index k = region.lo[2]; k <= region.hi[2]; ++k)
      for (Index j = region.lo[1]; j <= region.hi[1]; ++j) {
        const double* q = p + pl.index(region.lo[0], j, k);
        double* out = g + al.index(region.lo[0], j, k);
        const Index n = region.length(0);
        if (order == GradientOrder::Second) {
          const double c = -0.5 / h;
          for (Index i = 0; i < n; ++i) out[i] = c * (q[i + s] - q[i - s]);
        } else {
          const double c = -1.0 / (12.0 * h);
          for (Index i = 0; i < n; ++i) out[i] = c * (8.0 * (q[i + s] - q[i - s]) - (q[i + 2 * s] - q[i - 2 * s]));
        }
      }
  }
}

void extrapolate_domain_ghosts(FieldSet& data, int field, const Box& domain, const std::array<bool, 3>& active) {
  const Box interior = data.interior();
  Box done = interior;  // the part already holding values: grows face by face
  for (int d = 0; d < 3; ++d) {
    if (!active[static_cast<std::size_t>(d)]) continue;
    const Box grown = data.grown();
    for (int side = 0; side < 2; ++side) {
      const bool at_face = side == 0 ? interior.lo[d] == domain.lo[d] : interior.hi[d] == domain.hi[d];
      if (!at_face) continue;
      if (interior.length(d) < 3) throw std::invalid_argument("extrapolate_domain_ghosts: patch too thin");
      // The ghost layers beyond this face, over the cross-section already filled.
      Box layer = done;
      if (side == 0) {
        layer.lo[d] = grown.lo[d];
        layer.hi[d] = interior.lo[d] - 1;
      } else {
        layer.lo[d] = interior.hi[d] + 1;
        layer.hi[d] = grown.hi[d];
      }
      if (layer.empty()) continue;
      const Index edge = side == 0 ? interior.lo[d] : interior.hi[d];
      const Index step = side == 0 ? 1 : -1;  // into the interior
      for_each_cell(layer, [&](Index i, Index j, Index k) {
        IntVect c{i, j, k};
        // Quadratic through the cells at edge, edge + step, edge + 2 step, evaluated at distance
        // t = |c − edge| cells outside: Lagrange weights (t+1)(t+2)/2, −t(t+2), t(t+1)/2.
        const double t = double(side == 0 ? edge - c[d] : c[d] - edge);
        IntVect a = c, b = c, e = c;
        a[d] = edge;
        b[d] = edge + step;
        e[d] = edge + 2 * step;
        data(field, i, j, k) = 0.5 * (t + 1.0) * (t + 2.0) * data(field, a[0], a[1], a[2]) -
                               t * (t + 2.0) * data(field, b[0], b[1], b[2]) +
                               0.5 * t * (t + 1.0) * data(field, e[0], e[1], e[2]);
      });
    }
    // Later dimensions extrapolate over this dimension's ghosts too (edges and corners).
    done.lo[d] = interior.lo[d] == domain.lo[d] ? data.grown().lo[d] : interior.lo[d];
    done.hi[d] = interior.hi[d] == domain.hi[d] ? data.grown().hi[d] : interior.hi[d];
  }
}

}  // namespace strata
