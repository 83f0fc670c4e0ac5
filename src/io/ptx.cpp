#include "ptx.h"

#include <Eigen/LU>
#include <cmath>
#include <cstring>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "cloud_io.h"
#include "text.h"

namespace sieve::io {

namespace {

// Lines of a text held in memory, with their numbers for messages.
class LineReader {
 public:
  LineReader(const std::string& data, const std::string& path) : data_(data), path_(path) {}
  bool atEnd() {
    skipBlank();
    return pos_ >= data_.size();
  }
  std::size_t line() const { return line_; }
  // The numbers of the next non-blank line.
  std::size_t numbers(double* out, std::size_t most, const char* what) {
    skipBlank();
    if (pos_ >= data_.size()) throw InputError(path_, std::string("ends before the ") + what);
    ++line_;
    std::size_t end = data_.find('\n', pos_);
    if (end == std::string::npos) end = data_.size();
    std::size_t count = 0, i = pos_;
    while (i < end) {
      while (i < end && (data_[i] == ' ' || data_[i] == '\t' || data_[i] == '\r' || data_[i] == ',')) ++i;
      if (i >= end) break;
      const std::size_t start = i;
      while (i < end && data_[i] != ' ' && data_[i] != '\t' && data_[i] != '\r' && data_[i] != ',') ++i;
      if (count == most)
        throw fail(std::string("more than ") + std::to_string(most) + " numbers in the " + what);
      if (!parseDouble(std::string_view(data_).substr(start, i - start), out[count]))
        throw fail("bad number '" + data_.substr(start, std::min<std::size_t>(i - start, 30)) + "' in the " +
                   what);
      ++count;
    }
    pos_ = end < data_.size() ? end + 1 : end;
    return count;
  }
  InputError fail(const std::string& problem) const {
    return InputError(path_, "line " + std::to_string(line_) + ": " + problem);
  }
  std::size_t bytesLeft() const { return data_.size() - pos_; }

 private:
  void skipBlank() {
    while (pos_ < data_.size()) {
      std::size_t end = data_.find('\n', pos_);
      if (end == std::string::npos) end = data_.size();
      bool blank = true;
      for (std::size_t i = pos_; i < end && blank; ++i)
        blank = std::isspace(static_cast<unsigned char>(data_[i]));
      if (!blank) return;
      pos_ = end < data_.size() ? end + 1 : end;
      ++line_;
    }
  }
  const std::string& data_;
  const std::string& path_;
  std::size_t pos_ = 0, line_ = 0;
};

std::uint32_t headerCount(LineReader& lines, const char* what) {
  double v[2];
  if (lines.numbers(v, 2, what) != 1 || !(v[0] >= 0) || v[0] != std::floor(v[0]) || v[0] > 4e9)
    throw lines.fail(std::string("the ") + what + " must be one whole number");
  return std::uint32_t(v[0]);
}

PtxScan readScan(LineReader& lines, const std::string& path) {
  PtxScan scan;
  scan.columns = headerCount(lines, "column count");
  scan.rows = headerCount(lines, "row count");
  double v[4];
  if (lines.numbers(v, 3, "scanner position") != 3) throw lines.fail("the scanner position needs 3 numbers");
  scan.scannerPosition = {v[0], v[1], v[2]};
  for (int k = 0; k < 3; ++k)
    if (lines.numbers(v, 3, "scanner axes") != 3) throw lines.fail("each scanner axis needs 3 numbers");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    if (lines.numbers(v, 4, "registration matrix") != 4) throw lines.fail("each matrix row needs 4 numbers");
    for (int c = 0; c < 4; ++c) m(r, c) = v[c];
  }
  // Written for row vectors: p' = p M, so the column-vector transform is M^T.
  const Eigen::Matrix4d t = m.transpose();
  const Eigen::Matrix3d rotation = t.topLeftCorner<3, 3>();
  if (!t.allFinite() ||
      (rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
      rotation.determinant() < 0 || std::abs(t(3, 3) - 1) > 1e-6 ||
      t.bottomLeftCorner<1, 3>().cwiseAbs().maxCoeff() > 1e-6)
    throw lines.fail("the registration matrix is not a rigid motion");
  scan.registration.rotation = rotation;
  scan.registration.translation = t.topRightCorner<3, 1>();
  const std::uint64_t count = std::uint64_t(scan.columns) * scan.rows;
  // Each point line holds at least "0 0 0 0\n": a header that claims more than the file can hold is refused
  // before anything is allocated for it.
  if (count > lines.bytesLeft() / 8 + 1)
    throw InputError(path, "header says " + std::to_string(scan.columns) + " x " + std::to_string(scan.rows) +
                               " points; the " + std::to_string(lines.bytesLeft()) +
                               " bytes left cannot hold them");
  PointCloud& cloud = scan.cloud;
  cloud.points.resize(count);
  cloud.intensity.resize(count);
  std::vector<double> red, green, blue;
  std::size_t fields = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    double p[7];
    if (lines.atEnd())
      throw InputError(path, "header says " + std::to_string(scan.columns) + " x " +
                                 std::to_string(scan.rows) + " = " + std::to_string(count) +
                                 " points; the file ends after " + std::to_string(i));
    const std::size_t n = lines.numbers(p, 7, "point line");
    if (i == 0) {
      if (n != 4 && n != 7)
        throw lines.fail("a point line holds x y z intensity [r g b], not " + std::to_string(n) + " numbers");
      fields = n;
      if (fields == 7) {
        red.resize(count), green.resize(count), blue.resize(count);
      }
    } else if (n != fields) {
      throw lines.fail("a point line of " + std::to_string(n) + " numbers after lines of " +
                       std::to_string(fields));
    }
    cloud.points[i] = {float(p[0]), float(p[1]), float(p[2])};
    cloud.intensity[i] = float(p[3]);
    if (fields == 7) red[i] = p[4], green[i] = p[5], blue[i] = p[6];
  }
  if (fields == 7) {
    cloud.extras.push_back({"red", ScalarType::UInt8, std::move(red)});
    cloud.extras.push_back({"green", ScalarType::UInt8, std::move(green)});
    cloud.extras.push_back({"blue", ScalarType::UInt8, std::move(blue)});
  }
  return scan;
}

}  // namespace

