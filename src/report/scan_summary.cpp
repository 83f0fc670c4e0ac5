// What `sieve info` says of a scan or a Velodyne log (scan_summary.h).
#include "scan_summary.h"

#include <cmath>
#include <cstdio>

#include "../core/format.h"
#include "../core/timing.h"
#include "../velodyne/velodyne.h"

namespace sieve {

namespace {

struct Bounds {
  double min[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, max[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
};

Bounds boundsOf(const PointCloud& cloud) {
  Bounds b;
  for (const auto& p : cloud.points) {
    if (!isFinitePoint(p)) continue;
    const double v[3] = {cloud.origin[0] + p.x, cloud.origin[1] + p.y, cloud.origin[2] + p.z};
    for (int a = 0; a < 3; ++a) {
      b.min[a] = std::min(b.min[a], v[a]);
      b.max[a] = std::max(b.max[a], v[a]);
    }
  }
  return b;
}

std::string number(double v, int decimals = 3) {
  return formatFixed(v, decimals);
}

}  // namespace

std::string describeScan(const std::string& path, const PointCloud& cloud, const ScanStructure& s,
                         bool json) {
  const PointCounts counts = countPoints(cloud);
  const Bounds b = boundsOf(cloud);
  const bool haveBounds = counts.total > counts.nonFinite;
  const auto fields = listAttributes(cloud);
  const io::CloudFormat format = io::formatFromPath(path);
  std::string out;
  if (json) {
    out += "{\"file\": \"" + jsonEscape(path) + "\", \"format\": \"" + io::formatName(format) + "\"";
    out += ", \"points\": " + std::to_string(counts.total) + ", \"valid\": " + std::to_string(counts.valid) +
           ", \"non_finite\": " + std::to_string(counts.nonFinite) +
           ", \"padding\": " + std::to_string(counts.padding);
    out +=
        ", \"fields\": [{\"name\": \"x\", \"type\": \"float32\"}, {\"name\": \"y\", \"type\": \"float32\"}, "
        "{\"name\": \"z\", \"type\": \"float32\"}";
    for (const auto& f : fields)
      out += std::string(", {\"name\": \"") + jsonEscape(f.name) + "\", \"type\": \"" +
             scalarTypeName(f.type) + "\"}";
    out += "]";
    if (haveBounds) {
      out += ", \"bounds\": {\"min\": [" + number(b.min[0]) + ", " + number(b.min[1]) + ", " +
             number(b.min[2]) + "], \"max\": [" + number(b.max[0]) + ", " + number(b.max[1]) + ", " +
             number(b.max[2]) + "]}";
    }
    out += ", \"origin\": [" + number(cloud.origin[0]) + ", " + number(cloud.origin[1]) + ", " +
           number(cloud.origin[2]) + "]";
    out += ", \"organised\": " + std::string(cloud.isOrganised() ? "true" : "false");
    if (cloud.isOrganised())
      out += ", \"width\": " + std::to_string(cloud.width) + ", \"height\": " + std::to_string(cloud.height);
    out += ", \"rings\": " + std::to_string(s.rings) + ", \"columns\": " + std::to_string(s.columns) +
           ", \"ring_source\": \"" + ringSourceName(s.source) +
           "\", \"azimuth_step_deg\": " + number(s.azimuthStepDeg, 4) +
           ", \"sensor\": " + (s.sensor.empty() ? std::string("null") : "\"" + s.sensor + "\"") +
           ", \"beam_fit\": " + number(s.elevationFit, 3) +
           ", \"rings_covered\": " + std::to_string(s.ringsCovered) +
           ", \"preset_rings\": " + std::to_string(s.presetRings);
    if (cloud.metadata.lasPointFormat >= 0) {
      out += ", \"las_point_format\": " + std::to_string(cloud.metadata.lasPointFormat) +
             ", \"las_scale\": [" + number(cloud.metadata.scale[0], 6) + ", " +
             number(cloud.metadata.scale[1], 6) + ", " + number(cloud.metadata.scale[2], 6) +
             "], \"vlrs\": " + std::to_string(cloud.metadata.vlrs.size());
    }
    return out + "}";
  }
  out += path + "\n";
  out += "  format:       " + std::string(io::formatName(format));
  if (cloud.metadata.lasPointFormat >= 0)
    out += " (point format " + std::to_string(cloud.metadata.lasPointFormat) + ", scale " +
           number(cloud.metadata.scale[0], 6) + ", " + std::to_string(cloud.metadata.vlrs.size()) +
           " VLRs kept)";
  out += "\n  points:       " + std::to_string(counts.total) + " (valid " + std::to_string(counts.valid) +
         ", non-finite " + std::to_string(counts.nonFinite) + ", padding (0,0,0) " +
         std::to_string(counts.padding) + ")\n";
  out += "  fields:       x y z:float32";
  for (const auto& f : fields) out += std::string(" ") + f.name + ":" + scalarTypeName(f.type);
  out += "\n";
  if (haveBounds)
    out += "  bounds:       x [" + number(b.min[0]) + ", " + number(b.max[0]) + "]  y [" + number(b.min[1]) +
           ", " + number(b.max[1]) + "]  z [" + number(b.min[2]) + ", " + number(b.max[2]) + "]\n";
  if (cloud.origin != std::array<double, 3>{0, 0, 0})
    out += "  origin:       " + number(cloud.origin[0]) + " " + number(cloud.origin[1]) + " " +
           number(cloud.origin[2]) + "\n";
  out += "  organisation: ";
  if (s.rings > 0 && s.columns > 0)
    out += std::to_string(s.rings) + " rings x " + std::to_string(s.columns) + " columns (" +
           ringSourceName(s.source) + ")";
  else if (s.rings > 0)
    out += std::to_string(s.rings) + " rings (" + std::string(ringSourceName(s.source)) + ")";
  else
    out += "unorganised (no ring structure)";
  if (s.azimuthStepDeg > 0) out += ", azimuth step " + number(s.azimuthStepDeg, 4) + " deg";
  out += "\n  sensor:       " +
         (s.sensor.empty()
              ? std::string("none detected")
              : s.sensor + " (beam fit " + number(s.elevationFit, 2) + ", " + std::to_string(s.ringsCovered) +
                    " of its " + std::to_string(s.presetRings) + " beams covered)") +
         "\n";
  return out;
}

std::string describeVelodyneLog(const std::string& path, const io::ReadOptions& read, bool json,
                                std::size_t& points) {
  velodyne::DecodeOptions decode = read.velodyne;
  io::parseFrameRange(read.frames, decode.firstFrame, decode.lastFrame);
  decode.keepPartialFrames = true;
  velodyne::LogReader log(path, decode);
  velodyne::Frame frame;
  std::string frames;
  std::size_t count = 0, complete = 0;
  while (log.next(frame)) {
    ++count;
    complete += frame.complete;
    points += frame.cloud.size();
    char line[160];
    if (json)
      std::snprintf(line, sizeof line,
                    "%s{\"frame\": %zu, \"start_time\": %.6f, \"points\": %zu, \"complete\": %s}",
                    count > 1 ? ", " : "", frame.index, frame.startTime, frame.cloud.size(),
                    frame.complete ? "true" : "false");
    else
      std::snprintf(line, sizeof line, "  frame %6zu  start %.6f s  %8zu points%s\n", frame.index,
                    frame.startTime, frame.cloud.size(), frame.complete ? "" : "  (partial turn)");
    frames += line;
  }
  const auto& s = log.statistics();
  const double duration = s.dataPackets ? s.lastTime - s.firstTime : 0.0;
  const std::string model = velodyne::modelName(s.model), mode = velodyne::returnModeName(s.returnMode);
  auto n = [](std::size_t v) { return std::to_string(v); };
  if (json)
    return "{\"file\": \"" + jsonEscape(path) + "\", \"format\": \"pcap\", \"sensor\": \"" + model +
           "\", \"return_mode\": \"" + mode + "\", \"calibration\": \"" +
           jsonEscape(log.calibration().source) + "\", \"duration_s\": " + number(duration, 6) +
           ", \"records\": " + n(s.packets) + ", \"data_packets\": " + n(s.dataPackets) +
           ", \"position_packets\": " + n(s.positionPackets) + ", \"other_packets\": " + n(s.otherPackets) +
           ", \"bad_packets\": " + n(s.badPackets) + ", \"backwards_packets\": " + n(s.backwardsPackets) +
           ", \"truncated_records\": " + n(s.truncatedRecords) + ", \"points\": " + n(s.points) +
           ", \"complete_frames\": " + n(complete) + ", \"frames\": [" + frames + "]}";
  return path + "\n  format      pcap (Velodyne log)\n  sensor      " + model + ", " + mode +
         " return, laser table " + log.calibration().source + "\n  duration    " + number(duration, 3) +
         " s\n  records     " + n(s.packets) + ": " + n(s.dataPackets) + " data, " + n(s.positionPackets) +
         " position, " + n(s.otherPackets) + " other; skipped: " + n(s.badPackets) + " bad, " +
         n(s.backwardsPackets) + " backwards in time, " + n(s.truncatedRecords) +
         " cut short\n  frames      " + n(count) + " (" + n(complete) + " whole turns), " + n(s.points) +
         " points\n" + frames;
}

}  // namespace sieve
