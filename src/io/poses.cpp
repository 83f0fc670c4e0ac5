#include "poses.h"
#include <fstream>
#include <sstream>
#include <vector>

#include <Eigen/Geometry>
#include <cmath>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "text.h"

namespace sieve::io {

namespace {

std::vector<std::vector<double>> numberLines(const std::string& path) {
  const std::string data = readWholeFile(path);
  std::vector<std::vector<double>> lines;
  std::size_t pos = 0, lineNumber = 0;
  while (pos < data.size()) {
    std::size_t end = data.find('\n', pos);
    if (end == std::string::npos) end = data.size();
    std::string line = data.substr(pos, end - pos);
    pos = end + 1;
    ++lineNumber;
    if (line.find('#') != std::string::npos) line = line.substr(0, line.find('#'));
    std::vector<double> values;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (std::isspace(static_cast<unsigned char>(line[i])) || line[i] == ',')) ++i;
      if (i >= line.size()) break;
      std::size_t start = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i])) && line[i] != ',') ++i;
      double v;
      if (!parseDouble(std::string_view(line).substr(start, i - start), v) || !std::isfinite(v))
        throw InputError(path, "line " + std::to_string(lineNumber) + ": bad number '" +
                                   line.substr(start, std::min<std::size_t>(i - start, 40)) + "'");
      values.push_back(v);
    }
    if (!values.empty()) lines.push_back(std::move(values));
  }
  return lines;
}

void checkRotation(const Eigen::Matrix4d& m, const std::string& path, std::size_t index) {
  Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || r.determinant() < 0)
    throw InputError(path, "pose " + std::to_string(index) + " has a rotation that is not orthonormal");
}

}  // namespace

PoseSequence readPoses(const std::string& path, PoseFormat* detected) {
  const auto lines = numberLines(path);
  PoseSequence out;
  if (lines.empty()) {
    if (detected) *detected = PoseFormat::Kitti;
    return out;
  }
  PoseFormat format;
  if (lines[0].size() == 12)
    format = PoseFormat::Kitti;
  else if (lines[0].size() == 8)
    format = PoseFormat::Tum;
  else if (lines[0].size() == 4 && lines.size() == 4)
    format = PoseFormat::Matrix4x4;
  else
    throw InputError(path, "not a pose file: first line has " + std::to_string(lines[0].size()) +
                               " numbers (KITTI 12, TUM 8, matrix 4x4)");
  if (detected) *detected = format;
  if (format == PoseFormat::Matrix4x4) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      if (lines[r].size() != 4)
        throw InputError(path, "line " + std::to_string(r + 1) + ": a 4x4 matrix row needs 4 numbers");
      for (int c = 0; c < 4; ++c) m(r, c) = lines[r][c];
    }
    if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
      throw InputError(path, "last matrix row must be 0 0 0 1");
    checkRotation(m, path, 0);
    out.poses.push_back(m);
    return out;
  }
  const std::size_t expected = format == PoseFormat::Kitti ? 12 : 8;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (lines[k].size() != expected)
      throw InputError(path, "pose " + std::to_string(k) + " has " + std::to_string(lines[k].size()) +
                                 " numbers, expected " + std::to_string(expected));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (format == PoseFormat::Kitti) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = lines[k][std::size_t(4 * r + c)];
    } else {
      const auto& v = lines[k];
      Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
      if (std::abs(q.norm() - 1.0) > 1e-3)
        throw InputError(path, "pose " + std::to_string(k) + ": quaternion is not unit length");
      m.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
      m.topRightCorner<3, 1>() = Eigen::Vector3d(v[1], v[2], v[3]);
      out.timestamps.push_back(v[0]);
    }
    checkRotation(m, path, k);
    out.poses.push_back(m);
  }
  return out;
}

void writePoses(const std::string& path, const PoseSequence& seq, PoseFormat format) {
  std::string out;
  auto number = [&](double v, bool last) {
    char buf[40];
    // Round-off below 1e-12 (sin of a zero angle, a product of identities) prints as 0.
    std::snprintf(buf, sizeof buf, "%.9g", std::abs(v) < 1e-12 ? 0.0 : v);
    out += buf;
    out += last ? '\n' : ' ';
  };
  if (format == PoseFormat::Matrix4x4 && seq.poses.size() != 1)
    throw UsageError(path + ": a 4x4 matrix file holds exactly one pose");
  for (std::size_t k = 0; k < seq.poses.size(); ++k) {
    const Eigen::Matrix4d& m = seq.poses[k];
    if (format == PoseFormat::Kitti) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) number(m(r, c), r == 2 && c == 3);
    } else if (format == PoseFormat::Matrix4x4) {
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) number(m(r, c), c == 3);
    } else {
      Eigen::Quaterniond q(Eigen::Matrix3d(m.topLeftCorner<3, 3>()));
      q.normalize();
      if (q.w() < 0) q.coeffs() *= -1;  // one sign for the same rotation: deterministic output
      double t = k < seq.timestamps.size() ? seq.timestamps[k] : double(k);
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.9f ", t);
      out += buf;
      number(m(0, 3), false);
      number(m(1, 3), false);
      number(m(2, 3), false);
      number(q.x(), false);
      number(q.y(), false);
      number(q.z(), false);
      number(q.w(), true);
    }
  }
  AtomicFile file(path);
  file.write(out);
  file.commit();
}

bool looksLikeKittiPoses(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  int rows = 0;
  std::size_t bytes = 0;
  while (rows < 3 && bytes < 4096 && std::getline(in, line)) {
    bytes += line.size() + 1;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(line);
    std::vector<double> v;
    double x;
    while (fields >> x) v.push_back(x);
    if (!fields.eof() || v.size() != 12) return false;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        double dot = 0;
        for (int k = 0; k < 3; ++k) dot += v[4 * a + k] * v[4 * b + k];
        if (std::abs(dot - (a == b ? 1.0 : 0.0)) > 1e-3) return false;
      }
    ++rows;
  }
  return rows > 0;
}

}  // namespace sieve::io
