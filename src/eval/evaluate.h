// `sieve evaluate ground|poses|segments`: pairs predictions with truth (single files or folders matched by
// file name), scores them with metrics.h, and reports as text or JSON.
#pragma once

#include <string>
#include <vector>

#include "metrics.h"

namespace sieve::eval {

// One scan's ground scores.
struct FrameGround {
  std::string name;           // the scan's name (its file's stem)
  BinaryConfusion confusion;  // ground is the positive class
};

// `sieve evaluate ground`: per scan and summed.
struct GroundReport {
  GroundProtocol protocol = GroundProtocol::Exact;  // the one applied (auto resolved)
  std::vector<FrameGround> frames;                  // the scans paired with truth, by name
  BinaryConfusion micro;                            // summed over frames
  std::size_t skipped = 0;                          // predicted scans without truth of the same name
};

// protocol: exact | patchworkpp | patchwork | auto (exact for simulated truth — a scene.toml beside the truth
// — and for ASPRS-classified truth; patchworkpp for other SemanticKITTI labels). Truth: .label files, or
// clouds with a classification field. Throws InputError for unusable inputs.
GroundReport evaluateGround(const std::string& predicted, const std::string& truth,
                            const std::string& protocol);
// The report as `sieve evaluate` prints it: a table, or JSON (--json).
std::string toText(const GroundReport& report);
std::string toJson(const GroundReport& report);

// `sieve evaluate poses`: two pose files (KITTI, TUM or 4 x 4, io/poses.h) of the same scans. Throws
// InputError for an unreadable file or sequences of different lengths.
PoseErrors evaluatePoseFiles(const std::string& predicted, const std::string& truth);
std::string toText(const PoseErrors& errors);  // as printed; toJson for --json
std::string toJson(const PoseErrors& errors);

// One scan's segment scores.
struct FrameSegments {
  std::string name;      // the scan's name (its file's stem)
  SegmentScores scores;  // against its truth instances
};
// `sieve evaluate segments`: per scan.
struct SegmentReport {
  std::vector<FrameSegments> frames;  // the scans paired with truth, by name
  std::size_t skipped = 0;            // predicted scans without truth of the same name
};
// minInstancePoints: see evaluateSegments (the CLI's default is the SemanticKITTI protocol's 30).
SegmentReport evaluateSegmentFiles(const std::string& predicted, const std::string& truth,
                                   std::size_t minInstancePoints);
std::string toText(const SegmentReport& report);
std::string toJson(const SegmentReport& report);

}  // namespace sieve::eval
