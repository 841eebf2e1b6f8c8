// Refluxing at the coarse–fine faces after a coarse step (Berger & Colella 1989): the coarse cells
// next to a finer level take the fine fluxes in place of their own.
#include "strata/driver/simulation.hpp"

#include <algorithm>
#include <tuple>
#include <utility>
#include <vector>

namespace strata {

using namespace hydro;

namespace {
// A cell the correction would leave inadmissible keeps at least this fraction of the density and
// pressure it had before the correction.
constexpr double kKeep = 1e-3;
}  // namespace

// The correction replaces coarse fluxes by fine ones next to the fine level, which conserves
// everything but can, where a strong shock crosses the coarse–fine boundary within the step, leave
// a coarse cell with non-positive density or pressure (the split sweeps moved out, through its
// other faces, gas the fine fluxes say never arrived). Such a cell takes the largest fraction α of
// its correction that keeps it admissible (admissible_fraction), and the rest goes, still
// conservatively, to the other side of its faces: the fine cells behind each face take (1 − α) of
// that face's correction, as though the fine side had received part of the coarse flux instead of
// the fine fluxes. Only what the fine cells cannot take either is dropped (ENZO drops every such
// correction): conservation is then broken by that part, counted and reported, never silent.
// With dual energy, ρe — not conserved: its p dV source is no flux — is left uncorrected where
// the correction alone would make it non-positive.
void Simulation::reflux(int l) {
  FluxRegister& reg = *registers_[static_cast<std::size_t>(l + 1)];
  Level& level = hierarchy_->level(l);
  const int nf = hierarchy_->num_fields();
  const std::size_t unf = static_cast<std::size_t>(nf);
  const int ie = hydro_config_.fields.internal_energy();
  const double coarse_volume = level.dx(0) * level.dx(1) * level.dx(2);
  struct Entry {
    int interface;
    IntVect cell;
    Index n;
  };
  std::vector<Entry> cells;
  std::vector<double> before;
  const std::vector<FluxRegister::Interface>& faces = reg.interfaces();
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const FluxRegister::Interface& face = faces[f];
    if (!level.is_local(face.coarse_patch)) continue;
    const FieldSet& u = level.data(face.coarse_patch);
    for_each_cell(face.cells, [&](Index i, Index j, Index k) {
      const Index n = u.layout().index(i, j, k);
      cells.push_back({static_cast<int>(f), IntVect{i, j, k}, n});
      for (int m = 0; m < nf; ++m) before.push_back(u.field(m)[n]);
    });
  }
  reg.reflux(level);
  if (flux_energy_) flux_energy_reflux(l);  // before the checks: a limited cell limits this too
  // What the coarse cells could not take, one record per interface cell: interface, cell, and the
  // part of the correction (nf values) for the fine side.
  const std::size_t record = 4 + unf;
  std::vector<double> records;
  std::vector<double> change(unf), rest(unf);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const int p = faces[static_cast<std::size_t>(cells[c].interface)].coarse_patch;
    FieldSet& u = level.data(p);
    const Index n = cells[c].n;
    const double* old = before.data() + c * unf;
    // A correction not taken is, for ρe's budget, a change no flux explains.
    const double refluxed = ie >= 0 ? u.field(ie)[n] : 0.0;
    if (ie >= 0 && !(u.field(ie)[n] > 0.0)) {
      u.field(ie)[n] = old[ie];
      ++reflux_skips_;
    }
    for (int m = 0; m < nf; ++m) change[static_cast<std::size_t>(m)] = u.field(m)[n] - old[m];
    const double alpha = admissible_fraction(old, change.data(), hydro_config_, kKeep);
    if (alpha < 1.0) {
      for (int m = 0; m < nf; ++m) u.field(m)[n] = old[m] + alpha * change[static_cast<std::size_t>(m)];
      // (1 − α) of the correction, split by the interfaces the cell sits on (a cell in a concave
      // corner of the fine level has several); what no register explains (the gravity energy
      // source of flux_energy_reflux) goes with the first. Later entries of this cell find it
      // admissible and add nothing.
      for (std::size_t m = 0; m < unf; ++m) rest[m] = (1.0 - alpha) * change[m];
      const std::size_t first = records.size();
      for (std::size_t d = c; d < cells.size(); ++d) {
        if (cells[d].n != n || faces[static_cast<std::size_t>(cells[d].interface)].coarse_patch != p) continue;
        const IntVect& x = cells[d].cell;
        records.insert(records.end(), {double(cells[d].interface), double(x[0]), double(x[1]), double(x[2])});
        for (int m = 0; m < nf; ++m) {
          const double part = (1.0 - alpha) * reg.correction(cells[d].interface, m, x[0], x[1], x[2]);
          records.push_back(part);
          rest[static_cast<std::size_t>(m)] -= part;
        }
      }
      for (std::size_t m = 0; m < unf; ++m) records[first + 4 + m] += rest[m];
      ++reflux_moves_;
    }
    if (internal_energy_budget_ && u.field(ie)[n] != refluxed)
      internal_energy_sources_.add((u.field(ie)[n] - refluxed) * coarse_volume);
  }
  // Every rank learns every record (they are rare: the common case costs the one gather of the
  // counts). The fine owners apply them in the order of (interface, cell), which no decomposition
  // changes, so the result is the same bits on any number of ranks.
  const std::vector<double> all = comm_.all_gather(records);
  if (all.empty()) return;
  const std::size_t count = all.size() / record;
  std::vector<std::size_t> order(count);
  for (std::size_t r = 0; r < count; ++r) order[r] = r;
  const auto key = [&](std::size_t r) {
    const double* x = all.data() + r * record;
    return std::make_tuple(x[0], x[3], x[2], x[1]);
  };
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  Level& fine = hierarchy_->level(l + 1);
  std::vector<double> state(unf), step(unf);
  for (std::size_t r : order) {
    const double* x = all.data() + r * record;
    const int f = static_cast<int>(x[0]);
    const FluxRegister::Interface& face = faces[static_cast<std::size_t>(f)];
    if (!fine.is_local(face.fine_patch)) continue;
    const IntVect cell{static_cast<Index>(x[1]), static_cast<Index>(x[2]), static_cast<Index>(x[3])};
    FieldSet& u = fine.data(face.fine_patch);
    const Box behind = reg.fine_cells(f, cell);
    // V_c Δ spread over the fine cells behind the face, each of volume V_c / (r_d · cells): r_d Δ
    // each, all scaled by the largest fraction every one of them can take.
    const double scale = double(reg.ratio()[face.dir]);
    for (std::size_t m = 0; m < unf; ++m) step[m] = scale * x[4 + m];
    // A fine cell whose ρe the step alone would make non-positive keeps its ρe (as the coarse ones).
    const auto keeps_internal_energy = [&](const FieldSet& v, Index n) { return ie >= 0 && !(v.field(ie)[n] + step[static_cast<std::size_t>(ie)] > 0.0); };
    double beta = 1.0;
    for_each_cell(behind, [&](Index i, Index j, Index k) {
      const Index n = u.layout().index(i, j, k);
      for (int m = 0; m < nf; ++m) state[static_cast<std::size_t>(m)] = u.field(m)[n];
      const double ie_step = ie >= 0 ? step[static_cast<std::size_t>(ie)] : 0.0;
      if (keeps_internal_energy(u, n)) step[static_cast<std::size_t>(ie)] = 0.0;
      beta = std::min(beta, admissible_fraction(state.data(), step.data(), hydro_config_, kKeep));
      if (ie >= 0) step[static_cast<std::size_t>(ie)] = ie_step;
    });
    const double fine_volume = coarse_volume / (scale * double(behind.cells()));
    for_each_cell(behind, [&](Index i, Index j, Index k) {
      const Index n = u.layout().index(i, j, k);
      const bool keep_ie = keeps_internal_energy(u, n);
      for (int m = 0; m < nf; ++m)
        if (!(keep_ie && m == ie)) u.field(m)[n] += beta * step[static_cast<std::size_t>(m)];
      if (keep_ie) ++reflux_skips_;
      if (internal_energy_budget_ && !keep_ie)
        internal_energy_sources_.add(beta * step[static_cast<std::size_t>(ie)] * fine_volume);
    });
    if (beta < 1.0) {  // the part no side could take: dropped
      double lost[hydro::kNumBaseFields];
      for (int m = 0; m < hydro::kNumBaseFields; ++m) lost[m] = -(1.0 - beta) * x[4 + m];
      reflux_revert_change_.add(lost, coarse_volume);
      ++reflux_reverts_;
    }
  }
  // The fine cells changed after the restriction: their parents take them again.
  hierarchy_->restrict_to_parent(l + 1);
}

}  // namespace strata
