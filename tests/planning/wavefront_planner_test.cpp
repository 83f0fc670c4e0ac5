// The wave-front planner on hand-made grids: the way through a gap, exact lengths, no corner cutting,
// unreachable goals skipped, goals outside refused.
#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "planning/wavefront_planner.h"

namespace sieve {
namespace {

// 20 x 20 cells of 1 m, lower-left at (0, 0), all free.
PlanGrid openGrid() {
  PlanGrid g;
  g.width = g.height = 20;
  g.cell = 1;
  g.free.assign(400, 1);
  return g;
}

void block(PlanGrid& g, int col, int rowFromBottom) {
  g.free[std::size_t(g.height - 1 - rowFromBottom) * std::size_t(g.width) + std::size_t(col)] = 0;
}

bool isFree(const PlanGrid& g, double x, double y) {
  const int col = int(std::floor(x)), row = g.height - 1 - int(std::floor(y));
  return g.free[std::size_t(row) * std::size_t(g.width) + std::size_t(col)] != 0;
}

TEST(WavefrontPlanner, AStraightRunIsAsLongAsTheDistance) {
  const PlanGrid g = openGrid();
  const Plan p = planThroughGoals(g, {2.5, 10.5}, {{17.5, 10.5}}, "goals.csv");
  ASSERT_EQ(p.legs.size(), 1u);
  EXPECT_TRUE(p.legs[0].reached);
  EXPECT_DOUBLE_EQ(p.length, 15.0);
  EXPECT_DOUBLE_EQ(p.path.back()[0], 17.5);
  EXPECT_DOUBLE_EQ(p.path.back()[1], 10.5);
  // A diagonal: 5 cells across and up cost 5 sqrt 2.
  EXPECT_NEAR(planThroughGoals(g, {2.5, 2.5}, {{7.5, 7.5}}, "goals.csv").length, 5 * std::sqrt(2.0), 1e-9);
}

TEST(WavefrontPlanner, AWallIsPassedThroughItsGapWithoutCuttingCorners) {
  PlanGrid g = openGrid();
  for (int y = 2; y < 20; ++y) block(g, 10, y);  // a wall at x = 10 with a gap at the bottom (y < 2)
  const Plan p = planThroughGoals(g, {2.5, 10.5}, {{17.5, 10.5}}, "goals.csv");
  ASSERT_TRUE(p.legs[0].reached);
  EXPECT_GT(p.length, 2 * std::hypot(7.0, 8.5));  // at least down to the gap's corner and back up
  bool throughGap = false;
  for (std::size_t k = 0; k < p.path.size(); ++k) {
    EXPECT_TRUE(isFree(g, p.path[k][0], p.path[k][1])) << k;
    if (std::floor(p.path[k][0]) == 10) throughGap = p.path[k][1] < 2;
    if (k > 0) {  // a diagonal step never slips between two blocked cells
      const double dx = p.path[k][0] - p.path[k - 1][0], dy = p.path[k][1] - p.path[k - 1][1];
      if (dx != 0 && dy != 0) {
        EXPECT_TRUE(isFree(g, p.path[k - 1][0] + dx, p.path[k - 1][1]));
        EXPECT_TRUE(isFree(g, p.path[k - 1][0], p.path[k - 1][1] + dy));
      }
    }
  }
  EXPECT_TRUE(throughGap);
}

TEST(WavefrontPlanner, AnUnreachableGoalIsSkippedAndTheNextPlannedFromWhereTheRobotIs) {
  PlanGrid g = openGrid();
  for (int x = 14; x <= 18; ++x)
    for (int y = 14; y <= 18; ++y)
      if (x == 14 || x == 18 || y == 14 || y == 18) block(g, x, y);  // a closed box around (16.5, 16.5)
  const Plan p = planThroughGoals(g, {2.5, 2.5}, {{5.5, 2.5}, {16.5, 16.5}, {5.5, 6.5}}, "goals.csv");
  ASSERT_EQ(p.legs.size(), 3u);
  EXPECT_TRUE(p.legs[0].reached);
  EXPECT_FALSE(p.legs[1].reached);
  EXPECT_TRUE(p.legs[2].reached);
  EXPECT_DOUBLE_EQ(p.legs[2].length, 4.0);  // from the first goal, not from inside the box
  EXPECT_DOUBLE_EQ(p.length, 7.0);
  EXPECT_THROW(planThroughGoals(g, {2.5, 2.5}, {{25.0, 2.5}}, "goals.csv"), InputError);
  EXPECT_THROW(planThroughGoals(g, {-1.0, 2.5}, {{5.5, 2.5}}, "goals.csv"), InputError);
}

}  // namespace
}  // namespace sieve
