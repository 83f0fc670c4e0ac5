// Sieve's voxel segments ([B] Algorithm 2, 26-adjacency of 0.2 m voxels) against
// pcl::EuclideanClusterExtraction on the same non-ground points of the real KITTI frame (issue 5). They are
// not equivalent (docs/ground.md, voxel columns: 26-adjacency links points from a few mm up to 2 sqrt(3) r = 0.69 m apart,
// depending on where they fall in their voxels), so the test reports their agreement (adjusted Rand index) at
// several Euclidean tolerances and asserts the best one.
#include <gtest/gtest.h>

#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "core/classes.h"
#include "eval/metrics.h"
#include "ground/column_ground.h"
#include "io/cloud_io.h"
#include "support/test_support.h"

namespace sieve {
namespace {

TEST(VoxelSegmentsVsPcl, AgreeWithEuclideanClustersOnKittiNonGround) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  const PointCloud frame = io::readCloud(dataFile);
  ColumnGroundResult ground;
  segmentByColumns(frame, {}, ground);
  PointCloud objects;
  for (std::size_t i = 0; i < frame.size(); ++i)
    if (ground.classification[i] == code(PointClass::Unclassified)) objects.points.push_back(frame.points[i]);
  ColumnGroundResult ours;
  ColumnGroundParams params;
  params.noGround = true;
  segmentByColumns(objects, params, ours);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : objects.points) cloud->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  double bestAri = 0, bestTolerance = 0;
  for (double tolerance : {0.2, 0.3, 0.4, 0.5}) {
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
    extraction.setClusterTolerance(tolerance);
    extraction.setMinClusterSize(params.minSegmentPoints);
    extraction.setMaxClusterSize(100000000);
    extraction.setSearchMethod(tree);
    extraction.setInputCloud(cloud);
    std::vector<pcl::PointIndices> clusters;
    extraction.extract(clusters);
    // Both labelings over the points both put in a segment of at least min-segment-points.
    std::vector<std::uint64_t> theirs(objects.size(), 0);
    for (std::size_t c = 0; c < clusters.size(); ++c)
      for (int i : clusters[c].indices) theirs[std::size_t(i)] = c + 1;
    std::vector<std::uint64_t> a, b;
    for (std::size_t i = 0; i < objects.size(); ++i)
      if (theirs[i] && ours.segment[i]) {
        a.push_back(ours.segment[i]);
        b.push_back(theirs[i]);
      }
    const double ari = eval::adjustedRandIndex(a, b);
    std::printf("tolerance %.1f m: PCL %zu clusters, Sieve %zu segments; ARI %.4f over %zu points\n",
                tolerance, clusters.size(), ours.segments.size(), ari, a.size());
    if (ari > bestAri) {
      bestAri = ari;
      bestTolerance = tolerance;
    }
  }
  std::printf("best agreement at %.1f m: ARI %.4f\n", bestTolerance, bestAri);
  EXPECT_GE(bestAri, 0.9);
}

}  // namespace
}  // namespace sieve
