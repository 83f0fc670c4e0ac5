// Issue 23's degenerate-input table, end to end through the real binary: valid but degenerate clouds (no
// point, one point, 1,000 copies of one point, NaN and Inf among valid points, coordinates of 10^7 m) through
// every subcommand. Each gives its trivial, correct result with exit 0: every point accounted for, invalid
// points kept as invalid, and the far cloud segmented exactly as the same cloud near the origin. The map of
// no valid point is "not one usable scan" (exit 2, README "Exit status"). The table it prints is
// docs/hardening.md's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/cloud_io.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

namespace fs = std::filesystem;
using test::runSieve;

struct Degenerate {
  std::string name, file;
  std::size_t points = 0, valid = 0;
  std::string start, goal;  // a plan's start (a static cloud has no sensor position) and goal in its map
};

void writePly(const std::string& path, const std::vector<Point3f>& points) {
  PointCloud cloud;
  cloud.points = points;
  cloud.intensity.assign(points.size(), 0.0f);
  io::writeCloud(cloud, path);
}

// A flat 40 m square of ground (2,000 points, 1 cm of noise) and a 2 m box standing on it.
std::vector<Point3f> groundAndBox() {
  std::vector<Point3f> points;
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) / double(1ull << 53);
  };
  for (int k = 0; k < 2000; ++k)
    points.push_back(
        {float(-20 + 40 * uniform()), float(-20 + 40 * uniform()), float(-1.7 + 0.01 * uniform())});
  for (int k = 0; k < 800; ++k)
    points.push_back({float(2 + 2 * uniform()), float(2 + 2 * uniform()), float(-1.7 + 2.2 * uniform())});
  return points;
}

std::vector<Degenerate> degenerateClouds(const test::ScratchDir& dir) {
  std::vector<Degenerate> inputs;
  writePly(dir.path("zero.ply"), {});
  inputs.push_back({"0 points", dir.path("zero.ply"), 0, 0, "0 0", "0,0"});
  writePly(dir.path("one.ply"), {{5, 3, -1.7f}});
  inputs.push_back({"1 point", dir.path("one.ply"), 1, 1, "5 3", "5,3"});
  writePly(dir.path("same.ply"), std::vector<Point3f>(1000, Point3f{5, 3, -1.7f}));
  inputs.push_back({"1,000 identical points", dir.path("same.ply"), 1000, 1000, "5 3", "5,3"});
  std::vector<Point3f> withBad = groundAndBox();
  const float nan = std::nanf(""), inf = INFINITY;
  for (int k = 0; k < 50; ++k)
    for (const Point3f& p :
         {Point3f{nan, 0, 0}, Point3f{inf, 1, 1}, Point3f{0, -inf, 0}, Point3f{nan, nan, nan}})
      withBad.push_back(p);
  writePly(dir.path("nan.ply"), withBad);
  inputs.push_back(
      {"NaN and Inf among 2,800 valid points", dir.path("nan.ply"), 3000, 2800, "0 0", "10,-10"});
  // The same scene near the origin and 10^7 m away (ASCII at millimetres, as survey exports are).
  std::string near, far;
  char line[128];
  for (const Point3f& p : groundAndBox()) {
    std::snprintf(line, sizeof line, "%.3f %.3f %.3f\n", p.x, p.y, p.z);
    near += line;
    std::snprintf(line, sizeof line, "%.3f %.3f %.3f\n", p.x + 1e7, p.y + 1e7, p.z + 100.0);
    far += line;
  }
  test::writeBytes(dir.path("near.xyz"), near);
  test::writeBytes(dir.path("far.xyz"), far);
  inputs.push_back(
      {"coordinates of 10^7 m", dir.path("far.xyz"), 2800, 2800, "10000000 10000000", "10000010,9999990"});
  return inputs;
}

// The numbers of `sieve info`'s "points:" line: total and valid.
std::pair<long, long> infoPoints(const std::string& out) {
  const auto at = out.find("points:");
  long total = -1, valid = -1;
  if (at != std::string::npos) std::sscanf(out.c_str() + at, "points: %ld (valid %ld", &total, &valid);
  return {total, valid};
}

std::vector<std::uint8_t> classesOf(const std::string& path) {
  return io::readCloud(path).classification;
}

