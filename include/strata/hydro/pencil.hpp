// Pencil buffers of a directional sweep: one line of cells along the sweep direction, stored
// as separate contiguous arrays per primitive variable so the loops over the line vectorise.
#pragma once

#include <vector>

namespace strata::hydro {

// Primitive variables on a pencil, in the sweep's frame. Variables past kPencilBase are
// specific (per unit mass) advected quantities: internal energy for dual energy, then scalars.
enum PencilVar : int { kRho = 0, kVn = 1, kVt1 = 2, kVt2 = 3, kP = 4, kPencilBase = 5 };

constexpr int kMaxPencilVars = 16;

struct PencilView {
  int num_vars = 0;
  double* var[kMaxPencilVars] = {};
};

// What reconstruction may need besides the stencil: γ and Δt/Δx for characteristic tracing.
struct ReconContext {
  double gamma = 1.4;
  double dtdx = 0.0;
  bool flattening = true;  // PPM: CW84's flattening near strong shocks
  double flattening_omega2 = 2.0;  // PPM: slope ω2 of the flattening's ramp (CW84's value is 10)
  bool steepening = true;  // PPM: CW84's contact steepening of density (and the advected extras)
};

// Owns the storage behind the views; reused across pencils and patches (no per-pencil allocation).
class PencilBuffer {
 public:
  void resize(int num_vars, int length) {
    if (num_vars == num_vars_ && length <= length_) return;
    num_vars_ = num_vars;
    length_ = length;
    storage_.assign(static_cast<std::size_t>(num_vars) * static_cast<std::size_t>(length), 0.0);
    view_.num_vars = num_vars;
    for (int q = 0; q < num_vars; ++q) view_.var[q] = storage_.data() + static_cast<std::size_t>(q) * static_cast<std::size_t>(length);
  }
  PencilView& view() { return view_; }
  int length() const { return length_; }

 private:
  int num_vars_ = 0;
  int length_ = 0;
  std::vector<double> storage_;
  PencilView view_;
};

}  // namespace strata::hydro
