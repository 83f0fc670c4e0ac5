// ASPRS LAS 1.0-1.4, point formats 0-3 and 6-8, uncompressed (Debian 12 has no LAS library, so this is ours).
// Reader: scale/offset into a double origin (README "Formats"), every standard attribute, extra bytes, and
// the VLRs/EVLRs (coordinate reference systems) kept verbatim. Writer: LAS 1.4 format 6 (7 with RGB, 8 with
// NIR) by default, or 1.2 for formats 0-3; bounds and counts by return computed from what is written.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../core/log.h"
#include "binary.h"
#include "cloud_io.h"

namespace sieve::io {

namespace {

constexpr std::size_t kVlrHeaderSize = 54;
constexpr std::size_t kEvlrHeaderSize = 60;
constexpr std::size_t kExtraBytesDescriptorSize = 192;

std::size_t standardRecordSize(int format) {
  switch (format) {
    case 0:
      return 20;
    case 1:
      return 28;
    case 2:
      return 26;
    case 3:
      return 34;
    case 6:
      return 30;
    case 7:
      return 36;
    case 8:
      return 38;
    default:
      return 0;
  }
}
bool hasGpsTime(int f) {
  return f == 1 || f == 3 || f >= 6;
}
bool hasRgb(int f) {
  return f == 2 || f == 3 || f == 7 || f == 8;
}
bool hasNir(int f) {
  return f == 8;
}

// LAS extra-bytes data types 1..10 (design: one scalar each).
bool extraBytesType(int dataType, ScalarType& type) {
  static const ScalarType kTypes[] = {
      ScalarType::UInt8, ScalarType::Int8,   ScalarType::UInt16, ScalarType::Int16,   ScalarType::UInt32,
      ScalarType::Int32, ScalarType::UInt64, ScalarType::Int64,  ScalarType::Float32, ScalarType::Float64};
  if (dataType < 1 || dataType > 10) return false;
  type = kTypes[dataType - 1];
  return true;
}
int extraBytesCode(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8:
      return 1;
    case ScalarType::Int8:
      return 2;
    case ScalarType::UInt16:
      return 3;
    case ScalarType::Int16:
      return 4;
    case ScalarType::UInt32:
      return 5;
    case ScalarType::Int32:
      return 6;
    case ScalarType::UInt64:
      return 7;
    case ScalarType::Int64:
      return 8;
    case ScalarType::Float32:
      return 9;
    case ScalarType::Float64:
      return 10;
  }
  return 10;
}

struct ExtraBytesSlot {
  std::string name;
  ScalarType type;
  std::size_t offset;  // within the extra bytes of a record
  double scale = 1, offsetValue = 0;
  bool scaled = false;
};

// Standard per-point attributes that are not core Sieve attributes, kept as extras under these names.
const char* const kNumberOfReturns = "number_of_returns";
const char* const kScanDirection = "scan_direction_flag";
const char* const kEdgeOfFlightLine = "edge_of_flight_line";
const char* const kClassificationFlags = "classification_flags";
const char* const kScannerChannel = "scanner_channel";
const char* const kScanAngle = "scan_angle";  // degrees
const char* const kUserData = "user_data";
const char* const kPointSourceId = "point_source_id";
const char* const kGpsTime = "gps_time";

// The public header block (LAS 1.4 specification, Table 3), checked against the file's size.
struct LasHeader {
  std::uint16_t fileSourceId = 0, globalEncoding = 0;
  std::size_t headerSize = 0, pointOffset = 0, vlrCount = 0, recordLength = 0;
  int format = 0;
  std::uint64_t count = 0;
  double scale[3] = {1, 1, 1}, offset[3] = {0, 0, 0};
  double bounds[6] = {0, 0, 0, 0, 0, 0};  // max x, min x, max y, min y, max z, min z
  std::uint64_t evlrStart = 0;
  std::uint32_t evlrCount = 0;
};

LasHeader readLasHeader(ByteReader& r, std::size_t fileSize, const std::string& path) {
  LasHeader h;
  r.seek(4, "header");
  h.fileSourceId = r.read<std::uint16_t>("header");
  h.globalEncoding = r.read<std::uint16_t>("header");
  r.skip(16, "header");
  const int major = r.read<std::uint8_t>("header"), minor = r.read<std::uint8_t>("header");
  if (major != 1 || minor > 4)
    throw InputError(path, "unsupported LAS version " + std::to_string(major) + "." + std::to_string(minor));
  r.skip(64 + 4, "header");
  h.headerSize = r.read<std::uint16_t>("header");
  h.pointOffset = r.read<std::uint32_t>("header");
  h.vlrCount = r.read<std::uint32_t>("header");
  const int rawFormat = r.read<std::uint8_t>("header");
  h.recordLength = r.read<std::uint16_t>("header");
  h.count = r.read<std::uint32_t>("header");
  r.skip(20, "header");
  for (double& s : h.scale) s = r.read<double>("header");
  for (double& o : h.offset) o = r.read<double>("header");
  for (double& b : h.bounds) b = r.read<double>("header");
  if (minor >= 4) {
    r.seek(235, "LAS 1.4 header");
    h.evlrStart = r.read<std::uint64_t>("LAS 1.4 header");
    h.evlrCount = r.read<std::uint32_t>("LAS 1.4 header");
    std::uint64_t count64 = r.read<std::uint64_t>("LAS 1.4 header");
    if (h.count == 0 || count64 != 0) h.count = count64;
  }
  if ((rawFormat & 0xC0) != 0)
    throw InputError(path, "compressed LAZ is not supported (decompress it to .las first)");
  h.format = rawFormat;
  if (standardRecordSize(h.format) == 0)
    throw InputError(path,
                     "LAS point format " + std::to_string(h.format) + " is not supported (0-3, 6-8 are)");
  if (h.recordLength < standardRecordSize(h.format))
    throw InputError(path, "point record length " + std::to_string(h.recordLength) +
                               " is shorter than format " + std::to_string(h.format) + " needs");
  if (h.headerSize < 227 || h.headerSize > fileSize)
    throw InputError(path, "bad LAS header size " + std::to_string(h.headerSize));
  if (h.pointOffset < h.headerSize || h.pointOffset > fileSize)
    throw InputError(path, "bad offset to point data");
  for (double s : h.scale)
    if (!(s > 0) || !std::isfinite(s)) throw InputError(path, "LAS scale factors must be positive");
  for (double o : h.offset)
    if (!std::isfinite(o)) throw InputError(path, "LAS offsets must be finite");
  if (h.count > (fileSize - h.pointOffset) / h.recordLength)
    throw InputError(path, "header says " + std::to_string(h.count) + " points but the file holds only " +
                               std::to_string((fileSize - h.pointOffset) / h.recordLength));
  return h;
}

// The extra-bytes VLR (LAS 1.4, record 4): one slot per scalar of each described field.
void parseExtraBytes(const std::vector<std::uint8_t>& payload, const std::string& path,
                     std::vector<ExtraBytesSlot>& extraSlots) {
  std::size_t descriptors = payload.size() / kExtraBytesDescriptorSize;
  std::size_t at = 0;
  for (std::size_t d = 0; d < descriptors; ++d) {
    const std::uint8_t* desc = payload.data() + d * kExtraBytesDescriptorSize;
    int dataType = desc[2];
    int options = desc[3];
    std::string name(reinterpret_cast<const char*>(desc + 4),
                     strnlen(reinterpret_cast<const char*>(desc + 4), 32));
    if (name.empty()) name = "extra_" + std::to_string(d);
    if (dataType == 0) {  // undocumented bytes: `options` of them
      for (int b = 0; b < options; ++b)
        extraSlots.push_back({name + "_" + std::to_string(b), ScalarType::UInt8, at++});
      continue;
    }
    ScalarType base;
    int elements = (dataType - 1) / 10 + 1;  // 11-30: deprecated 2- and 3-element arrays
    if (dataType > 30 || !extraBytesType((dataType - 1) % 10 + 1, base))
      throw InputError(path, "extra bytes '" + name + "' has unknown data type " + std::to_string(dataType));
    for (int e = 0; e < elements; ++e) {
      ExtraBytesSlot slot{elements == 1 ? name : name + "_" + std::to_string(e), base, at};
      if (options & 8) {
        std::memcpy(&slot.scale, desc + 112 + 8 * e, 8);
        slot.scaled = true;
      }
      if (options & 16) {
        std::memcpy(&slot.offsetValue, desc + 136 + 8 * e, 8);
        slot.scaled = true;
      }
      extraSlots.push_back(slot);
      at += scalarSize(base);
    }
  }
}

// One VLR (54-byte header, 16-bit length) or EVLR (60-byte header, 64-bit length), as appendRecord writes
// it. False for a waveform data packet (EVLR 100-355: large, and meaningless without waveform point
// formats), whose data are skipped uncopied.
bool readRecord(ByteReader& r, bool extended, const std::string& path, VariableLengthRecord& vlr) {
  const char* what = extended ? "EVLR" : "VLR";
  r.skip(2, what);
  vlr.userId = r.readString(16, what);
  vlr.recordId = r.read<std::uint16_t>(what);
  const std::uint64_t length = extended ? r.read<std::uint64_t>(what) : r.read<std::uint16_t>(what);
  vlr.description = r.readString(32, what);
  if (extended && length > r.remaining()) throw InputError(path, "truncated EVLR data");
  const unsigned char* payload = r.pointer(std::size_t(length), extended ? "EVLR data" : "VLR data");
  if (extended && vlr.userId == "LASF_Spec" && vlr.recordId >= 100 && vlr.recordId < 356) return false;
  vlr.data.assign(payload, payload + length);
  return true;
}

// VLRs and EVLRs: all kept but the extra-bytes description, which the writer regenerates, and waveform
// packets.
void readVariableLengthRecords(ByteReader& r, const LasHeader& h, std::size_t fileSize,
                               const std::string& path, PointCloud& cloud,
                               std::vector<ExtraBytesSlot>& extraSlots) {
  auto readAndKeep = [&](bool extended) {
    VariableLengthRecord vlr;
    if (!readRecord(r, extended, path, vlr)) return;
    if (vlr.userId == "LASF_Spec" && vlr.recordId == 4)
      parseExtraBytes(vlr.data, path, extraSlots);
    else
      cloud.metadata.vlrs.push_back(std::move(vlr));
  };
  r.seek(h.headerSize, "VLRs");
  for (std::size_t v = 0; v < h.vlrCount; ++v) {
    if (r.position() + kVlrHeaderSize > h.pointOffset) throw InputError(path, "VLRs run into the point data");
    readAndKeep(false);
  }
  if (h.evlrCount == 0 || h.evlrStart < h.pointOffset + h.count * h.recordLength || h.evlrStart >= fileSize)
    return;
  r.seek(std::size_t(h.evlrStart), "EVLRs");
  for (std::uint32_t v = 0; v < h.evlrCount; ++v) readAndKeep(true);
}

// Bytes past the described extra bytes are kept as plain uint8 values.
void completeExtraSlots(std::size_t extraBytes, const std::string& path,
                        std::vector<ExtraBytesSlot>& extraSlots) {
  std::size_t described = 0;
  for (const auto& s : extraSlots) described = std::max(described, s.offset + scalarSize(s.type));
  if (described > extraBytes)
    throw InputError(path, "extra bytes VLR describes more bytes than each record has");
  for (std::size_t b = described; b < extraBytes; ++b)
    extraSlots.push_back({"extra_byte_" + std::to_string(b), ScalarType::UInt8, b});
}

std::int32_t recordInt(const unsigned char* base, std::size_t recordLength, std::size_t i, std::size_t at) {
  std::int32_t v;
  std::memcpy(&v, base + i * recordLength + at, 4);
  return v;
}

// The origin: whole metres at the centre of the header bounds (when they make sense), else the first point.
std::array<double, 3> lasOrigin(const LasHeader& h, const unsigned char* base) {
  const double* bounds = h.bounds;
  double cx = 0.5 * (bounds[0] + bounds[1]), cy = 0.5 * (bounds[2] + bounds[3]),
         cz = 0.5 * (bounds[4] + bounds[5]);
  double fx = recordInt(base, h.recordLength, 0, 0) * h.scale[0] + h.offset[0],
         fy = recordInt(base, h.recordLength, 0, 4) * h.scale[1] + h.offset[1],
         fz = recordInt(base, h.recordLength, 0, 8) * h.scale[2] + h.offset[2];
  bool boundsSensible = bounds[0] >= bounds[1] && bounds[2] >= bounds[3] && std::isfinite(cx + cy + cz) &&
                        std::abs(fx - cx) < 1e6 && std::abs(fy - cy) < 1e6;
  return boundsSensible ? chooseOrigin(cx, cy, cz) : chooseOrigin(fx, fy, fz);
}

// The standard attributes without a core member, kept as extras: their places in cloud.extras, and then
// (once every extra is added: the vector grows) where their values go.
struct LasAttributeIndices {
  int numberOfReturns, scanDirection, edge, flags, channel, scanAngle, userData, sourceId, gps, red, green,
      blue, nir;
};
struct LasAttributeColumns {
  double *numberOfReturns, *scanDirection, *edge, *flags, *channel, *scanAngle, *userData, *sourceId, *gps,
      *red, *green, *blue, *nir;
};

LasAttributeIndices addStandardAttributes(PointCloud& cloud, int format, std::size_t n) {
  auto addExtra = [&](const char* name, ScalarType type) {
    cloud.extras.push_back({name, type, std::vector<double>(n, 0.0)});
    return int(cloud.extras.size() - 1);
  };
  LasAttributeIndices a;
  a.numberOfReturns = addExtra(kNumberOfReturns, ScalarType::UInt8);
  a.scanDirection = addExtra(kScanDirection, ScalarType::UInt8);
  a.edge = addExtra(kEdgeOfFlightLine, ScalarType::UInt8);
  a.flags = addExtra(kClassificationFlags, ScalarType::UInt8);
  a.channel = addExtra(kScannerChannel, ScalarType::UInt8);
  a.scanAngle = addExtra(kScanAngle, ScalarType::Float32);
  a.userData = addExtra(kUserData, ScalarType::UInt8);
  a.sourceId = addExtra(kPointSourceId, ScalarType::UInt16);
  a.gps = hasGpsTime(format) ? addExtra(kGpsTime, ScalarType::Float64) : -1;
  a.red = hasRgb(format) ? addExtra("red", ScalarType::UInt16) : -1;
  a.green = hasRgb(format) ? addExtra("green", ScalarType::UInt16) : -1;
  a.blue = hasRgb(format) ? addExtra("blue", ScalarType::UInt16) : -1;
  a.nir = hasNir(format) ? addExtra("nir", ScalarType::UInt16) : -1;
  return a;
}

LasAttributeColumns columnsOf(PointCloud& cloud, const LasAttributeIndices& a) {
  auto column = [&](int index) { return index >= 0 ? cloud.extras[index].values.data() : nullptr; };
  return {column(a.numberOfReturns),
          column(a.scanDirection),
          column(a.edge),
          column(a.flags),
          column(a.channel),
          column(a.scanAngle),
          column(a.userData),
          column(a.sourceId),
          column(a.gps),
          column(a.red),
          column(a.green),
          column(a.blue),
          column(a.nir)};
}

// One record's standard attributes beyond x y z and intensity (LAS 1.4 Tables 7 and 13).
void decodeStandardAttributes(const unsigned char* p, int format, std::size_t i, PointCloud& cloud,
                              const LasAttributeColumns& c) {
  auto u16 = [&](std::size_t at) {
    std::uint16_t v;
    std::memcpy(&v, p + at, 2);
    return v;
  };
  auto f64 = [&](std::size_t at) {
    double v;
    std::memcpy(&v, p + at, 8);
    return v;
  };
  if (format < 6) {
    const std::uint8_t bits = p[14], cls = p[15];
    cloud.returnNumber[i] = bits & 7;
    c.numberOfReturns[i] = (bits >> 3) & 7;
    c.scanDirection[i] = (bits >> 6) & 1;
    c.edge[i] = (bits >> 7) & 1;
    cloud.classification[i] = cls & 31;
    c.flags[i] = cls >> 5;  // synthetic, key-point, withheld
    c.scanAngle[i] = double(static_cast<std::int8_t>(p[16]));
    c.userData[i] = p[17];
    c.sourceId[i] = u16(18);
    if (c.gps) c.gps[i] = f64(20);
    if (c.red) {
      const std::size_t at = format == 2 ? 20 : 28;
      c.red[i] = u16(at);
      c.green[i] = u16(at + 2);
      c.blue[i] = u16(at + 4);
    }
    return;
  }
  const std::uint8_t returns = p[14], bits = p[15];
  cloud.returnNumber[i] = returns & 15;
  c.numberOfReturns[i] = returns >> 4;
  c.flags[i] = bits & 15;
  c.channel[i] = (bits >> 4) & 3;
  c.scanDirection[i] = (bits >> 6) & 1;
  c.edge[i] = (bits >> 7) & 1;
  cloud.classification[i] = p[16];
  c.userData[i] = p[17];
  std::int16_t angle;
  std::memcpy(&angle, p + 18, 2);
  c.scanAngle[i] = double(float(angle * 0.006));
  c.sourceId[i] = u16(20);
  c.gps[i] = f64(22);
  if (c.red) {
    c.red[i] = u16(30);
    c.green[i] = u16(32);
    c.blue[i] = u16(34);
  }
  if (c.nir) c.nir[i] = u16(36);
}

// Standard attributes that are zero throughout carry nothing (the writer writes zero for them): dropped to
// keep memory near the size of the points.
void dropEmptyStandardAttributes(PointCloud& cloud) {
  const std::vector<std::string> droppable = {
      kNumberOfReturns, kScanDirection, kEdgeOfFlightLine, kClassificationFlags, kScannerChannel, kScanAngle,
      kUserData,        kPointSourceId, kGpsTime};
  std::vector<ExtraField> kept;
  for (auto& field : cloud.extras) {
    bool drop = std::find(droppable.begin(), droppable.end(), field.name) != droppable.end() &&
                std::all_of(field.values.begin(), field.values.end(), [](double v) { return v == 0.0; });
    if (!drop) kept.push_back(std::move(field));
  }
  cloud.extras = std::move(kept);
}

}  // namespace

