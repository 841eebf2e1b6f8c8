// Particles per second of the particle-mesh coupling on one rank: TSC/CIC deposit of 10^6
// particles onto a 64^3 periodic root (one 64^3 patch, or eight 32^3 tiles: the ghost fold
// between patches included), the interpolation of a 3-component field back to them, and the
// migration (assign_to_hierarchy) of the same particles.
#include <benchmark/benchmark.h>
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>
#include <memory>

#include "particle_fixtures.hpp"
#include "strata/gravity/deposit.hpp"
#include "strata/mesh/hierarchy.hpp"
#include "strata/particles/particles.hpp"

using namespace strata;
using namespace strata::gravity;

using test::uniform01;
using test::periodic_geometry;

namespace {

constexpr Index kCells = 64;
constexpr std::int64_t kParticles = 1000000;


struct Setup {
  std::unique_ptr<Hierarchy> hierarchy;
  Particles particles;
};

// Root 64^3 in tiles of `tile`, fields rho, gx, gy, gz with one ghost cell; 10^6 particles at
// random positions, assigned (so sorted by id, as after every migration). `ordered`: ids follow
// the cells (x fastest), as for particles from a lattice of initial conditions, so consecutive
// particles touch neighbouring memory; otherwise ids are in random spatial order (the worst case).
Setup make_setup(Index tile, bool ordered) {
  Geometry g;
  g.root_dims = IntVect::uniform(kCells);
  for (auto& f : g.boundary) f = {Boundary::Periodic, Boundary::Periodic};
  Setup s;
  s.hierarchy = std::make_unique<Hierarchy>(g, 2, std::vector<FieldInfo>{{"rho", -1}, {"gx", 0}, {"gy", 1}, {"gz", 2}},
                                            1, tile_box(g.root_box(), tile, 8), Comm::world());
  std::vector<std::array<double, 3>> x(static_cast<std::size_t>(kParticles));
  for (std::int64_t id = 0; id < kParticles; ++id)
    x[static_cast<std::size_t>(id)] = {uniform01(std::uint64_t(id), 0), uniform01(std::uint64_t(id), 1),
                                       uniform01(std::uint64_t(id), 2)};
  if (ordered) {
    auto key = [](const std::array<double, 3>& p) {
      const auto c = [](double v) { return std::int64_t(v * double(kCells)); };
      return (c(p[2]) * kCells + c(p[1])) * kCells + c(p[0]);
    };
    std::sort(x.begin(), x.end(), [&](const auto& a, const auto& b) { return key(a) < key(b); });
  }
  s.particles.reserve(kParticles);
  for (std::int64_t id = 0; id < kParticles; ++id) s.particles.add(id, 1.0, x[static_cast<std::size_t>(id)], {0.0, 0.0, 0.0});
  s.particles.assign_to_hierarchy(*s.hierarchy);
  Level& level = s.hierarchy->level(0);
  for (int p : level.local_patches())
    for_each_cell(level.data(p).grown(), [&](Index i, Index j, Index k) {
      for (int c = 1; c < 4; ++c) level.data(p)(c, i, j, k) = 0.01 * double(i + 2 * j + 3 * k + c);
    });
  return s;
}

void deposit_bench(benchmark::State& state) {
  Setup s = make_setup(state.range(0), state.range(2) != 0);
  const DepositKernel kernel = state.range(1) ? DepositKernel::TSC : DepositKernel::CIC;
  const DepositPlan plan(s.hierarchy->level(0), kernel);  // built once per regrid in a run
  for (auto _ : state) {
    plan.deposit(s.hierarchy->level(0), 0, s.particles);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kParticles);
  state.SetLabel(std::string(to_string(kernel)) + ", 64^3 in " + std::to_string(state.range(0)) + "^3 patches, " +
                 (state.range(2) ? "ids in cell order" : "ids in random order"));
}

void interpolate_bench(benchmark::State& state) {
  Setup s = make_setup(state.range(0), state.range(2) != 0);
  const DepositKernel kernel = state.range(1) ? DepositKernel::TSC : DepositKernel::CIC;
  std::array<std::vector<double>, 3> g;
  for (auto _ : state) {
    interpolate_acceleration(s.hierarchy->level(0), 1, s.particles, g, kernel);
    benchmark::DoNotOptimize(g[0].data());
  }
  state.SetItemsProcessed(state.iterations() * kParticles);
  state.SetLabel(std::string(to_string(kernel)) + ", 3 components, 64^3 in " + std::to_string(state.range(0)) +
                 "^3 patches, " + (state.range(2) ? "ids in cell order" : "ids in random order"));
}

void migrate_bench(benchmark::State& state) {
  Setup s = make_setup(state.range(0), state.range(2) != 0);
  for (auto _ : state) {
    s.particles.assign_to_hierarchy(*s.hierarchy);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kParticles);
  state.SetLabel("64^3 in " + std::to_string(state.range(0)) + "^3 patches, nothing moves");
}

void layouts(benchmark::internal::Benchmark* b) {
  for (int order : {0, 1})
    for (int tile : {64, 32})
      for (int kernel : {1, 0}) b->Args({tile, kernel, order});
  b->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(deposit_bench)->Apply(layouts);
BENCHMARK(interpolate_bench)->Apply(layouts);
BENCHMARK(migrate_bench)->Args({64, 0, 0})->Args({32, 0, 0})->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  MPI_Finalize();
  return 0;
}
