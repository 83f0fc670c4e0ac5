// Pose files (README "Formats"): KITTI (12 numbers per line, row-major 3x4, sensor-to-map), TUM
// (t x y z qx qy qz qw) and a single 4x4 matrix file.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace sieve::io {

enum class PoseFormat { Kitti, Tum, Matrix4x4 };

struct PoseSequence {
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> poses;
  std::vector<double> timestamps;  // seconds; TUM only (empty otherwise)
};

// Detects the format from the first data line (12 numbers: KITTI, 8: TUM, 4 on each of 4 lines: one matrix).
// Throws InputError naming the file and line for anything malformed (non-finite numbers, a rotation that is
// not orthonormal, a quaternion far from unit length).
PoseSequence readPoses(const std::string& path, PoseFormat* detected = nullptr);
void writePoses(const std::string& path, const PoseSequence& poses, PoseFormat format);
// Whether a text file is a KITTI pose file rather than an ASCII cloud (both may be .txt): its first lines
// hold 12 numbers each whose rotation part (numbers 1-3, 5-7, 9-11) has orthonormal rows (orthonormal within
// 1e-3). Reads at most 4 KiB.
bool looksLikeKittiPoses(const std::string& path);

}  // namespace sieve::io
