// Skipping what a problem does not need, measured: every problem file runs a few cycles, and
// every operator its pipeline says it skips was called zero times; a uniform grid holds one level;
// unused dimensions carry no ghost zones; only the fields the problem uses are allocated.
#include <gtest/gtest.h>

#include <filesystem>

#include "run_problem.hpp"
#include "strata/driver/pipeline.hpp"

using namespace strata;

namespace {
std::vector<std::string> problem_files() {
  std::vector<std::string> files;
  for (const char* group : {"hydro", "gravity"})
    for (const auto& entry : std::filesystem::directory_iterator(test::problem_path(std::string("problems/") + group)))
      if (entry.path().extension() == ".toml")
        files.push_back(std::string("problems/") + group + "/" + entry.path().filename().string());
  std::sort(files.begin(), files.end());
  return files;
}
}  // namespace

TEST(Pipeline, GivenEveryProblemFile_WhenRunForTwoCycles_ThenWhatItSkipsIsNeverCalledNorAllocated) {
  const auto files = problem_files();
  ASSERT_GE(files.size(), 30u);
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    auto sim = test::run_problem(file, {"time.max_cycles=2"}, "pipeline");
    const Pipeline pipeline = describe_pipeline(sim->params());
    for (const std::string& op : pipeline.idle) EXPECT_EQ(sim->timers().calls(op), 0) << op;
    if (sim->cycle() > 0) {
      EXPECT_GT(sim->timers().calls("hydro_sweeps"), 0);
    }
    const bool amr = sim->params().get_int("amr.max_level") > 0;
    if (!amr) {
      EXPECT_EQ(sim->num_levels(), 1);
    }
    // No ghost zones along unused dimensions, on any level.
    for (int l = 0; l < sim->num_levels(); ++l)
      for (int d = 0; d < 3; ++d)
        if (!sim->geometry().active(d)) {
          EXPECT_EQ(sim->hierarchy().level(l).ghosts()[d], 0);
        }
    // Only the fields in use: ρ, ρv (3), E, then ρe with dual energy and the problem's scalars.
    const int expected = 5 + (sim->params().get_bool("hydro.dual_energy") ? 1 : 0) +
                         static_cast<int>(sim->problem().scalars().size());
    EXPECT_EQ(sim->hierarchy().num_fields(), expected);
    // Gravity arrays exist only when gravity is on.
    if (!sim->params().get_bool("gravity.enabled")) {
      EXPECT_EQ(sim->gravity_level(0), nullptr);
    }
    if (!sim->params().get_bool("particles.enabled")) {
      EXPECT_EQ(sim->particles(), nullptr);
    }
    // The profile JSON carries the same counts.
    const std::string json = profile_json(*sim);
    for (const std::string& op : pipeline.idle) EXPECT_NE(json.find("\"" + op + "\": {\"calls\": 0,"), std::string::npos) << op;
  }
}
