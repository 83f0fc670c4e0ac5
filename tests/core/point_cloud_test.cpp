#include <gtest/gtest.h>

#include "core/point_cloud.h"

TEST(PointCloud, CountsInvalidAndPadding) {
  sieve::PointCloud cloud;
  cloud.points = {{1, 2, 3}, {0, 0, 0}, {NAN, 0, 1}};
  auto counts = sieve::countPoints(cloud);
  EXPECT_EQ(counts.valid, 1u);
  EXPECT_EQ(counts.padding, 1u);
  EXPECT_EQ(counts.nonFinite, 1u);
}
