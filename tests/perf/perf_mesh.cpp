// Cost of the limited conservative prolongation (the fine ghost fill from the parent and the fill
// of a new level's cells): fine cells filled per second, for a refined patch's ghost slabs and for
// a whole patch, 3D, ratio 2, six fields (no MPI, no I/O). And the cost of the replicated
// hierarchy's plans against the number of patches (`hierarchy_plans`): one rank of a run on 4096
// ranks, which holds every box but the data of its share only.
#include <benchmark/benchmark.h>

#include <malloc.h>
#include <mpi.h>

#include <cmath>
#include <vector>

#include "strata/mesh/interlevel.hpp"
#include "strata/mesh/level.hpp"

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

// A periodic 3D root grid of n³ cells in patches of 16³ and, refined by 2, a level over its central
// half per dimension, also in patches of 16³; patches dealt round-robin to 4096 ranks, of which
// this process is rank 0. Times the level's ghost-exchange plan (in the Level constructor) and the
// flux register's interface, the two plans every regrid rebuilds; reports the patches.
void hierarchy_plans(benchmark::State& state) {
  const Index n = state.range(0);
  Geometry g;
  g.root_dims = {n, n, n};
  for (auto& face : g.boundary) face = {Boundary::Periodic, Boundary::Periodic};
  const std::vector<FieldInfo> fields{{"density", -1}};
  const auto owners = [](std::size_t count) {
    std::vector<int> o(count);
    for (std::size_t p = 0; p < count; ++p) o[p] = p % 4096 == 0 ? 0 : 1 + int(p % 4095);
    return o;
  };
  const std::vector<Box> root = tile_box(g.root_box(), 16, 16);
  const Box centre{{n / 2, n / 2, n / 2}, {3 * n / 2 - 1, 3 * n / 2 - 1, 3 * n / 2 - 1}};  // level-1 index space
  const std::vector<Box> fine = tile_box(centre, 16, 16);
  const Comm comm = Comm::world();
  for (auto _ : state) {
    const Level coarse(g, 0, {1, 1, 1}, root, owners(root.size()), g.ghosts(4), fields, comm);
    const Level refined(g, 1, {2, 2, 2}, fine, owners(fine.size()), g.ghosts(4), fields, comm);
    const FluxRegister reg(coarse, refined, 1);
    benchmark::DoNotOptimize(reg.num_faces());
  }
  state.counters["root_patches"] = double(root.size());
  state.counters["fine_patches"] = double(fine.size());
  // Heap bytes the root level holds per patch (its boxes, owners, index and this rank's plan; the
  // data of its own 1/4096 share subtracted), from glibc's allocator statistics.
  const auto heap = [] { return static_cast<double>(mallinfo2().uordblks); };
  const double before = heap();
  {
    const Level coarse(g, 0, {1, 1, 1}, root, owners(root.size()), g.ghosts(4), fields, comm);
    state.counters["metadata_bytes_per_patch"] =
        (heap() - before - double(coarse.local_bytes())) / double(root.size());
  }
}

}  // namespace

BENCHMARK(hierarchy_plans)->Arg(64)->Arg(128)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond);
BENCHMARK(prolong_ghosts)->Arg(8)->Arg(16)->Arg(32);
BENCHMARK(prolong_patch)->Arg(8)->Arg(16)->Arg(32);
int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);  // the levels' communicator (one rank: the others are only owners' numbers)
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  MPI_Finalize();
  return 0;
}
