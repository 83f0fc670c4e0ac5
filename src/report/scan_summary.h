// What `sieve info` says of a scan or a Velodyne log: points, fields, bounds, invalid points, organisation
// and sensor, or a log's frames, packets, model and return mode; as text (one block) or as one JSON object.
#pragma once

#include <cstddef>
#include <string>

#include "../core/point_cloud.h"
#include "../io/scan_source.h"
#include "../range/scan_structure.h"

namespace sieve {

// A scan read from path, with its organisation (analyseScanStructure).
std::string describeScan(const std::string& path, const PointCloud& cloud, const ScanStructure& structure,
                         bool json);
// Every frame of a Velodyne log (partial turns marked) and its packets; points gets the frames' points added.
std::string describeVelodyneLog(const std::string& path, const io::ReadOptions& read, bool json,
                                std::size_t& points);

}  // namespace sieve
