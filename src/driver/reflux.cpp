// Refluxing at the coarse–fine faces after a coarse step (Berger & Colella 1989): the coarse cells
// next to a finer level take the fine fluxes in place of their own.
#include "strata/driver/simulation.hpp"

#include <utility>
#include <vector>

namespace strata {

using namespace hydro;

void Simulation::reflux(int l) {
  FluxRegister& reg = *registers_[static_cast<std::size_t>(l + 1)];
  Level& level = hierarchy_->level(l);
  // The correction replaces coarse fluxes by fine ones next to the fine level, which conserves
  // everything but can, where a strong shock crosses the coarse-fine boundary, leave a coarse cell
  // with non-positive density or pressure. As in ENZO, such a cell keeps its uncorrected state
  // (conservation is then broken by that cell's correction; counted and reported, never silent).
  // With dual energy, ρe — not conserved: its p dV source is no flux — is left uncorrected where
  // the correction alone would make it non-positive.
  const int nf = hierarchy_->num_fields();
  const int ie = hydro_config_.fields.internal_energy();
  std::vector<std::pair<int, Index>> cells;
  std::vector<double> before;
  for (const FluxRegister::Interface& face : reg.interfaces()) {
    if (!level.is_local(face.coarse_patch)) continue;
    const FieldSet& u = level.data(face.coarse_patch);
    for_each_cell(face.cells, [&](Index i, Index j, Index k) {
      const Index n = u.layout().index(i, j, k);
      cells.emplace_back(face.coarse_patch, n);
      for (int f = 0; f < nf; ++f) before.push_back(u.field(f)[n]);
    });
  }
  reg.reflux(level);
  if (flux_energy_) flux_energy_reflux(l);  // before the checks: a reverted cell takes back this too
  for (std::size_t c = 0; c < cells.size(); ++c) {
    FieldSet& u = level.data(cells[c].first);
    const Index n = cells[c].second;
    const double* old = before.data() + c * static_cast<std::size_t>(nf);
    // A refused correction is, for ρe's budget, a change no flux explains.
    const double refused = ie >= 0 ? u.field(ie)[n] : 0.0;
    if (ie >= 0 && !(u.field(ie)[n] > 0.0)) {
      u.field(ie)[n] = old[ie];
      ++reflux_skips_;
    }
    if (!(u.field(kDensity)[n] > 0.0) || !(pressure_of(u, hydro_config_, n) > 0.0)) {
      double change[hydro::kNumBaseFields];  // the correction taken back
      for (int f = 0; f < hydro::kNumBaseFields; ++f) change[f] = old[f] - u.field(f)[n];
      reflux_revert_change_.add(change, level.dx(0) * level.dx(1) * level.dx(2));
      for (int f = 0; f < nf; ++f) u.field(f)[n] = old[f];
      ++reflux_reverts_;
    }
    if (internal_energy_budget_ && u.field(ie)[n] != refused)
      internal_energy_sources_.add((u.field(ie)[n] - refused) * level.dx(0) * level.dx(1) * level.dx(2));
  }
}

}  // namespace strata
