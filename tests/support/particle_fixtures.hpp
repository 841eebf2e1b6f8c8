// Shared fixtures of the particle and deposit tests and benchmarks: reproducible random numbers
// that every rank draws alike, and a periodic test geometry.
#pragma once

#include <cstdint>

#include "strata/mesh/geometry.hpp"

namespace strata::test {

// A reproducible uniform deviate in [0, 1) from (id, stream) (splitmix64 finaliser): the same on
// every rank, whatever the decomposition.
inline double uniform01(std::uint64_t id, std::uint64_t stream) {
  std::uint64_t z = id * 0x9E3779B97F4A7C15ull + stream * 0xD1B54A32D192ED03ull + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * 0x1.0p-53;
}

// A periodic box of n cells per used dimension with an off-origin, non-cubic extent (so that
// offsets and cell widths are exercised).
inline Geometry periodic_geometry(int dim, Index n) {
  Geometry g;
  g.root_dims = {n, dim >= 2 ? n : 1, dim >= 3 ? n : 1};
  g.lo = {-1.0, 0.0, 0.5};
  g.hi = {1.0, 1.0, 2.5};
  for (auto& f : g.boundary) f = {Boundary::Periodic, Boundary::Periodic};
  return g;
}

}  // namespace strata::test
