// Memory of a pure hydro 3D run, with the gravity, particle and cosmology code compiled in (it
// always is): the ledger of allocated bytes holds the conserved state, its ghost zones and the
// sweep's reused pencil buffers, to the byte, and nothing else; per cell that is within the hydro
// design target of issue 3 (≤ 160 bytes per cell: the state, its ghost zones and reused buffers).
#include <gtest/gtest.h>

#include "run_problem.hpp"
#include "strata/driver/pipeline.hpp"

using namespace strata;

TEST(Memory, GivenAPureHydro3DRun_ThenItAllocatesTheStateGhostsAndSweepBuffersOnlyWithinTheTarget) {
  // The 3D blast as committed: 64^3 root in one 64^3 patch (mesh.max_patch_size = 64, as the
  // 128^3 benchmark's 8 patches), PPM (4 ghost cells per side).
  auto sim = test::run_problem("problems/hydro/blast3d.toml", {"time.max_cycles=2"}, "memory");
  const MemoryLedger& m = sim->memory();
  const Level& root = sim->root();
  ASSERT_EQ(root.num_patches(), 1);
  const Index n = root.box(0).length(0), g = sim->hierarchy().ghost_width();
  ASSERT_EQ(n, 64);
  ASSERT_EQ(g, 4);
  const std::size_t cells = static_cast<std::size_t>(n * n * n);
  const std::size_t grown = static_cast<std::size_t>((n + 2 * g) * (n + 2 * g) * (n + 2 * g));
  EXPECT_EQ(m.allocated("hydro.state"), 5 * cells * sizeof(double));
  EXPECT_EQ(m.allocated("hydro.ghosts"), 5 * (grown - cells) * sizeof(double));
  EXPECT_GT(m.allocated("hydro.sweep_scratch"), 0u);
  for (const std::string& kind : memory_kinds())
    if (kind != "hydro.state" && kind != "hydro.ghosts" && kind != "hydro.sweep_scratch") {
      EXPECT_EQ(m.allocated(kind), 0u) << kind;
    }
  // Allocated once, never given back: the peak is their sum.
  const std::size_t total = m.allocated("hydro.state") + m.allocated("hydro.ghosts") + m.peak("hydro.sweep_scratch");
  EXPECT_EQ(m.peak(), total);
  const double per_cell = double(m.peak()) / double(cells);
  std::printf("pure hydro 3D, 64^3 patch, PPM: %.2f bytes per cell allocated (state 40, ghost zones %.2f, sweep buffers "
              "%.3f); target <= 160\n",
              per_cell, double(m.allocated("hydro.ghosts")) / double(cells), double(m.peak("hydro.sweep_scratch")) / double(cells));
  EXPECT_LE(per_cell, 160.0);
  EXPECT_LE(per_cell, 57.00 * 1.03);  // measured 57.00: a new per-cell buffer shows here before the target
}
