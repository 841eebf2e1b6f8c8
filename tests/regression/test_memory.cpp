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

namespace {
// The coarse cells the ghost fill of level l+1 reads, counted cell by cell from the boxes alone (not
// from the hierarchy's plans): under every ghost cell of a level-(l+1) patch that no patch of that
// level (nor a periodic image) covers, its coarse cell and the one-cell slope stencil around it,
// folded into the domain. A periodic domain and a level l covering its parent's cells (as level 0
// does) are assumed: then every such cell is an interior cell of exactly one level-l patch.
// Returns, per patch of level l, how many of its cells are read, and sets `read` (domain-indexed).
std::vector<Index> cells_read_from(const Level& coarse, const Level& fine, const IntVect& ratio, std::vector<char>& read) {
  const Box cd = coarse.domain(), fd = fine.domain();
  const auto wrap = [](Index i, Index lo, Index n) { return lo + (((i - lo) % n) + n) % n; };
  const auto flat = [&](const IntVect& c) {
    return static_cast<std::size_t>((c[0] - cd.lo[0]) + cd.length(0) * ((c[1] - cd.lo[1]) + cd.length(1) * (c[2] - cd.lo[2])));
  };
  read.assign(static_cast<std::size_t>(cd.cells()), 0);
  for (int p = 0; p < fine.num_patches(); ++p) {
    for_each_cell(fine.box(p).grown(fine.ghosts()), [&](Index i, Index j, Index k) {
      if (fine.box(p).contains(IntVect{i, j, k})) return;
      const IntVect folded{wrap(i, fd.lo[0], fd.length(0)), wrap(j, fd.lo[1], fd.length(1)), wrap(k, fd.lo[2], fd.length(2))};
      for (const Box& b : fine.boxes())
        if (b.contains(folded)) return;  // a sibling's (or an image's) cell
      const IntVect under{floor_div(i, ratio[0]), floor_div(j, ratio[1]), floor_div(k, ratio[2])};
      for (Index dz = -1; dz <= 1; ++dz)
        for (Index dy = -1; dy <= 1; ++dy)
          for (Index dx = -1; dx <= 1; ++dx)
            read[flat({wrap(under[0] + dx, cd.lo[0], cd.length(0)), wrap(under[1] + dy, cd.lo[1], cd.length(1)),
                       wrap(under[2] + dz, cd.lo[2], cd.length(2))})] = 1;
    });
  }
  std::vector<Index> per_patch(static_cast<std::size_t>(coarse.num_patches()), 0);
  for (int q = 0; q < coarse.num_patches(); ++q)
    for_each_cell(coarse.box(q), [&](Index i, Index j, Index k) { per_patch[static_cast<std::size_t>(q)] += read[flat({i, j, k})]; });
  return per_patch;
}
}  // namespace

TEST(Memory, GivenAnAmrRun_ThenTheOldStatesHoldTheCellsTheFinerFillsReadNotWholePatches) {
  // GIVEN amr_cosmology on a 16^3 root in 8^3 patches with one refined level on a static region
  // (the overdensity criteria flag nothing this early) that reaches the periodic faces, 3 root steps
  // (the regrid interval is 4: level 1 is the one the set-up built, for which every step saved
  // the root's old states, hydro and gravity, and gave them back)
  auto sim = test::run_problem("problems/cosmology/amr_cosmology.toml",
                               {"time.max_cycles=3", "domain.root_dims=[16,16,16]", "mesh.max_patch_size=8", "amr.max_level=1",
                                "amr.criteria.region.boxes=[0.05,0.2,0.3,0.6,0.55,0.95]"},
                               "memory_amr");
  const MemoryLedger& m = sim->memory();
  const Hierarchy& h = sim->hierarchy();
  ASSERT_EQ(h.num_levels(), 2);
  ASSERT_EQ(sim->cycle(), 3);
  const Level& root = h.level(0);
  const Level& fine = h.level(1);
  ASSERT_GT(root.num_patches(), 1);
  std::vector<char> read;
  const std::vector<Index> hydro_cells = cells_read_from(root, fine, h.refinement_ratio(), read);
  // THEN the old states were given back after each step (none outlives its step), and at their
  // peak (one root step's, the same level 1 at every step) they held the cells the fills read and
  // not much more. That they hold every cell a fill reads the fill itself checks (it refuses an old
  // state without them), and regression_amr's runs do that through time.
  EXPECT_EQ(m.current("hydro.old_state"), 0u);
  EXPECT_EQ(m.current("gravity.old_state"), 0u);
  std::size_t must = 0, whole = 0;
  for (int p : root.local_patches()) {
    must += static_cast<std::size_t>(hydro_cells[static_cast<std::size_t>(p)]);
    whole += static_cast<std::size_t>(root.data(p).grown().cells());
  }
  ASSERT_GT(must, 0u);
  const std::size_t bytes_per_cell = static_cast<std::size_t>(h.num_fields()) * sizeof(double);
  const double hydro_over = double(m.peak("hydro.old_state")) / double(must * bytes_per_cell);
  const double hydro_whole = double(m.peak("hydro.old_state")) / double(whole * bytes_per_cell);
  // AND the gravity old states the same way, with the gravity level's ghost width
  const Level& gfine = *sim->gravity_level(1);
  std::size_t gmust = 0;
  const std::vector<Index> gravity_cells = cells_read_from(*sim->gravity_level(0), gfine, h.refinement_ratio(), read);
  for (int p : root.local_patches()) gmust += static_cast<std::size_t>(gravity_cells[static_cast<std::size_t>(p)]);
  const std::size_t gbytes_per_cell = static_cast<std::size_t>(gfine.num_fields()) * sizeof(double);
  const double gravity_over = double(m.peak("gravity.old_state")) / double(gmust * gbytes_per_cell);
  std::printf("old states of the root (%d patches of 8^3, level 1 %lld cells): hydro %.3f times the cells its fills read "
              "(%zu), %.3f of whole patches with ghosts; gravity %.3f times the cells read (%zu)\n",
              root.num_patches(), (long long)fine.cells(), hydro_over, must, hydro_whole, gravity_over, gmust);
  // They hold at least those cells, and not much more: each patch's old state is the bounding box of
  // the cells read from it (the root covers the domain: no ghost cell of it is read). Measured 1.373 (hydro;
  // 0.125 of the whole patches with their ghost zones, which the old states were before) and 1.243
  // (gravity); limits the measured values + 10%.
  EXPECT_GE(hydro_over, 1.0);
  EXPECT_GE(gravity_over, 1.0);
  EXPECT_LE(hydro_over, 1.373 * 1.10);
  EXPECT_LE(hydro_whole, 0.125 * 1.10);
  EXPECT_LE(gravity_over, 1.243 * 1.10);
}
