// Sieve's airborne ground (voxel columns + surface test, configs/als.toml) side by side with the cloth
// simulation filter (bench/peers, written from Zhang et al. 2016) on the same points: the real Megaplot tile,
// its warp onto hills, and simulated forest-hills tiles the parameters were not chosen on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>

#include "eval/metrics.h"
#include "ground/column_ground.h"
#include "io/cloud_io.h"
#include "peers/cloth_simulation_filter.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"
#include "support/test_support.h"

namespace sieve {
namespace {

// The best of DISABLED_MegaplotParameterGrid on Megaplot: total error 1.80 % (data/README.md's best-tuned
// CSF: 2.40 %). At a 0.5 m cloth this implementation scores 7.7-27 % on Megaplot where the reference CSF's
// defaults score 4.05 %: it departs from the reference at fine cloths, so only the tuned peer is compared.
constexpr double kTunedResolution = 2.0, kTunedThreshold = 0.1;
constexpr int kTunedRigidness = 2;
constexpr bool kTunedSmoothing = false;

eval::BinaryConfusion scoreSieve(const PointCloud& cloud, const std::vector<eval::GroundTruth>& truth) {
  ColumnGroundResult r;
  segmentByColumns(cloud, test::airborneColumnParams(), r);
  std::vector<bool> predicted(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) predicted[i] = r.classification[i] == 2;
  return eval::scoreGround(predicted, truth);
}

eval::BinaryConfusion scoreCloth(const PointCloud& cloud, const std::vector<eval::GroundTruth>& truth,
                                 const peers::ClothParams& params) {
  const auto r = peers::clothSimulationFilter(cloud, params);
  std::vector<bool> predicted(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) predicted[i] = r.ground[i] != 0;
  return eval::scoreGround(predicted, truth);
}

// The peer works: a flat tile with a 2 m bush 1 m tall: the ground is ground, the bush is not.
TEST(ClothPeer, FlatTileWithABush) {
  PointCloud tile;
  std::vector<eval::GroundTruth> truth;
  for (double x = 0.1; x < 20; x += 0.3)
    for (double y = 0.1; y < 20; y += 0.3) {
      const bool bush = std::hypot(x - 10, y - 10) < 1.0;
      tile.points.push_back({float(x), float(y), float(bush ? 1.0 : 0.0)});
      truth.push_back(bush ? eval::GroundTruth::NonGround : eval::GroundTruth::Ground);
    }
  const auto c = scoreCloth(tile, truth, {});
  EXPECT_GT(c.f1(), 0.99);
  EXPECT_GT(c.precision(), 0.99);
}

PointCloud forestHills(std::uint64_t seed, std::vector<eval::GroundTruth>& truth) {
  auto als = test::forestHillsTile(seed);
  truth = eval::groundTruthFromClasses(als.truthClass);
  return std::move(als.cloud);
}

// A grid of CSF parameters (the "best of a parameter grid" of data/README.md): the best total error over
// cloth 0.5 / 1 / 2 m, rigidness 1-3, class threshold 0.1-0.5 m, slope smoothing off / on.
struct GridBest {
  double totalError = 1;
  peers::ClothParams params;
};
GridBest clothGridBest(const PointCloud& cloud, const std::vector<eval::GroundTruth>& truth, bool print) {
  GridBest best;
  for (double res : {0.5, 1.0, 2.0})
    for (int rigidness : {1, 2, 3})
      for (double threshold : {0.1, 0.2, 0.3, 0.5})
        for (bool smoothing : {false, true}) {
          peers::ClothParams p;
          p.clothResolution = res;
          p.rigidness = rigidness;
          p.classThreshold = threshold;
          p.slopeSmoothing = smoothing;
          const auto c = scoreCloth(cloud, truth, p);
          if (print)
            std::printf("res %.1f rigidness %d threshold %.1f smoothing %d: total error %.4f kappa %.4f\n",
                        res, rigidness, threshold, int(smoothing), c.totalError(), c.kappa());
          if (c.totalError() < best.totalError) best = {c.totalError(), p};
        }
  return best;
}

// The grid on Megaplot, printed; run with --gtest_also_run_disabled_tests. Its best row is the tuned peer of
// the tests below.
TEST(ClothPeer, DISABLED_MegaplotParameterGrid) {
  SIEVE_REQUIRE_DATA("als/Megaplot.las");
  const PointCloud tile = io::readCloud(dataFile);
  const auto best = clothGridBest(tile, eval::groundTruthFromClasses(tile.classification), true);
  std::printf("best: total error %.4f\n", best.totalError);
}

// CSF tuned on each tile itself (the best of the grid there) against Sieve's one airborne parameter set,
// printed (slow: the grid on four tiles); run with --gtest_also_run_disabled_tests.
TEST(ClothPeer, DISABLED_SieveAgainstClothTunedPerTile) {
  std::vector<std::pair<std::string, PointCloud>> tiles;
  std::vector<std::vector<eval::GroundTruth>> truths;
  for (std::uint64_t seed : {36u, 37u}) {
    truths.emplace_back();
    tiles.emplace_back("forest-hills seed " + std::to_string(seed), forestHills(seed, truths.back()));
  }
  SIEVE_REQUIRE_DATA("als/Megaplot.las");
  PointCloud warped = io::readCloud(dataFile);
  truths.push_back(eval::groundTruthFromClasses(warped.classification));
  test::warpOntoHills(warped);
  tiles.emplace_back("Megaplot on hills", std::move(warped));
  for (std::size_t k = 0; k < tiles.size(); ++k) {
    const auto ours = scoreSieve(tiles[k].second, truths[k]);
    const auto best = clothGridBest(tiles[k].second, truths[k], false);
    std::printf(
        "%-20s total error: Sieve %.4f, CSF tuned on this tile %.4f (cloth %.1f m, rigidness %d, "
        "threshold %.1f m, smoothing %d)\n",
        tiles[k].first.c_str(), ours.totalError(), best.totalError, best.params.clothResolution,
        best.params.rigidness, best.params.classThreshold, int(best.params.slopeSmoothing));
  }
}

// Steeper hills of our own: Megaplot warped to 19-51 deg at the steepest (six warps; when the data are there)
// and two forest-hills tiles warped further to 39 deg.
struct Tile {
  std::string name;
  PointCloud cloud;
  std::vector<eval::GroundTruth> truth;
};
std::vector<Tile> steepTiles() {
  struct Warp {
    double amplitude, wavelength, tilt, phase;
  };
  std::vector<Tile> tiles;
  const std::string megaplot = test::dataDir() + "/als/Megaplot.las";
  if (!test::dataDir().empty() && std::filesystem::exists(megaplot)) {
    const PointCloud flat = io::readCloud(megaplot);
    for (const Warp w : {Warp{1.5, 90, 0.25, 0}, Warp{4, 60, 0.2, 0.5}, Warp{6, 60, 0.25, 1.0},
                         Warp{8, 55, 0.3, 2.0}, Warp{10, 60, 0.2, 3.0}, Warp{6, 35, 0.1, 0.3}}) {
      Tile t{"", flat, eval::groundTruthFromClasses(flat.classification)};
      const double steepest = test::warpOntoSteepHills(t.cloud, w.amplitude, w.wavelength, w.tilt, w.phase);
      char name[64];
      std::snprintf(name, sizeof name, "Megaplot %.1f m / %.0f m waves, %.0f deg", w.amplitude, w.wavelength,
                    steepest);
      t.name = name;
      tiles.push_back(std::move(t));
    }
  }
  for (std::uint64_t seed : {36u, 37u}) {
    Tile t;
    t.cloud = forestHills(seed, t.truth);
    const double steepest = test::warpOntoSteepHills(t.cloud, 5, 50, 0.2, double(seed));
    t.name =
        "forest-hills " + std::to_string(seed) + ", " + std::to_string(int(std::lround(steepest))) + " deg";
    tiles.push_back(std::move(t));
  }
  return tiles;
}

// Sieve's one airborne set against CSF tuned on each steep tile (the grid above), printed; run with
// --gtest_also_run_disabled_tests (about 3 minutes). Its figures are the bar of the next test.
TEST(ClothPeer, DISABLED_SteepWarpsAgainstClothTunedPerTile) {
  for (const Tile& t : steepTiles()) {
    const auto ours = scoreSieve(t.cloud, t.truth);
    const auto best = clothGridBest(t.cloud, t.truth, false);
    std::printf("%-38s total error: Sieve %.4f, CSF tuned on this tile %.4f\n", t.name.c_str(),
                ours.totalError(), best.totalError);
  }
}

// The airborne preset (densification) beats the cloth tuned on each steep tile itself. The cloth's figures
// were measured by the grid above (the best of 72 settings on each tile); Sieve's, one default set: Megaplot
// 19 / 31 / 40 / 49 / 51 / 49 deg (35 m waves) 2.19 / 3.85 / 4.43 / 4.79 / 4.87 / 5.18 % (the voxel columns
// alone: 3.95 / 4.96 / 5.74 / 7.33 / 6.47 / 8.79 %), forest-hills 0.39 / 0.23 % (columns 1.05 / 0.66 %).
TEST(ClothPeer, AirbornePresetBeatsTheClothTunedOnEachSteepTile) {
  const std::vector<std::pair<std::string, double>> tunedCloth = {
      {"Megaplot 1.5 m / 90 m waves, 19 deg", 0.0379},
      {"Megaplot 4.0 m / 60 m waves, 31 deg", 0.0423},
      {"Megaplot 6.0 m / 60 m waves, 40 deg", 0.0459},
      {"Megaplot 8.0 m / 55 m waves, 49 deg", 0.0547},
      {"Megaplot 10.0 m / 60 m waves, 51 deg", 0.0541},
      {"Megaplot 6.0 m / 35 m waves, 49 deg", 0.0616},
      {"forest-hills 36, 39 deg", 0.0054},
      {"forest-hills 37, 39 deg", 0.0028}};
  std::vector<Tile> tiles = steepTiles();
#ifdef SIEVE_SHORT_QUALITY_TESTS
  // The short-wave Megaplot warp and the forest-hills tiles.
  if (tiles.size() > 3) tiles.erase(tiles.begin(), tiles.end() - 3);
#endif
  for (const Tile& t : tiles) {
    const auto bar =
        std::find_if(tunedCloth.begin(), tunedCloth.end(), [&](const auto& c) { return c.first == t.name; });
    ASSERT_NE(bar, tunedCloth.end()) << t.name;
    const auto ours = scoreSieve(t.cloud, t.truth);
    std::printf("%-38s total error: Sieve %.4f, CSF tuned on this tile %.4f\n", t.name.c_str(),
                ours.totalError(), bar->second);
    EXPECT_LT(ours.totalError(), bar->second) << t.name;
  }
}

// The same points through both: Megaplot (the CSF parameters are the best of the grid above on it, and
// Sieve's surface parameters were chosen on it too: not held out), Megaplot warped onto hills, and two
// simulated forest-hills tiles (seeds neither was tuned on).
TEST(ClothPeer, SieveAgainstTunedCloth) {
  peers::ClothParams tuned;  // the grid's best on Megaplot
  tuned.clothResolution = kTunedResolution;
  tuned.rigidness = kTunedRigidness;
  tuned.classThreshold = kTunedThreshold;
  tuned.slopeSmoothing = kTunedSmoothing;
  struct Case {
    std::string name;
    bool heldOut;
    PointCloud cloud;
    std::vector<eval::GroundTruth> truth;
  };
  std::vector<Case> cases;
  for (std::uint64_t seed : {36u, 37u}) {
    Case c{"forest-hills seed " + std::to_string(seed), true, {}, {}};
    c.cloud = forestHills(seed, c.truth);
    cases.push_back(std::move(c));
  }
  const std::string megaplot = test::dataDir() + "/als/Megaplot.las";
  const bool haveTile = !test::dataDir().empty() && std::filesystem::exists(megaplot);
  if (haveTile) {
    Case flat{"Megaplot", false, io::readCloud(megaplot), {}};
    flat.truth = eval::groundTruthFromClasses(flat.cloud.classification);
    Case warped{"Megaplot on hills", true, flat.cloud, flat.truth};
    test::warpOntoHills(warped.cloud);
    cases.push_back(std::move(flat));
    cases.push_back(std::move(warped));
  }
  for (const auto& c : cases) {
    const auto ours = scoreSieve(c.cloud, c.truth), cloth = scoreCloth(c.cloud, c.truth, tuned);
    std::printf("%-20s total error / kappa: Sieve %.4f / %.3f, CSF tuned on Megaplot %.4f / %.3f\n",
                c.name.c_str(), ours.totalError(), ours.kappa(), cloth.totalError(), cloth.kappa());
    // Measured (densification): forest-hills 0.10 % and 0.09 % / 21 %, Megaplot on hills 2.19 % / 6.83 %, on
    // Megaplot itself 1.11 % against the cloth tuned on it, 1.80 % (the voxel columns: 0.12, 0.12, 3.67, 1.85 %).
    EXPECT_LT(ours.totalError(), cloth.totalError()) << c.name;
  }
}

}  // namespace
}  // namespace sieve
