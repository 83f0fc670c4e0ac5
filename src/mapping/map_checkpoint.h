// The checkpoint of a map build (docs/map_folder.md, "Resuming"): one record per scan, written as the scan
// leaves the ordered part of the pipeline, so that a run killed at any point resumes where it stopped. A
// record holds what is costly to redo and what makes the replay exact: the scan's segmentation and its
// registration result in the map's inside frame, bit for bit. Replaying a record re-reads the scan and
// rebuilds every state that follows from it (local map, motion model, accumulated map) without segmenting
// or registering it again, so the resumed map is byte-identical to an uninterrupted one.
#pragma once

#include <cstdint>
#include <string>

#include "../ground/column_ground.h"
#include "../registration/scan_registration.h"

namespace sieve {

struct MapCheckpointOptions {
  std::string folder;   // where the records go (sieve map: MAPDIR.partial/checkpoint); empty: no checkpoint
  bool resume = false;  // replay the records found there instead of starting over
  // What else decides the map besides MapParams and the sensor preset (sieve map: its effective options and
  // input files); records made under another key are not replayed.
  std::string runKey;
};

// One scan's record.
struct FrameCheckpoint {
  std::uint64_t pointsHash = 0, pointCount = 0;  // of the scan as read: a replayed scan must match
  bool skipped = false;                          // left out (nothing else recorded)
  bool usedRangeGround = false;
  ColumnGroundResult segmentation;  // classification, segment and segments (not the statistics)
  FrameRegistration registration;   // as registration returned it (the map's inside frame)
};

class MapCheckpoint {
 public:
  // Fresh start: the folder is emptied and the key written. Resume: the records found under the same key
  // are replayed (none found: a fresh start); a folder of another key throws UsageError (nothing removed).
  MapCheckpoint(const MapCheckpointOptions& options, const std::string& mapKey);

  bool enabled() const { return !folder_.empty(); }
  std::size_t recorded() const { return recorded_; }  // records replayable, scans 0 .. recorded() - 1
  // Reads record `frame` (< recorded()); throws InputError for a damaged one.
  void load(std::size_t frame, FrameCheckpoint& out) const;
  // Writes record `frame` whole or not at all.
  void save(std::size_t frame, std::uint64_t pointsHash, std::uint64_t pointCount, bool skipped,
            bool usedRangeGround, const ColumnGroundResult& segmentation,
            const FrameRegistration& registration);
  // A failed run leaves nothing: the folder goes, and its parent when that is left empty.
  void discard();

 private:
  std::string recordPath(std::size_t frame) const;
  std::string folder_;
  std::size_t recorded_ = 0;
};

}  // namespace sieve
