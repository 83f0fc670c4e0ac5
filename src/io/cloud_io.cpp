#include "cloud_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "../core/errors.h"
#include "ptx.h"
#include "scan_source.h"

namespace sieve::io {

CloudFormat formatFromPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".bin") return CloudFormat::KittiBin;
  if (ext == ".pcd") return CloudFormat::Pcd;
  if (ext == ".ply") return CloudFormat::Ply;
  if (ext == ".las" || ext == ".laz") return CloudFormat::Las;
  if (ext == ".xyz" || ext == ".txt" || ext == ".csv" || ext == ".asc" || ext == ".pts")
    return CloudFormat::Xyz;
  if (ext == ".ptx") return CloudFormat::Ptx;
  if (ext == ".pcap" || ext == ".pcapng") return CloudFormat::Pcap;
  return CloudFormat::Unknown;
}

const char* formatName(CloudFormat format) {
  switch (format) {
    case CloudFormat::KittiBin:
      return "KITTI bin";
    case CloudFormat::Pcd:
      return "PCD";
    case CloudFormat::Ply:
      return "PLY";
    case CloudFormat::Las:
      return "LAS";
    case CloudFormat::Xyz:
      return "ASCII XYZ";
    case CloudFormat::Ptx:
      return "PTX";
    case CloudFormat::Pcap:
      return "pcap";
    case CloudFormat::Unknown:
      break;
  }
  return "unknown";
}

PointCloud readCloud(const std::string& path) {
  static const ReadOptions defaults;
  return readCloud(path, defaults);
}

PointCloud readCloud(const std::string& path, const ReadOptions& options) {
  PointCloud cloud;
  switch (formatFromPath(path)) {
    case CloudFormat::KittiBin:
      cloud = readKittiBin(path, options.binLayout);
      break;
    case CloudFormat::Pcd:
      cloud = readPcd(path);
      break;
    case CloudFormat::Ply:
      cloud = readPly(path);
      break;
    case CloudFormat::Las:
      cloud = readLas(path);
      break;
    case CloudFormat::Xyz:
      cloud = readXyz(path, options.xyzColumns);
      break;
    case CloudFormat::Ptx:
      cloud = readPtx(path);
      break;
    case CloudFormat::Pcap:
      return readFirstLogFrame(path, options);
    case CloudFormat::Unknown:
      throw InputError(path, "unknown file type (expected .bin .pcd .ply .las .xyz .txt .csv .ptx .pcap)");
  }
  cloud.checkConsistent();
  return cloud;
}

void writeCloud(const PointCloud& cloud, const std::string& path, const WriteOptions& options) {
  cloud.checkConsistent();
  switch (formatFromPath(path)) {
    case CloudFormat::KittiBin:
      writeKittiBin(cloud, path, options.binLayout);
      return;
    case CloudFormat::Pcd:
      writePcd(cloud, path, options.pcdEncoding);
      return;
    case CloudFormat::Ply:
      writePly(cloud, path, options.plyEncoding);
      return;
    case CloudFormat::Las:
      writeLas(cloud, path, options.lasPointFormat);
      return;
    case CloudFormat::Xyz:
      writeXyz(cloud, path, options.xyzDelimiter);
      return;
    case CloudFormat::Ptx:
      writePtx(cloud, path);
      return;
    case CloudFormat::Pcap:
      throw UsageError(path + ": cannot write pcap captures");
    case CloudFormat::Unknown:
      break;
  }
  throw UsageError(path + ": unknown output type (expected .bin .pcd .ply .las .xyz .txt .csv .ptx)");
}

PointCloud labelledOutput(const PointCloud& input, const std::vector<std::uint8_t>& classification,
                          const std::vector<std::uint32_t>& segment) {
  if (classification.size() != input.size() || segment.size() != input.size())
    throw std::logic_error("labelledOutput: labels differ from the point count");
  PointCloud out;
  out.origin = input.origin;
  out.metadata = input.metadata;  // a LAS source's scale, offset and coordinate reference go out as they came
  out.points = input.points;
  out.intensity = input.intensity.empty() ? std::vector<float>(input.size(), 0.0f) : input.intensity;
  out.classification = classification;
  out.segment = segment;
  return out;
}

std::array<double, 3> chooseOrigin(double x, double y, double z) {
  constexpr double kFarFromZero = 1000.0;  // m
  if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) return {0, 0, 0};
  if (std::abs(x) <= kFarFromZero && std::abs(y) <= kFarFromZero && std::abs(z) <= kFarFromZero)
    return {0, 0, 0};
  return {std::round(x), std::round(y), std::round(z)};
}

}  // namespace sieve::io