PointCloud readLas(const std::string& path) {
  const std::string data = readWholeFile(path);
  if (data.size() < 4 || data.compare(0, 4, "LASF") != 0)
    throw InputError(path, "not a LAS file (no LASF signature)");
  ByteReader r(data, path);
  const LasHeader h = readLasHeader(r, data.size(), path);
  PointCloud cloud;
  cloud.metadata.lasFileSourceId = h.fileSourceId;
  cloud.metadata.lasGlobalEncoding = h.globalEncoding;
  std::vector<ExtraBytesSlot> extraSlots;
  readVariableLengthRecords(r, h, data.size(), path, cloud, extraSlots);
  completeExtraSlots(h.recordLength - standardRecordSize(h.format), path, extraSlots);
  cloud.metadata.hasQuantization = true;
  cloud.metadata.scale = {h.scale[0], h.scale[1], h.scale[2]};
  cloud.metadata.offset = {h.offset[0], h.offset[1], h.offset[2]};
  cloud.metadata.lasPointFormat = h.format;
  const std::size_t n = std::size_t(h.count);
  const unsigned char* base = reinterpret_cast<const unsigned char*>(data.data()) + h.pointOffset;
  if (n > 0) cloud.origin = lasOrigin(h, base);
  cloud.points.resize(n);
  cloud.intensity.resize(n);
  cloud.returnNumber.resize(n);
  cloud.classification.resize(n);
  const LasAttributeIndices indices = addStandardAttributes(cloud, h.format, n);
  // Extra bytes named ring, time or segment fill the core attributes (our own LAS output round-trips).
  std::vector<FieldSetter> setters;
  for (const auto& slot : extraSlots)
    setters.emplace_back(cloud, slot.name, slot.scaled ? ScalarType::Float64 : slot.type, n);
  const LasAttributeColumns columns = columnsOf(cloud, indices);
  const double dx = h.offset[0] - cloud.origin[0], dy = h.offset[1] - cloud.origin[1],
               dz = h.offset[2] - cloud.origin[2];
  const std::size_t extraStart = standardRecordSize(h.format);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* p = base + i * h.recordLength;
    cloud.points[i] = {float(recordInt(base, h.recordLength, i, 0) * h.scale[0] + dx),
                       float(recordInt(base, h.recordLength, i, 4) * h.scale[1] + dy),
                       float(recordInt(base, h.recordLength, i, 8) * h.scale[2] + dz)};
    std::uint16_t intensity;
    std::memcpy(&intensity, p + 12, 2);
    cloud.intensity[i] = intensity;
    decodeStandardAttributes(p, h.format, i, cloud, columns);
    for (std::size_t k = 0; k < extraSlots.size(); ++k) {
      const auto& slot = extraSlots[k];
      double v = decodeScalar(p + extraStart + slot.offset, slot.type, false);
      setters[k].set(i, slot.scaled ? v * slot.scale + slot.offsetValue : v);
    }
  }
  dropEmptyStandardAttributes(cloud);
  return cloud;
}

