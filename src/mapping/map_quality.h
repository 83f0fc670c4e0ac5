// A map scored against the truth of the scans it was built from: each map point keeps its scan (frame) and
// its index there (point), so the scans' labels give every map point its truth. Also [B]'s sharpness.
#pragma once

#include <string>
#include <vector>

#include "../core/point_cloud.h"
#include "../eval/evaluate.h"

namespace sieve {

// The SemanticKITTI label of every map point: labelsDir/NAME.label of its scan (frameNames[frame]), at its
// point index. Throws InputError naming the file when a scan's labels are missing or too short.
std::vector<std::uint32_t> mapTruthLabels(const PointCloud& map, const std::vector<std::string>& frameNames,
                                          const std::string& labelsDir);

// `sieve evaluate ground --pred MAPDIR --truth DIR`: the map's ground (classification 2) against the merged
// truth, exact protocol (simulated truth). DIR: a simulator folder (its labels/) or a folder of labels.
eval::GroundReport evaluateMapGround(const std::string& mapDir, const std::string& truthDir);

// Where a pose file is: FILE itself, or the poses.txt of a map or simulator folder.
std::string poseFileOf(const std::string& fileOrFolder);

struct Sharpness {
  std::string input;
  std::size_t points = 0, cells = 0;  // valid points; occupied cells
};
// [B]'s sharpness of maps or clouds (a map folder's map.ply, or any cloud): occupied cells of one shared grid
// of `cell` m anchored in absolute coordinates (fewer = sharper, for maps of the same scans).
std::vector<Sharpness> evaluateSharpness(const std::vector<std::string>& inputs, double cell);
std::string toText(const std::vector<Sharpness>& s, double cell);
std::string toJson(const std::vector<Sharpness>& s, double cell);

}  // namespace sieve
