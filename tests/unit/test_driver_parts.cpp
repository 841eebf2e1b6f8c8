// The driver's parts apart from a run: the level clock of the W-cycle, the sweep order, and the
// output schedule (include/strata/driver/level_step.hpp, output.hpp).
#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "strata/driver/level_step.hpp"
#include "strata/driver/output.hpp"
#include "strata/driver/simulation.hpp"

namespace strata {
namespace {

TEST(LevelClock, GivenAParentStep_WhenAChildSubSteps_ThenItsFractionFollowsItInTheParentsStep) {
  LevelClock clock;
  clock.reset(1, 2.0);
  clock.add_level(2.0);
  ASSERT_EQ(clock.size(), 2u);
  EXPECT_EQ(clock.fraction(0), 1.0);
  EXPECT_EQ(clock.fraction(1), 1.0);  // the parent has not stepped yet: its step has no length
  clock.stepped(0, 3.0);               // the root's step from 2 to 3
  EXPECT_EQ(clock.steps(0), 1);
  EXPECT_EQ(clock.time(0), 2.0);  // still at the step's start until synchronised
  EXPECT_EQ(clock.step_start(0), 2.0);
  EXPECT_EQ(clock.step_end(0), 3.0);
  EXPECT_EQ(clock.fraction(1), 0.0);
  EXPECT_EQ(clock.parent_fraction(1, 2.25), 0.25);
  EXPECT_EQ(clock.parent_fraction(1, 4.0), 1.0);  // clamped
  clock.stepped(1, 2.5);
  clock.synchronised(1, 2.5);
  EXPECT_EQ(clock.fraction(1), 0.5);
  EXPECT_FALSE(clock.ends_parent_step(1, 2.5));
  EXPECT_TRUE(clock.ends_parent_step(1, 3.0));
  clock.synchronised(0, 3.0);
  EXPECT_EQ(clock.time(0), 3.0);
  EXPECT_EQ(clock.step_start(0), 3.0);
}

TEST(LevelClock, GivenAHierarchyThatGrewOrShrank_WhenFitted_ThenNewLevelsTakeTheirParentsTime) {
  LevelClock clock;
  clock.reset(2, 1.0);
  clock.set_steps(1, 7);
  clock.synchronised(1, 1.5);
  clock.fit(4);
  ASSERT_EQ(clock.size(), 4u);
  EXPECT_EQ(clock.time(2), 1.5);
  EXPECT_EQ(clock.time(3), 1.5);
  EXPECT_EQ(clock.steps(3), 0);
  clock.fit(2);
  ASSERT_EQ(clock.size(), 2u);
  EXPECT_EQ(clock.steps(1), 7);
}

TEST(SweepOrder, GivenA2DDomain_WhenTheStepIsOdd_ThenTheActiveDirectionsAreReversed) {
  Geometry g;
  g.root_dims = {8, 8, 1};
  std::array<int, 3> order{};
  ASSERT_EQ(sweep_order(g, 0, order), 2);
  EXPECT_EQ(order[0], 0);
  EXPECT_EQ(order[1], 1);
  ASSERT_EQ(sweep_order(g, 3, order), 2);
  EXPECT_EQ(order[0], 1);
  EXPECT_EQ(order[1], 0);
}

TEST(Outputs, GivenOutputTimes_WhenTheRunPassesThem_ThenEachIsUpcomingUntilPassedAndReportedOnce) {
  const Params params = load_parameters(std::string(STRATA_SOURCE_DIR) + "/problems/hydro/sod.toml",
                                        {"output.interval=5", "output.dir=/tmp/unused"});
  Outputs outputs(params, {0.2, 0.1});  // any order
  EXPECT_EQ(outputs.dir(), "/tmp/unused");
  ASSERT_TRUE(outputs.upcoming_time(0.0).has_value());
  EXPECT_EQ(*outputs.upcoming_time(0.0), 0.1);
  EXPECT_EQ(*outputs.upcoming_time(0.1), 0.2);  // not held at a time already reached
  EXPECT_FALSE(outputs.pass(0.05));
  EXPECT_TRUE(outputs.pass(0.15));
  EXPECT_FALSE(outputs.pass(0.15));
  EXPECT_EQ(*outputs.upcoming_time(0.15), 0.2);
  EXPECT_TRUE(outputs.pass(0.2));
  EXPECT_FALSE(outputs.upcoming_time(0.2).has_value());
  EXPECT_TRUE(outputs.interval_due(10));
  EXPECT_FALSE(outputs.interval_due(11));
}

}  // namespace
}  // namespace strata
