// The refinement criteria of ENZO's kind: slopes, shocks, overdensity, Jeans length, static regions.
#include "strata/driver/refine.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace strata {

using namespace hydro;

namespace {
double threshold_at(const std::vector<double>& list, int level) {
  return list[static_cast<std::size_t>(std::min<int>(level, static_cast<int>(list.size()) - 1))];
}
}  // namespace

bool RefineCriteria::any() const {
  return (!slope_fields.empty() && !slope_threshold.empty()) || !shock_threshold.empty() || !overdensity.empty() ||
         !particle_overdensity.empty() || !jeans_cells.empty() || !regions.empty();
}

int RefineCriteria::stencil() const {
  return ((!slope_fields.empty() && !slope_threshold.empty()) || !shock_threshold.empty()) ? 1 : 0;
}

RefineCriteria refine_criteria_from(const Params& params) {
  RefineCriteria c;
  c.slope_fields = params.get_string_list("amr.criteria.slope.fields");
  c.slope_threshold = params.get_real_list("amr.criteria.slope.threshold");
  c.shock_threshold = params.get_real_list("amr.criteria.shock.threshold");
  c.overdensity = params.get_real_list("amr.criteria.overdensity.gas");
  c.particle_overdensity = params.get_real_list("amr.criteria.overdensity.particles");
  c.mass_exponent = params.get_real("amr.criteria.overdensity.exponent");
  c.jeans_cells = params.get_real_list("amr.criteria.jeans.cells");
  c.gravitational_constant = params.get_real("gravity.gravitational_constant");
  c.regions = params.get_real_list("amr.criteria.region.boxes");
  return c;
}

void flag_cells(const FieldSet& u, const Box& box, const HydroConfig& config, const RefineCriteria& criteria,
                const FlagContext& ctx, FlagField& flags, const FieldSet* particle_density) {
  const ArrayLayout& L = u.layout();
  const int l = ctx.level;
  const double* rho = u.field(kDensity);
  const bool slope_on = !criteria.slope_fields.empty() && !criteria.slope_threshold.empty();
  const double slope_t = slope_on ? threshold_at(criteria.slope_threshold, l) : 0.0;
  bool slope_density = false, slope_pressure = false;
  for (const std::string& f : criteria.slope_fields) {
    if (f == "density") slope_density = true;
    if (f == "pressure") slope_pressure = true;
  }
  const bool shock_on = !criteria.shock_threshold.empty();
  const double shock_t = shock_on ? threshold_at(criteria.shock_threshold, l) : 0.0;
  const bool mass_on = !criteria.overdensity.empty();
  const double cell_volume = (ctx.active[0] ? ctx.dx[0] : 1.0) * (ctx.active[1] ? ctx.dx[1] : 1.0) *
                             (ctx.active[2] ? ctx.dx[2] : 1.0);
  const double mass_t = mass_on ? threshold_at(criteria.overdensity, l) * ctx.mean_density * ctx.root_cell_volume *
                                      std::pow(ctx.ratio, double(l) * criteria.mass_exponent)
                                : 0.0;
  const bool particles_on = !criteria.particle_overdensity.empty() && particle_density;
  const double particle_t = particles_on ? threshold_at(criteria.particle_overdensity, l) * ctx.mean_particle_density *
                                               ctx.root_cell_volume * std::pow(ctx.ratio, double(l) * criteria.mass_exponent)
                                         : 0.0;
  const bool jeans_on = !criteria.jeans_cells.empty();
  const double jeans_n = jeans_on ? threshold_at(criteria.jeans_cells, l) : 0.0;
  double dx_max = 0.0;
  for (int d = 0; d < 3; ++d)
    if (ctx.active[static_cast<std::size_t>(d)]) dx_max = std::max(dx_max, ctx.dx[static_cast<std::size_t>(d)]);
  const bool region_on = static_cast<std::size_t>(6 * (l + 1)) <= criteria.regions.size();
  const double* region = region_on ? criteria.regions.data() + 6 * l : nullptr;
  const double pi = 3.14159265358979323846;
  // The pressure of every cell the criteria read (the box and its face neighbours), once: the
  // slope, shock and Jeans tests would otherwise evaluate it up to 13 times per cell.
  const bool need_pressure = (slope_on && slope_pressure) || shock_on || jeans_on;
  IntVect reach;
  for (int d = 0; d < 3; ++d) reach[d] = ctx.active[static_cast<std::size_t>(d)] && (slope_on || shock_on) ? 1 : 0;
  std::vector<double> pressure_scratch;
  if (need_pressure) {
    pressure_scratch.resize(static_cast<std::size_t>(L.size()));
    for_each_cell(box.grown(reach), [&](Index i, Index j, Index k) {
      const Index n = L.index(i, j, k);
      pressure_scratch[static_cast<std::size_t>(n)] = pressure_of(u, config, n);
    });
  }
  const double* pr = pressure_scratch.data();
  auto pressure = [pr](Index n) { return pr[n]; };

  for_each_cell(box, [&](Index i, Index j, Index k) {
    const Index n = L.index(i, j, k);
    bool flag = false;
    if (region_on) {
      const Index idx[3] = {i, j, k};
      bool inside = true;
      for (int d = 0; d < 3; ++d) {
        if (!ctx.active[static_cast<std::size_t>(d)]) continue;
        const double c = ctx.lo[static_cast<std::size_t>(d)] + (double(idx[d]) + 0.5) * ctx.dx[static_cast<std::size_t>(d)];
        inside = inside && c >= region[d] && c <= region[3 + d];
      }
      flag = inside;
    }
    if (!flag && mass_on) flag = rho[n] * cell_volume > mass_t;
    if (!flag && particles_on) flag = (*particle_density)(0, i, j, k) * cell_volume > particle_t;
    if (!flag && jeans_on) {
      // λ_J = sqrt(π c² / (G ρ)) with c² = γ p / ρ.
      const double c2 = config.gamma * pressure(n) / rho[n];
      const double lambda = std::sqrt(pi * c2 / (criteria.gravitational_constant * rho[n]));
      flag = lambda < jeans_n * dx_max;
    }
    for (int d = 0; d < 3 && !flag && (slope_on || shock_on); ++d) {
      if (!ctx.active[static_cast<std::size_t>(d)]) continue;
      const Index s = L.stride[d];
      if (slope_on) {
        if (slope_density) flag = 0.5 * std::fabs(rho[n + s] - rho[n - s]) > slope_t * std::fabs(rho[n]);
        if (!flag && slope_pressure) {
          const double pc = pressure(n), pp = pressure(n + s), pm = pressure(n - s);
          flag = 0.5 * std::fabs(pp - pm) > slope_t * std::fabs(pc);
        }
      }
      if (!flag && shock_on) {
        const double pp = pressure(n + s), pm = pressure(n - s);
        const double* m = u.field(momentum(d));
        const double converging = m[n + s] / rho[n + s] - m[n - s] / rho[n - s];
        flag = converging < 0.0 && std::fabs(pp - pm) > shock_t * std::min(pp, pm);
      }
    }
    if (flag) flags.set(i, j, k);
  });
}

}  // namespace strata
