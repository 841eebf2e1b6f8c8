// Cost of the limited conservative prolongation (the fine ghost fill from the parent and the fill
// of a new level's cells): fine cells filled per second, for a refined patch's ghost slabs and for
// a whole patch, 3D, ratio 2, six fields (no MPI, no I/O).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "strata/mesh/interlevel.hpp"

using namespace strata;

namespace {

// Coarse data over the fine patch's footprint with room for the ghost slabs' slope stencils.
FieldSet coarse_for(Index fine_n, Index fine_ghosts, int fields) {
  const Index n = fine_n / 2, g = (fine_ghosts + 1) / 2 + 1;
  FieldSet c(Box{{0, 0, 0}, {n - 1, n - 1, n - 1}}, IntVect{g, g, g}, fields);
  for (int f = 0; f < fields; ++f)
    for_each_cell(c.grown(), [&](Index i, Index j, Index k) {
      c(f, i, j, k) = 1.0 + 0.3 * std::sin(0.4 * double(i + f)) * std::cos(0.3 * double(j)) + 0.1 * std::cos(0.5 * double(k));
    });
  return c;
}

// The six ghost slabs of a fine patch (the faces, edges and corners once each).
std::vector<Box> ghost_slabs(const FieldSet& fine) {
  std::vector<Box> out;
  Box rest = fine.grown();
  const Box in = fine.interior();
  for (int d = 0; d < 3; ++d) {
    Box lo = rest, hi = rest;
    lo.hi[d] = in.lo[d] - 1;
    hi.lo[d] = in.hi[d] + 1;
    out.push_back(lo);
    out.push_back(hi);
    rest.lo[d] = in.lo[d];
    rest.hi[d] = in.hi[d];
  }
  return out;
}

void prolong_ghosts(benchmark::State& state) {
  const Index n = state.range(0), ghosts = 4;
  const int fields = 6;
  const FieldSet coarse = coarse_for(n, ghosts, fields);
  FieldSet fine(Box{{0, 0, 0}, {n - 1, n - 1, n - 1}}, IntVect{ghosts, ghosts, ghosts}, fields);
  const std::vector<Box> slabs = ghost_slabs(fine);
  Index cells = 0;
  for (const Box& b : slabs) cells += b.cells();
  for (auto _ : state) {
    for (const Box& b : slabs) prolong(coarse, fine, b, {2, 2, 2}, 0, fields);
    benchmark::DoNotOptimize(fine.raw().data());
  }
  state.counters["fine_cells/s"] = benchmark::Counter(double(cells) * double(state.iterations()),
                                                      benchmark::Counter::kIsRate);
}

void prolong_patch(benchmark::State& state) {
  const Index n = state.range(0);
  const int fields = 6;
  const FieldSet coarse = coarse_for(n, 0, fields);
  FieldSet fine(Box{{0, 0, 0}, {n - 1, n - 1, n - 1}}, IntVect{0, 0, 0}, fields);
  for (auto _ : state) {
    prolong(coarse, fine, fine.interior(), {2, 2, 2}, 0, fields);
    benchmark::DoNotOptimize(fine.raw().data());
  }
  state.counters["fine_cells/s"] =
      benchmark::Counter(double(fine.interior().cells()) * double(state.iterations()), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(prolong_ghosts)->Arg(8)->Arg(16)->Arg(32);
BENCHMARK(prolong_patch)->Arg(8)->Arg(16)->Arg(32);
BENCHMARK_MAIN();
