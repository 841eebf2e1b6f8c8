// Piecewise-constant reconstruction (Godunov 1959): each interface sees the two adjacent
// cell averages. First order in space and time.
#pragma once

#include "strata/hydro/pencil.hpp"

namespace strata::hydro {

struct ReconPCM {
  static constexpr const char* name = "pcm";
  // The interfaces need one cell each side; the sweep's first-order flux correction weighs the
  // first ghost cell's update by the jumps at both its faces, which reads one cell further.
  static constexpr int ghosts = 2;

  // Interface m lies between cells m−1 and m; fills left/right states for m in [first, last].
  static inline void reconstruct(const PencilView& w, int first, int last, const ReconContext&, PencilView& left,
                                 PencilView& right) {
    for (int q = 0; q < w.num_vars; ++q) {
      const double* a = w.var[q];
      double* l = left.var[q];
      double* r = right.var[q];
      for (int m = first; m <= last; ++m) {
        l[m] = a[m - 1];
        r[m] = a[m];
      }
    }
  }
};

}  // namespace strata::hydro
