// `sieve evaluate ground|poses|segments`: pairs predictions with truth (single files or folders matched by
// file name), scores them with metrics.h, and reports as text or JSON.
#pragma once

#include <string>
#include <vector>

#include "metrics.h"

namespace sieve::eval {

struct FrameGround {
  std::string name;
  BinaryConfusion confusion;
};

struct GroundReport {
  GroundProtocol protocol = GroundProtocol::Exact;
  std::vector<FrameGround> frames;
  BinaryConfusion micro;  // summed over frames
  std::size_t skipped = 0;
};

// protocol: exact | patchworkpp | patchwork | auto (exact for simulated truth — a scene.toml beside the truth
// — and for ASPRS-classified truth; patchworkpp for other SemanticKITTI labels). Truth: .label files, or
// clouds with a classification field. Throws InputError for unusable inputs.
GroundReport evaluateGround(const std::string& predicted, const std::string& truth,
                            const std::string& protocol);
std::string toText(const GroundReport& report);
std::string toJson(const GroundReport& report);

PoseErrors evaluatePoseFiles(const std::string& predicted, const std::string& truth);
std::string toText(const PoseErrors& errors);
std::string toJson(const PoseErrors& errors);

struct FrameSegments {
  std::string name;
  SegmentScores scores;
};
struct SegmentReport {
  std::vector<FrameSegments> frames;
  std::size_t skipped = 0;
};
// minInstancePoints: see evaluateSegments (the CLI's default is the SemanticKITTI protocol's 30).
SegmentReport evaluateSegmentFiles(const std::string& predicted, const std::string& truth,
                                   std::size_t minInstancePoints);
std::string toText(const SegmentReport& report);
std::string toJson(const SegmentReport& report);

}  // namespace sieve::eval
