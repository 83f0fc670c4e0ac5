// The one point-cloud type that runs through the whole library (docs/architecture.md).
// Structure of arrays: xyz always, every other attribute optional (empty vector = absent, else one value per
// point). Coordinates are float32 relative to a double-precision origin so that UTM-sized data keeps its
// precision; input order is preserved, invalid points (NaN, padding (0,0,0)) included.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sieve {

// The storage type of an extra per-point field (as PCD, PLY and LAS extra bytes declare it).
enum class ScalarType : std::uint8_t {
  Int8,
  UInt8,
  Int16,
  UInt16,
  Int32,
  UInt32,
  Int64,
  UInt64,
  Float32,
  Float64
};

std::size_t scalarSize(ScalarType type);      // bytes per value
const char* scalarTypeName(ScalarType type);  // "uint16", "float32", ...
bool isIntegerType(ScalarType type);          // true for Int8 .. UInt64

// A point's coordinates, m, relative to its cloud's origin.
struct Point3f {
  float x = 0, y = 0, z = 0;
};

// No coordinate is NaN or infinite.
inline bool isFinitePoint(const Point3f& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}
// A no-return placeholder as spinning sensors and organised clouds write it.
inline bool isPaddingPoint(const Point3f& p) {
  return p.x == 0.0f && p.y == 0.0f && p.z == 0.0f;
}
inline bool isValidPoint(const Point3f& p) {
  return isFinitePoint(p) && !isPaddingPoint(p);
}

// An attribute with no dedicated member: kept with its name and file type so conversions lose nothing.
// Values are stored as double, which holds every type exactly except 64-bit integers beyond 2^53.
struct ExtraField {
  std::string name;
  ScalarType type = ScalarType::Float32;
  std::vector<double> values;
};

// A LAS variable-length record kept verbatim (coordinate reference systems among them).
struct VariableLengthRecord {
  std::string userId;
  std::uint16_t recordId = 0;
  std::string description;
  std::vector<std::uint8_t> data;
};

// What a reader learnt about the file that a writer of the same format needs to reproduce it.
struct CloudMetadata {
  bool hasQuantization = false;  // LAS scale/offset known
  std::array<double, 3> scale{0.001, 0.001, 0.001};
  std::array<double, 3> offset{0, 0, 0};
  std::uint16_t lasGlobalEncoding = 0;
  std::uint16_t lasFileSourceId = 0;
  int lasPointFormat = -1;                 // the format read, -1 when not from LAS
  std::vector<VariableLengthRecord> vlrs;  // coordinate reference and other records, without extra-bytes ones
  int asciiDecimals = -1;                  // decimal places of x y z in an ASCII source, -1 unknown
};

struct PointCloud {
  std::array<double, 3> origin{0, 0, 0};  // m: added to every point for its coordinates in the source's frame
  std::vector<Point3f> points;            // one per return, input order
  std::vector<float> intensity;           // raw sensor units
  std::vector<std::uint16_t> ring;        // elevation-sorted beam index, 0 = lowest
  std::vector<double> time;               // seconds relative to the scan's reference time
  std::vector<std::uint8_t> returnNumber;    // "return": 1 = first/strongest
  std::vector<std::uint8_t> classification;  // ASPRS-style class codes (core/classes.h)
  std::vector<std::uint32_t> segment;        // object id, 0 = none
  std::vector<ExtraField> extras;            // further fields by name (frame, point, reflectance, ...)
  // Organised clouds: width x height == size() and height > 1; 0 when unorganised.
  std::uint32_t width = 0, height = 0;
  CloudMetadata metadata;  // what the source file said of itself (format, LAS header, CRS records)

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  // width x height rows of a range image or an organised PCD.
  bool isOrganised() const { return height > 1 && std::size_t(width) * height == points.size(); }

  // The extra field of that name, or null.
  const ExtraField* findExtra(const std::string& name) const;
  ExtraField* findExtra(const std::string& name);
  // Throws std::logic_error when an attribute's length differs from the point count.
  void checkConsistent() const;
  // Resizes every present attribute (new entries zero) to n points.
  void resize(std::size_t n);
};

// Counts over a cloud's points, for `info` and reports.
struct PointCounts {
  std::size_t total = 0, valid = 0, nonFinite = 0, padding = 0;
};
PointCounts countPoints(const PointCloud& cloud);

// A uniform view of every attribute of a cloud (core and extra), in a stable order, so writers and `info`
// treat all fields alike. x y z are not included.
struct FieldView {
  std::string name;
  ScalarType type;
  const void* data;  // typed array of the core member, or the double values of an extra
  bool isExtra;
  double get(std::size_t i) const;
};
std::vector<FieldView> listAttributes(const PointCloud& cloud);

// The canonical Sieve name of a field as files spell it ("reflectance" -> "intensity", "channel" -> "ring");
// unchanged when it is not one of the core attributes.
std::string canonicalFieldName(const std::string& name);

// Fills attributes by name during reading: a core attribute when the name is one, an extra field otherwise.
class FieldSetter {
 public:
  FieldSetter(PointCloud& cloud, const std::string& fileName, ScalarType fileType, std::size_t count);
  void set(std::size_t i, double value);
  const std::string& name() const { return name_; }

 private:
  enum class Target { Intensity, Ring, Time, Return, Classification, Segment, Extra };
  Target target_ = Target::Extra;
  PointCloud* cloud_;
  std::size_t extraIndex_ = 0;
  std::string name_;
};

}  // namespace sieve
