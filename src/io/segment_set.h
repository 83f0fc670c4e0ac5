// Segment tables and segment sets (docs/map_folder.md): what `sieve segment` writes beside a cloud and `sieve
// map` into its map folder, and what classification reads.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/point_cloud.h"
#include "../core/segments.h"

namespace sieve::io {

// The class name a segment set uses for an ASPRS code (car, pole, tree, wall, pedestrian, other); empty for
// codes that name no object class (ground, unclassified, ...).
std::string segmentSetClassName(std::uint8_t asprsCode);

// One row per segment: segment,[class,]points,centroid_x,centroid_y,centroid_z,eigen_1,eigen_2,eigen_3,
// min_x,min_y,min_z,max_x,max_y,max_z,ground_z,height_above_ground (m, relative to the cloud's origin).
// classes: one name per segment (may be empty strings) for the map folder's table, or nullptr for the table
// without a class column.
std::string segmentTableCsv(const std::vector<SegmentSummary>& segments,
                            const std::vector<std::string>* classes);
// The same as JSON, with the origin the coordinates are relative to.
std::string segmentTableJson(const std::array<double, 3>& origin,
                             const std::vector<SegmentSummary>& segments);

// STEM.segments.csv (segmentTableCsv without classes) and STEM.segments.json beside a labelled cloud, each
// whole or not at all.
void writeSegmentTables(const std::string& stem, const std::array<double, 3>& origin,
                        const std::vector<SegmentSummary>& segments);

// The majority class name (segmentSetClassName) of each segment's points under per-point ASPRS truth codes.
std::vector<std::string> majorityClasses(const std::vector<std::uint32_t>& segmentOfPoint,
                                         const std::vector<SegmentSummary>& segments,
                                         const std::vector<std::uint8_t>& truthClasses);

// A segment set in `dir` (created): segment_NNNNNN.ply per segment (its points and intensities in the cloud's
// coordinates and origin) and labels.csv (file,class,segment,ground_z; ground_z absolute). classes: one per
// segment, or empty for an unlabelled set.
void writeSegmentSet(const std::string& dir, const PointCloud& cloud,
                     const std::vector<std::uint32_t>& segmentOfPoint,
                     const std::vector<SegmentSummary>& segments, const std::vector<std::string>& classes);

// segment_NNNNNN.ply: the file of segment `id` in a segment set.
std::string segmentFileName(std::uint32_t id);
// labels.csv's text: file,class,segment,ground_z, one row per segment (ground_z absolute: originZ added).
std::string segmentLabelsCsv(const std::vector<SegmentSummary>& segments,
                             const std::vector<std::string>& classes, double originZ);

// The object classes a segment set may name, in the order reports list them.
const std::vector<std::string>& segmentSetClasses();  // car, pole, tree, wall, pedestrian, other
// The ASPRS code of a segment set class name (car 64, pole 65, tree 5, wall 6, pedestrian 66, other 67).
std::uint8_t segmentSetClassCode(const std::string& name);

struct SetSegment {
  std::string file;         // as labels.csv names it (relative to the set's folder)
  std::string label;        // one of segmentSetClasses(), or empty (unlabelled)
  std::uint32_t id = 0;     // the segment's id in the map it came from (0: none)
  double groundZ = 0;       // m, absolute: the ground under the segment
  bool hasGroundZ = false;  // false: take it from the segment's lowest points
  PointCloud cloud;
};

// Reads a segment set: labels.csv (file,class,segment,ground_z) and every file it names. Throws InputError
// naming the folder (and the row) for a missing labels.csv, a row naming a missing or unreadable file, an
// unknown class or a malformed number.
// labelsFile: the table to read in the folder (a map folder's segments/ also holds truth.csv, the true
// classes when it was mapped with --truth).
std::vector<SetSegment> readSegmentSet(const std::string& dir, const std::string& labelsFile = "labels.csv");

}  // namespace sieve::io
