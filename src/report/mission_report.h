// `sieve report MAPDIR... -o report.html` (docs/report.md): one self-contained page per mission, a section
// per map folder and the totals: inputs, frames, points, trajectory, the map picture, class counts,
// classification against the truth where present, ground and pose quality where the map was scored, timings,
// parameters and warnings; and report.json beside it.
#pragma once

#include <string>
#include <vector>

namespace sieve {

struct MissionReportFiles {
  std::string html, json;
  std::size_t maps = 0, pictures = 0;  // pictures: the map pictures and the segment thumbnails
};

// Reads every map folder (throws InputError naming one that is missing or malformed); nothing is written.
MissionReportFiles buildMissionReport(const std::vector<std::string>& mapDirs, double pictureScale);

// Writes report.html at `htmlPath` and report.json beside it (same stem), each atomically.
void writeMissionReport(const MissionReportFiles& report, const std::string& htmlPath);

}  // namespace sieve