TEST(DegenerateInputTable, EverySubcommandGivesTheTrivialResultOfADegenerateCloud) {
  test::ScratchDir dir;
  std::map<std::string, std::map<std::string, std::string>> table;
  const std::vector<std::string> columns = {"info", "convert",  "ground", "segment", "evaluate ground",
                                            "map",  "classify", "export", "plan",    "report"};
  for (const Degenerate& in : degenerateClouds(dir)) {
    auto& row = table[in.name];
    const std::string stem = dir.path(fs::path(in.file).stem().string());
    auto cell = [&](const std::string& column, bool ok, const std::string& what) {
      EXPECT_TRUE(ok) << in.name << ": " << column << ": " << what;
      row[column] = ok ? what : "FAILED: " + what;
    };
    const auto info = runSieve("info " + in.file);
    const auto [total, valid] = infoPoints(info.out);
    cell("info", info.status == 0 && total == long(in.points) && valid == long(in.valid),
         "0, " + std::to_string(total) + " points, " + std::to_string(valid) + " valid");
    const auto convert = runSieve("-q convert " + in.file + " " + stem + "_convert.pcd");
    cell("convert", convert.status == 0 && io::readCloud(stem + "_convert.pcd").size() == in.points,
         "0, " + std::to_string(in.points) + " points out");
    const auto ground = runSieve("-q ground " + in.file + " -o " + stem + "_ground.ply");
    std::size_t groundPoints = 0, invalid = 0, outPoints = 0;
    if (ground.status == 0) {
      const auto classes = classesOf(stem + "_ground.ply");
      outPoints = classes.size();
      for (std::uint8_t c : classes) groundPoints += c == 2, invalid += c == 7;
    }
    // Every invalid point stays, as invalid; a lone point, identical points and a flat square are ground (and
    // the box's foot within 0.3 m of it: at most 800 * 0.3 / 2.2 points).
    constexpr std::size_t kBoxFoot = 110;
    const std::size_t expectedGround = in.valid >= 2800 ? 2000 : in.valid;
    cell("ground",
         ground.status == 0 && outPoints == in.points && invalid == in.points - in.valid &&
             groundPoints >= expectedGround && groundPoints <= expectedGround + kBoxFoot,
         "0, " + std::to_string(groundPoints) + " ground, " + std::to_string(invalid) + " invalid");
    const auto segment = runSieve("-q segment " + in.file + " -o " + stem + "_segment.ply");
    cell("segment", segment.status == 0 && io::readCloud(stem + "_segment.ply").size() == in.points,
         "0, " + std::to_string(in.points) + " points out");
    const auto evaluate =
        runSieve("evaluate ground --json --pred " + stem + "_ground.ply --truth " + stem + "_ground.ply");
    const double f1 = evaluate.status == 0 ? test::jsonNumber(evaluate.out, "f1") : -2;
    cell("evaluate ground", evaluate.status == 0 && (in.valid == 0 || f1 == 1.0),
         "0, F1 " + std::string(in.valid == 0 ? "of nothing" : std::to_string(f1).substr(0, 4)));
    const std::string map = stem + "_map";
    const auto mapRun = runSieve("-q map " + in.file + " -o " + map);
    if (in.valid == 0) {
      const bool refused = mapRun.status == 2 &&
                           mapRun.err.find("not one usable scan") != std::string::npos && !fs::exists(map) &&
                           !fs::exists(map + ".partial");
      row["map"] = refused ? "2: not one usable scan (§7)" : "FAILED";
      EXPECT_TRUE(refused) << mapRun.err;
      continue;
    }
    const std::size_t mapPoints = mapRun.status == 0 ? io::readCloud(map + "/map.ply").size() : 0;
    cell("map", mapRun.status == 0 && mapPoints > 0 && mapPoints <= in.valid,
         "0, " + std::to_string(mapPoints) + " map points");
    const auto classify = runSieve("-q classify " + map + " -o " + stem + "_classify");
    cell("classify", classify.status == 0, "0");
    const auto exported = runSieve("-q export " + map + " --to all -o " + stem + "_export");
    const std::size_t exportedPoints =
        exported.status == 0 ? io::readCloud(stem + "_export/map.las").size() : 0;
    cell("export", exported.status == 0 && exportedPoints == mapPoints,
         "0, " + std::to_string(exportedPoints) + " LAS points");
    test::writeBytes(stem + "_goals.csv", in.goal + "\n");
    const auto plan = runSieve("-q plan " + map + " --start " + in.start + " --goals " + stem +
                               "_goals.csv -o " + stem + "_plan");
    const std::string planCsv = plan.status == 0 ? test::readBytes(stem + "_plan/plan.csv") : "";
    const auto planRows = std::count(planCsv.begin(), planCsv.end(), '\n') - 1;
    cell("plan", plan.status == 0 && planRows >= 1, "0, " + std::to_string(planRows) + " path points");
    const auto report = runSieve("-q report " + map + " -o " + stem + "_report.html");
    cell("report", report.status == 0 && fs::exists(stem + "_report.html"), "0");
  }
  // 10^7 m away, the scene is segmented exactly as near the origin.
  ASSERT_EQ(runSieve("-q segment " + dir.path("near.xyz") + " -o " + dir.path("near_segment.ply")).status, 0);
  const PointCloud near = io::readCloud(dir.path("near_segment.ply")),
                   far = io::readCloud(dir.path("far_segment.ply"));
  ASSERT_EQ(near.size(), far.size());
  std::size_t classDiffers = 0, segmentDiffers = 0;
  for (std::size_t i = 0; i < near.size(); ++i) {
    classDiffers += near.classification[i] != far.classification[i];
    segmentDiffers += near.segment[i] != far.segment[i];
  }
  // The float coordinates relative to each cloud's origin round apart in their last bit, which flips the odd
  // point lying exactly on a voxel boundary (millimetre data: 1 in 100 per axis on a 0.1 m grid). Measured:
  // 1 class and 2 segment ids of 2,800.
  EXPECT_LE(classDiffers, near.size() / 200);
  EXPECT_LE(segmentDiffers, near.size() / 200);
  table["coordinates of 10^7 m"]["segment"] += "; as near the origin but " + std::to_string(classDiffers) +
                                               " classes, " + std::to_string(segmentDiffers) + " segment ids";
  std::printf("| input |");
  for (const auto& c : columns) std::printf(" %s |", c.c_str());
  std::printf("\n|---|");
  for (std::size_t k = 0; k < columns.size(); ++k) std::printf("---|");
  std::printf("\n");
  for (const auto& [name, cells] : table) {
    std::printf("| %s |", name.c_str());
    for (const auto& c : columns) {
      auto it = cells.find(c);
      std::printf(" %s |", it == cells.end() ? "" : it->second.c_str());
    }
    std::printf("\n");
  }
}

}  // namespace
}  // namespace sieve