std::vector<PtxScan> readPtxScans(const std::string& path) {
  const std::string data = readWholeFile(path);
  LineReader lines(data, path);
  std::vector<PtxScan> scans;
  while (!lines.atEnd()) scans.push_back(readScan(lines, path));
  if (scans.empty()) throw InputError(path, "holds no PTX scan");
  return scans;
}

PointCloud readPtx(const std::string& path) {
  auto scans = readPtxScans(path);
  const Eigen::Vector3d first = scans.front().registration.translation;
  PointCloud out;
  out.origin = chooseOrigin(first.x(), first.y(), first.z());
  bool colour = true;
  for (const auto& s : scans) colour = colour && s.cloud.findExtra("red");
  for (auto& s : scans) {
    std::vector<Point3f> moved;
    s.cloud.origin = {0, 0, 0};
    transformPoints(s.cloud, s.registration, out.origin, moved);  // no-return cells stay (0, 0, 0)
    out.points.insert(out.points.end(), moved.begin(), moved.end());
    out.intensity.insert(out.intensity.end(), s.cloud.intensity.begin(), s.cloud.intensity.end());
    if (colour) {
      if (out.extras.empty())
        for (const char* name : {"red", "green", "blue"}) out.extras.push_back({name, ScalarType::UInt8, {}});
      for (std::size_t k = 0; k < 3; ++k) {
        const auto& values = s.cloud.extras[k].values;
        out.extras[k].values.insert(out.extras[k].values.end(), values.begin(), values.end());
      }
    }
  }
  return out;
}

void writePtx(const PointCloud& cloud, const std::string& path) {
  std::string text;
  text.reserve(cloud.size() * 40 + 256);
  text += "1\n" + std::to_string(cloud.size()) + "\n";
  auto number = [&](double v) { appendDouble(text, v); };
  for (int k = 0; k < 3; ++k) number(cloud.origin[std::size_t(k)]), text += k < 2 ? ' ' : '\n';
  text += "1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n";
  for (int k = 0; k < 3; ++k) number(cloud.origin[std::size_t(k)]), text += ' ';
  text += "1\n";
  const ExtraField *red = cloud.findExtra("red"), *green = cloud.findExtra("green"),
                   *blue = cloud.findExtra("blue");
  const bool colour = red && green && blue;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    Point3f p = cloud.points[i];
    if (!isFinitePoint(p)) p = {0, 0, 0};  // PTX knows no NaN: a cell without a return
    appendFloat(text, p.x), text += ' ';
    appendFloat(text, p.y), text += ' ';
    appendFloat(text, p.z), text += ' ';
    appendFloat(text, cloud.intensity.empty() ? 0.0f : cloud.intensity[i]);
    if (colour)
      for (const ExtraField* c : {red, green, blue})
        text += ' ', text += std::to_string(int(std::lround(c->values[i])));
    text += '\n';
  }
  AtomicFile file(path);
  file.write(text);
  file.commit();
}

}  // namespace sieve::io
