// Reading and writing scans in every supported format, chosen by extension (README "Formats").
// Readers never trust a header count before checking it against the file size, keep NaN/Inf points in place
// (counted by countPoints), and throw InputError naming the file and the problem. Writers go through
// AtomicFile, so a failure leaves no partial file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "../core/point_cloud.h"
#include "../velodyne/velodyne.h"

namespace sieve::io {

// The scan file formats Sieve reads (README.md "Formats").
enum class CloudFormat { KittiBin, Pcd, Ply, Las, Xyz, Ptx, Pcap, Unknown };

// By extension (case-insensitive): .bin .pcd .ply .las/.laz .xyz/.txt/.csv/.asc/.pts .ptx .pcap/.pcapng.
CloudFormat formatFromPath(const std::string& path);
const char* formatName(CloudFormat format);

// How scans are read (readParameters lists them for configuration).
struct ReadOptions {
  velodyne::DecodeOptions velodyne;  // .pcap logs: model (from --sensor), calibration, ports, range, cut
  std::string frames;                // frames: A:B (inclusive, 0-based), A:, :B or A; empty = all
  // bin-layout: auto (from the size, and from the data when both fit) | xyzi (KITTI) | xyzir (5th float ring,
  // nuScenes) | xyzie (5th float elongation, Waymo)
  std::string binLayout = "auto";
  std::vector<std::string> xyzColumns;  // columns: names of the ASCII columns in order ("skip" ignores one)
};

// How clouds are written (writeParameters lists them for configuration).
struct WriteOptions {
  std::string binLayout = "xyzi";      // output-bin-layout: xyzi | xyzir | xyzie
  std::string pcdEncoding = "binary";  // pcd-encoding: ascii | binary | binary_compressed
  std::string plyEncoding = "binary";  // ply-encoding: binary (little endian) | binary-big-endian | ascii
  int lasPointFormat = -1;             // las-point-format: 0-3, 6-8; -1 = 6 (7 with RGB, 8 with NIR)
  char xyzDelimiter = ' ';             // xyz-delimiter
};

// A .pcap gives its first frame in options.frames (use ScanSource to stream every frame).
PointCloud readCloud(const std::string& path, const ReadOptions& options);
PointCloud readCloud(const std::string& path);  // default ReadOptions
void writeCloud(const PointCloud& cloud, const std::string& path, const WriteOptions& options = {});

// Format-level entry points (readCloud/writeCloud dispatch to these).
PointCloud readKittiBin(const std::string& path, const std::string& layout);  // layout may be "auto"
// The layout of a .bin's bytes (README.md "Formats"): throws InputError naming `path` when it cannot tell.
std::string detectBinLayout(const std::string& data, const std::string& path);
void writeKittiBin(const PointCloud& cloud, const std::string& path, const std::string& layout);
PointCloud readPcd(const std::string& path);
void writePcd(const PointCloud& cloud, const std::string& path, const std::string& encoding);
PointCloud readPly(const std::string& path);
void writePly(const PointCloud& cloud, const std::string& path, const std::string& encoding);
PointCloud readLas(const std::string& path);
void writeLas(const PointCloud& cloud, const std::string& path, int pointFormat);
PointCloud readXyz(const std::string& path, const std::vector<std::string>& columns);
void writeXyz(const PointCloud& cloud, const std::string& path, char delimiter);

// SemanticKITTI .label: one uint32 per point, lower 16 bits class id, upper 16 bits instance id.
// Throws InputError when the file does not hold exactly expectedPoints labels (expectedPoints < 0: any).
std::vector<std::uint32_t> readSemanticKittiLabels(const std::string& path, long long expectedPoints = -1);
void writeSemanticKittiLabels(const std::string& path, const std::vector<std::uint32_t>& labels);
// The labels in that layout: the source's own (the kSourceLabelField extra) when the cloud carries them,
// else ours: class via the class table, instance = segment (low 16 bits).
std::vector<std::uint32_t> semanticKittiLabelsFromCloud(const PointCloud& cloud);
// Fills cloud.classification (ASPRS via the class table) and cloud.segment (instance) from labels; with
// keepSourceIds also the labels as read, in the kSourceLabelField extra (uint32), so that they go out as they
// came in (the class table maps sidewalk, parking and terrain all to ASPRS ground).
void applySemanticKittiLabels(PointCloud& cloud, const std::vector<std::uint32_t>& labels,
                              bool keepSourceIds = false);
inline constexpr const char* kSourceLabelField = "semantickitti_label";

// The labelled-cloud output contract (README "Formats"): one vertex per input point in input order with x y
// z, intensity (0 when the input has none), classification and segment, and the input's origin.
PointCloud labelledOutput(const PointCloud& input, const std::vector<std::uint8_t>& classification,
                          const std::vector<std::uint32_t>& segment);

// The origin a reader chooses for double-precision coordinates: whole metres near the data when any axis is
// beyond 1 km from zero (float32 keeps ~0.1 mm there), else zero.
std::array<double, 3> chooseOrigin(double x, double y, double z);

}  // namespace sieve::io