namespace {

void putString(std::string& out, const std::string& text, std::size_t width) {
  std::string field = text.substr(0, width);
  field.resize(width, '\0');
  out += field;
}

template <typename T>
void putAt(std::string& out, std::size_t at, T value) {
  std::memcpy(&out[at], &value, sizeof(T));
}

// The point format written: the one asked for, else a legacy one for a GeoKeys-only source (LAS 1.4 point
// formats 6-10 must carry their coordinate reference as OGC WKT, so such a source keeps its GeoKeys in a
// legacy format), else 6 (7 with RGB, 8 with RGB and NIR).
int chooseLasFormat(const PointCloud& cloud, int requestedFormat, const std::string& path) {
  const bool rgb = cloud.findExtra("red") && cloud.findExtra("green") && cloud.findExtra("blue");
  const bool nirPresent = cloud.findExtra("nir") != nullptr;
  const auto hasRecord = [&](std::uint16_t id) {
    return std::any_of(
        cloud.metadata.vlrs.begin(), cloud.metadata.vlrs.end(),
        [&](const VariableLengthRecord& v) { return v.userId == "LASF_Projection" && v.recordId == id; });
  };
  const bool geoKeysOnly = hasRecord(34735) && !hasRecord(2112);
  int format = requestedFormat;
  if (format < 0 && geoKeysOnly) format = rgb ? 3 : 1;
  if (format < 0) format = nirPresent && rgb ? 8 : rgb ? 7 : 6;
  if (format >= 6 && geoKeysOnly)
    logWarning(path + ": the source's coordinate reference is GeoKeys only, which LAS 1.4 point format " +
               std::to_string(format) +
               " may not carry as such; written as they are (give no las-point-format "
               "to keep a legacy format)");
  if (standardRecordSize(format) == 0)
    throw UsageError("las-point-format must be 0, 1, 2, 3, 6, 7 or 8, not " + std::to_string(format));
  return format;
}

// The attributes the chosen format has no standard place for: they go to extra bytes.
std::vector<FieldView> extraBytesFields(const PointCloud& cloud, int format) {
  std::vector<std::string> standard = {kNumberOfReturns,     kScanDirection, kEdgeOfFlightLine,
                                       kClassificationFlags, kScanAngle,     kUserData,
                                       kPointSourceId};
  if (format >= 6) standard.push_back(kScannerChannel);
  if (hasGpsTime(format)) standard.push_back(kGpsTime);
  if (hasRgb(format)) standard.insert(standard.end(), {"red", "green", "blue"});
  if (hasNir(format)) standard.push_back("nir");
  auto isStandard = [&](const std::string& name) {
    return std::find(standard.begin(), standard.end(), name) != standard.end();
  };
  std::vector<FieldView> extraFields;
  for (const auto& view : listAttributes(cloud))
    if (view.name != "intensity" && view.name != "return" && view.name != "classification" &&
        !isStandard(view.name))
      extraFields.push_back(view);
  return extraFields;
}

// The standard attributes kept as extras (readLas's names), or null where the cloud has none.
struct LasAttributeSources {
  const ExtraField *numberOfReturns, *scanDirection, *edge, *flags, *channel, *scanAngle, *userData,
      *sourceId, *gps, *red, *green, *blue, *nir;
};

LasAttributeSources attributeSources(const PointCloud& cloud) {
  auto valueOf = [&](const char* name) -> const ExtraField* { return cloud.findExtra(name); };
  return {valueOf(kNumberOfReturns),
          valueOf(kScanDirection),
          valueOf(kEdgeOfFlightLine),
          valueOf(kClassificationFlags),
          valueOf(kScannerChannel),
          valueOf(kScanAngle),
          valueOf(kUserData),
          valueOf(kPointSourceId),
          valueOf(kGpsTime),
          valueOf("red"),
          valueOf("green"),
          valueOf("blue"),
          valueOf("nir")};
}

double valueAt(const ExtraField* f, std::size_t i) {
  return f ? f->values[i] : 0.0;
}
unsigned clampedUnsigned(double v, unsigned max) {
  return unsigned(std::clamp(std::nearbyint(v), 0.0, double(max)));
}

// Bytes 14 on of one record, after x y z and intensity (LAS 1.4 Tables 7 and 13). ret: the return number,
// clamped to what the format holds; cls: the class, 1 for codes a legacy format cannot hold (counted).
void encodeStandardAttributes(std::string& record, std::size_t i, int format, unsigned& ret, unsigned cls,
                              const LasAttributeSources& s, std::size_t& clampedClasses) {
  const auto get = valueAt;
  const auto toU = clampedUnsigned;
  if (format < 6) {
    ret = std::min(ret, 7u);
    if (cls > 31) {
      cls = 1;  // codes >= 32 exist only in formats 6-10 (docs/classes.md)
      ++clampedClasses;
    }
    record[14] = char((ret & 7) | (toU(get(s.numberOfReturns, i), 7) << 3) |
                      (toU(get(s.scanDirection, i), 1) << 6) | (toU(get(s.edge, i), 1) << 7));
    record[15] = char(cls | (toU(get(s.flags, i), 7) << 5));
    record[16] =
        char(static_cast<std::int8_t>(std::clamp(std::nearbyint(get(s.scanAngle, i)), -128.0, 127.0)));
    record[17] = char(toU(get(s.userData, i), 255));
    putAt<std::uint16_t>(record, 18, std::uint16_t(toU(get(s.sourceId, i), 65535)));
    if (hasGpsTime(format)) putAt<double>(record, 20, get(s.gps, i));
    if (hasRgb(format)) {
      std::size_t at = format == 2 ? 20 : 28;
      putAt<std::uint16_t>(record, at, std::uint16_t(toU(get(s.red, i), 65535)));
      putAt<std::uint16_t>(record, at + 2, std::uint16_t(toU(get(s.green, i), 65535)));
      putAt<std::uint16_t>(record, at + 4, std::uint16_t(toU(get(s.blue, i), 65535)));
    }
    return;
  }
  ret = std::min(ret, 15u);
  record[14] = char((ret & 15) | (toU(get(s.numberOfReturns, i), 15) << 4));
  record[15] = char(toU(get(s.flags, i), 15) | (toU(get(s.channel, i), 3) << 4) |
                    (toU(get(s.scanDirection, i), 1) << 6) | (toU(get(s.edge, i), 1) << 7));
  record[16] = char(cls);
  record[17] = char(toU(get(s.userData, i), 255));
  putAt<std::int16_t>(
      record, 18, std::int16_t(std::clamp(std::nearbyint(get(s.scanAngle, i) / 0.006), -30000.0, 30000.0)));
  putAt<std::uint16_t>(record, 20, std::uint16_t(toU(get(s.sourceId, i), 65535)));
  putAt<double>(record, 22, get(s.gps, i));
  if (hasRgb(format)) {
    putAt<std::uint16_t>(record, 30, std::uint16_t(toU(get(s.red, i), 65535)));
    putAt<std::uint16_t>(record, 32, std::uint16_t(toU(get(s.green, i), 65535)));
    putAt<std::uint16_t>(record, 34, std::uint16_t(toU(get(s.blue, i), 65535)));
  }
  if (hasNir(format)) putAt<std::uint16_t>(record, 36, std::uint16_t(toU(get(s.nir, i), 65535)));
}

// The point records, and what the header says of them.
struct LasPointBlock {
  std::string bytes;
  std::size_t written = 0;
  double minB[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, maxB[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  std::uint64_t byReturn[15] = {};
};

LasPointBlock encodeLasPoints(const PointCloud& cloud, int format, std::size_t recordLength,
                              const std::vector<FieldView>& extraFields, const std::array<double, 3>& scale,
                              const std::array<double, 3>& offset, const std::string& path) {
  const std::size_t n = cloud.size();
  std::size_t skippedInvalid = 0;
  for (const auto& p : cloud.points) skippedInvalid += !isFinitePoint(p);
  if (skippedInvalid)
    logWarning(path + ": " + std::to_string(skippedInvalid) +
               " points with NaN/Inf coordinates cannot be stored in LAS and are left out");
  LasPointBlock block;
  block.written = n - skippedInvalid;
  block.bytes.reserve(block.written * recordLength);
  std::size_t clampedClasses = 0;
  const LasAttributeSources sources = attributeSources(cloud);
  std::string record(recordLength, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    const Point3f& p = cloud.points[i];
    if (!isFinitePoint(p)) continue;
    std::fill(record.begin(), record.end(), '\0');
    const double world[3] = {cloud.origin[0] + double(p.x), cloud.origin[1] + double(p.y),
                             cloud.origin[2] + double(p.z)};
    for (int a = 0; a < 3; ++a) {
      double q = std::nearbyint((world[a] - offset[a]) / scale[a]);
      if (q < std::numeric_limits<std::int32_t>::min() || q > std::numeric_limits<std::int32_t>::max())
        throw UsageError(path + ": coordinates do not fit LAS integers at scale " + std::to_string(scale[a]));
      putAt<std::int32_t>(record, 4 * a, std::int32_t(q));
      double stored = q * scale[a] + offset[a];
      block.minB[a] = std::min(block.minB[a], stored);
      block.maxB[a] = std::max(block.maxB[a], stored);
    }
    putAt<std::uint16_t>(
        record, 12, std::uint16_t(cloud.intensity.empty() ? 0 : clampedUnsigned(cloud.intensity[i], 65535)));
    unsigned ret = cloud.returnNumber.empty() ? 1 : cloud.returnNumber[i];
    const unsigned cls = cloud.classification.empty() ? 0 : cloud.classification[i];
    encodeStandardAttributes(record, i, format, ret, cls, sources, clampedClasses);
    if (ret >= 1 && ret <= 15) ++block.byReturn[ret - 1];
    std::string encoded;
    for (const auto& f : extraFields) encodeScalar(encoded, f.get(i), f.type, false);
    std::memcpy(&record[standardRecordSize(format)], encoded.data(), encoded.size());
    block.bytes += record;
  }
  if (clampedClasses)
    logWarning(path + ": " + std::to_string(clampedClasses) +
               " points have class codes >= 32, written as 1 in legacy point format " +
               std::to_string(format));
  return block;
}

// The kept records, then our extra-bytes description. Records too long for a VLR become EVLRs (1.4).
void splitVariableLengthRecords(const PointCloud& cloud, bool legacy,
                                const std::vector<FieldView>& extraFields, const std::string& path,
                                std::vector<VariableLengthRecord>& vlrs,
                                std::vector<VariableLengthRecord>& evlrs) {
  for (const auto& vlr : cloud.metadata.vlrs) {
    if (vlr.data.size() <= 65535)
      vlrs.push_back(vlr);
    else if (!legacy)
      evlrs.push_back(vlr);
    else
      logWarning(path + ": record " + vlr.userId + "/" + std::to_string(vlr.recordId) +
                 " is too long for LAS 1.2 and is left out");
  }
  if (extraFields.empty()) return;
  VariableLengthRecord eb;
  eb.userId = "LASF_Spec";
  eb.recordId = 4;
  eb.description = "sieve extra attributes";
  eb.data.assign(extraFields.size() * kExtraBytesDescriptorSize, 0);
  for (std::size_t k = 0; k < extraFields.size(); ++k) {
    std::uint8_t* d = eb.data.data() + k * kExtraBytesDescriptorSize;
    d[2] = std::uint8_t(extraBytesCode(extraFields[k].type));
    std::string name = extraFields[k].name.substr(0, 32);
    std::memcpy(d + 4, name.data(), name.size());
  }
  vlrs.push_back(std::move(eb));
}

// A VLR (54-byte header, 16-bit length) or an EVLR (60-byte header, 64-bit length), then its data.
void appendRecord(std::string& out, const VariableLengthRecord& v, bool extended) {
  std::string h(extended ? kEvlrHeaderSize : kVlrHeaderSize, '\0');
  std::string user, description;
  putString(user, v.userId, 16);
  putString(description, v.description, 32);
  std::memcpy(&h[2], user.data(), 16);
  putAt<std::uint16_t>(h, 18, v.recordId);
  if (extended)
    putAt<std::uint64_t>(h, 20, std::uint64_t(v.data.size()));
  else
    putAt<std::uint16_t>(h, 20, std::uint16_t(v.data.size()));
  std::memcpy(&h[extended ? 28 : 22], description.data(), 32);
  out += h;
  out.append(reinterpret_cast<const char*>(v.data.data()), v.data.size());
}

// The public header block (LAS 1.2: 227 bytes; 1.4: 375).
std::string lasHeaderBlock(const PointCloud& cloud, int format, std::size_t recordLength,
                           const std::vector<VariableLengthRecord>& vlrs, std::size_t evlrCount,
                           const LasPointBlock& points, const std::array<double, 3>& scale,
                           const std::array<double, 3>& offset) {
  const bool legacy = format < 6;
  const std::size_t headerSize = legacy ? 227 : 375;
  std::size_t vlrBytes = 0;
  for (const auto& v : vlrs) vlrBytes += kVlrHeaderSize + v.data.size();
  const std::size_t pointOffset = headerSize + vlrBytes;
  std::string out(headerSize, '\0');
  std::memcpy(&out[0], "LASF", 4);
  putAt<std::uint16_t>(out, 4, cloud.metadata.lasFileSourceId);
  std::uint16_t encoding = cloud.metadata.lasGlobalEncoding & 0x0011;  // GPS time type and WKT bits
  for (const auto& v : vlrs)
    if (v.userId == "LASF_Projection" && v.recordId == 2112 && !legacy) encoding |= 0x10;
  if (legacy) encoding &= 0x0001;
  putAt<std::uint16_t>(out, 6, encoding);
  out[24] = 1;
  out[25] = legacy ? 2 : 4;
  {
    std::string ids;
    putString(ids, "sieve", 32);
    putString(ids, "sieve 0.1", 32);
    std::memcpy(&out[26], ids.data(), 64);
  }
  // Day and year of creation stay 0 so that the same input gives byte-identical files.
  putAt<std::uint16_t>(out, 94, std::uint16_t(headerSize));
  putAt<std::uint32_t>(out, 96, std::uint32_t(pointOffset));
  putAt<std::uint32_t>(out, 100, std::uint32_t(vlrs.size()));
  out[104] = char(format);
  putAt<std::uint16_t>(out, 105, std::uint16_t(recordLength));
  const bool legacyCounts = legacy;  // format 6+ in 1.4 must leave the legacy counts at 0
  putAt<std::uint32_t>(out, 107, legacyCounts ? std::uint32_t(points.written) : 0u);
  for (int k = 0; k < 5; ++k)
    putAt<std::uint32_t>(out, 111 + 4 * k, legacyCounts ? std::uint32_t(points.byReturn[k]) : 0u);
  for (int a = 0; a < 3; ++a) {
    putAt<double>(out, 131 + 8 * a, scale[a]);
    putAt<double>(out, 155 + 8 * a, offset[a]);
    putAt<double>(out, 179 + 16 * a, points.written ? points.maxB[a] : 0.0);
    putAt<double>(out, 187 + 16 * a, points.written ? points.minB[a] : 0.0);
  }
  if (!legacy) {
    std::uint64_t evlrStart = evlrCount == 0 ? 0 : pointOffset + points.bytes.size();
    putAt<std::uint64_t>(out, 227, 0);  // waveform data
    putAt<std::uint64_t>(out, 235, evlrStart);
    putAt<std::uint32_t>(out, 243, std::uint32_t(evlrCount));
    putAt<std::uint64_t>(out, 247, std::uint64_t(points.written));
    for (int k = 0; k < 15; ++k) putAt<std::uint64_t>(out, 255 + 8 * k, points.byReturn[k]);
  }
  return out;
}

}  // namespace

void writeLas(const PointCloud& cloud, const std::string& path, int requestedFormat) {
  const int format = chooseLasFormat(cloud, requestedFormat, path);
  const bool legacy = format < 6;
  if (legacy && cloud.size() > std::numeric_limits<std::uint32_t>::max())
    throw UsageError(path + ": too many points for LAS 1.2; use a point format of 6 or more");
  const std::vector<FieldView> extraFields = extraBytesFields(cloud, format);
  std::size_t extraSize = 0;
  for (const auto& f : extraFields) extraSize += scalarSize(f.type);
  const std::size_t recordLength = standardRecordSize(format) + extraSize;
  if (recordLength > 65535) throw UsageError(path + ": too many attributes for one LAS point record");
  // Quantisation: the source's scale/offset when known (exact round trip), else 1 mm about the origin.
  std::array<double, 3> scale = cloud.metadata.scale, offset = cloud.metadata.offset;
  if (!cloud.metadata.hasQuantization) {
    scale = {0.001, 0.001, 0.001};
    offset = cloud.origin;
  }
  const LasPointBlock points = encodeLasPoints(cloud, format, recordLength, extraFields, scale, offset, path);
  std::vector<VariableLengthRecord> vlrs, evlrs;
  splitVariableLengthRecords(cloud, legacy, extraFields, path, vlrs, evlrs);
  std::string out = lasHeaderBlock(cloud, format, recordLength, vlrs, evlrs.size(), points, scale, offset);
  for (const auto& v : vlrs) appendRecord(out, v, false);
  out += points.bytes;
  for (const auto& v : evlrs) appendRecord(out, v, true);
  AtomicFile file(path);
  file.write(out);
  file.commit();
}

}  // namespace sieve::io
