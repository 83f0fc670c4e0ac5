// PCD v0.6/0.7: ascii, binary and binary_compressed (LZF, field-major), any fields, organised clouds kept
// organised. Our own reader, so a hostile header cannot make it allocate or read past the file.
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "binary.h"
#include "cloud_io.h"
#include "lzf.h"
#include "text.h"

namespace sieve::io {

namespace {

struct PcdField {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  ScalarType scalar = ScalarType::Float32;
  std::size_t offset = 0;  // in a point record
};

bool pcdScalar(char type, std::size_t size, ScalarType& out) {
  switch (type) {
    case 'I':
      if (size == 1)
        out = ScalarType::Int8;
      else if (size == 2)
        out = ScalarType::Int16;
      else if (size == 4)
        out = ScalarType::Int32;
      else if (size == 8)
        out = ScalarType::Int64;
      else
        return false;
      return true;
    case 'U':
      if (size == 1)
        out = ScalarType::UInt8;
      else if (size == 2)
        out = ScalarType::UInt16;
      else if (size == 4)
        out = ScalarType::UInt32;
      else if (size == 8)
        out = ScalarType::UInt64;
      else
        return false;
      return true;
    case 'F':
      if (size == 4)
        out = ScalarType::Float32;
      else if (size == 8)
        out = ScalarType::Float64;
      else
        return false;
      return true;
  }
  return false;
}

void pcdTypeOf(ScalarType t, char& type, std::size_t& size) {
  size = scalarSize(t);
  const bool isSigned =
      t == ScalarType::Int8 || t == ScalarType::Int16 || t == ScalarType::Int32 || t == ScalarType::Int64;
  type = !isIntegerType(t) ? 'F' : isSigned ? 'I' : 'U';
}

bool isPackedColour(const std::string& name) {
  return name == "rgb" || name == "rgba";
}

// The header (PCL's PCD v0.7): fields with their sizes, types and counts, the organisation, the point count
// and the encoding; `body` is where the data begin.
struct PcdHeader {
  std::vector<PcdField> fields;
  std::size_t width = 0, height = 1, points = 0, recordSize = 0, body = 0;
  std::string encoding;
  int xi = -1, yi = -1, zi = -1;  // the fields x, y, z
};

// One header line's keyword and values into `h`; false at DATA (the header's end).
bool parsePcdHeaderLine(const std::string& key, const std::vector<std::string>& values, PcdHeader& h,
                        bool& sawHeader, bool& haveWidth, bool& havePoints,
                        const std::function<void(const std::string&)>& bad, const std::string& path) {
  if (key == "VERSION") {
    sawHeader = true;
  } else if (key == "FIELDS" || key == "COLUMNS") {
    sawHeader = true;
    h.fields.clear();
    for (const auto& v : values) h.fields.push_back({v});
  } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
    if (values.size() != h.fields.size())
      bad(key + " has " + std::to_string(values.size()) + " entries for " + std::to_string(h.fields.size()) +
          " fields");
    for (std::size_t k = 0; k < h.fields.size(); ++k) {
      if (key == "TYPE") {
        if (values[k].size() != 1) bad("bad TYPE '" + values[k] + "'");
        h.fields[k].type = values[k][0];
      } else {
        std::size_t v;
        if (!parseUnsigned(values[k], v) || v == 0 || v > 4096) bad("bad " + key + " '" + values[k] + "'");
        (key == "SIZE" ? h.fields[k].size : h.fields[k].count) = v;
      }
    }
  } else if (key == "WIDTH") {
    if (values.size() != 1 || !parseUnsigned(values[0], h.width)) bad("bad WIDTH");
    haveWidth = true;
  } else if (key == "HEIGHT") {
    if (values.size() != 1 || !parseUnsigned(values[0], h.height) || h.height == 0) bad("bad HEIGHT");
  } else if (key == "POINTS") {
    if (values.size() != 1 || !parseUnsigned(values[0], h.points)) bad("bad POINTS");
    havePoints = true;
  } else if (key == "VIEWPOINT") {
    // Recorded by PCL for the acquisition pose; Sieve clouds are already in the sensor/map frame.
  } else if (key == "DATA") {
    if (values.size() != 1) bad("bad DATA line");
    h.encoding = values[0];
    return false;
  } else {
    if (!sawHeader) throw InputError(path, "not a PCD file (no VERSION/FIELDS header)");
    bad("unknown header keyword '" + key + "'");
  }
  return true;
}

// The record layout: each field's scalar type and offset, and where x, y and z are.
void layOutPcdRecord(PcdHeader& h, const std::string& path) {
  // Every scalar of a record becomes an attribute (with its setter) before any point is read: bound them by
  // the header alone, whatever POINTS says. PCL's widest descriptors (ESF 640, SHOT 352 + 9) fit with room.
  constexpr std::size_t kMaxScalarsPerPoint = 65536;
  std::size_t scalars = 0;
  for (const auto& f : h.fields) {
    if (f.count > kMaxScalarsPerPoint - scalars)
      throw InputError(path, "PCD header declares more than " + std::to_string(kMaxScalarsPerPoint) +
                                 " values per point (FIELDS x COUNT)");
    scalars += f.count;
  }
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    auto& f = h.fields[k];
    if (!pcdScalar(f.type, f.size, f.scalar))
      throw InputError(path, "unknown PCD field type " + std::string(1, f.type) + std::to_string(f.size) +
                                 " for '" + f.name + "'");
    f.offset = h.recordSize;
    h.recordSize += f.size * f.count;
    if (f.count == 1 && f.name == "x") h.xi = int(k);
    if (f.count == 1 && f.name == "y") h.yi = int(k);
    if (f.count == 1 && f.name == "z") h.zi = int(k);
  }
  if (h.xi < 0 || h.yi < 0 || h.zi < 0) throw InputError(path, "PCD file has no x, y and z fields");
}

PcdHeader readPcdHeader(const std::string& data, const std::string& path) {
  PcdHeader h;
  bool havePoints = false, haveWidth = false, sawHeader = false;
  std::size_t pos = 0;
  int lineNumber = 0;
  while (pos < data.size()) {
    std::size_t end = data.find('\n', pos);
    if (end == std::string::npos) end = data.size();
    std::string line = data.substr(pos, end - pos);
    pos = end + 1;
    ++lineNumber;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    auto bad = [&](const std::string& why) {
      throw InputError(path, "PCD header line " + std::to_string(lineNumber) + ": " + why);
    };
    std::vector<std::string> values;
    for (std::string w; words >> w;) values.push_back(w);
    if (!parsePcdHeaderLine(key, values, h, sawHeader, haveWidth, havePoints, bad, path)) break;
  }
  if (h.encoding.empty())
    throw InputError(path, sawHeader ? "PCD header has no DATA line" : "not a PCD file");
  if (h.fields.empty()) throw InputError(path, "PCD header has no FIELDS");
  if (!haveWidth) throw InputError(path, "PCD header has no WIDTH");
  if (!havePoints) h.points = h.width * h.height;
  if (h.width > 0 && h.height > 0 && h.points != h.width * h.height)
    throw InputError(path, "PCD header counts disagree: POINTS " + std::to_string(h.points) +
                               " but WIDTH x HEIGHT = " + std::to_string(h.width) + " x " +
                               std::to_string(h.height));
  layOutPcdRecord(h, path);
  h.body = pos <= data.size() ? pos : data.size();
  return h;
}

// binary_compressed: LZF of the records field by field, turned back into row-major records.
std::string decompressPcdRecords(const std::string& data, const PcdHeader& h, const std::string& path) {
  ByteReader reader(data, path);
  reader.seek(h.body, "compressed header");
  std::uint32_t compressedSize = reader.read<std::uint32_t>("compressed size");
  std::uint32_t rawSize = reader.read<std::uint32_t>("uncompressed size");
  if (compressedSize > reader.remaining()) throw InputError(path, "truncated compressed data");
  if (h.points != 0 && h.recordSize > std::numeric_limits<std::size_t>::max() / h.points)
    throw InputError(path, "PCD POINTS too large");
  if (std::size_t(rawSize) != h.points * h.recordSize)
    throw InputError(path, "compressed data decodes to " + std::to_string(rawSize) + " bytes, header needs " +
                               std::to_string(h.points * h.recordSize));
  // LZF expands at most ~88x; a larger claim is a lie, caught before allocating for it.
  if (rawSize > std::size_t(compressedSize) * 100 + 1024)
    throw InputError(path, "compressed size is implausibly small");
  std::string fieldMajor(rawSize, '\0');
  const auto* in = reinterpret_cast<const unsigned char*>(data.data() + reader.position());
  if (rawSize &&
      !lzfDecompress(in, compressedSize, reinterpret_cast<unsigned char*>(fieldMajor.data()), rawSize))
    throw InputError(path, "corrupt LZF data");
  std::string decompressed(rawSize, '\0');
  std::size_t fieldStart = 0;
  for (const auto& f : h.fields) {
    std::size_t bytes = f.size * f.count;
    for (std::size_t i = 0; i < h.points; ++i)
      std::memcpy(&decompressed[i * h.recordSize + f.offset], &fieldMajor[fieldStart + i * bytes], bytes);
    fieldStart += bytes * h.points;
  }
  return decompressed;
}

// The raw row-major records of the binary encodings (null for ascii), after checking the data can hold the
// header's points.
const unsigned char* pcdRecords(const std::string& data, const PcdHeader& h, const std::string& path,
                                std::string& decompressed) {
  const std::size_t available = data.size() - h.body;
  if (h.encoding == "binary") {
    if (h.points > available / h.recordSize)
      throw InputError(path, "header says " + std::to_string(h.points) + " points of " +
                                 std::to_string(h.recordSize) + " bytes but only " +
                                 std::to_string(available) + " bytes follow");
    return reinterpret_cast<const unsigned char*>(data.data() + h.body);
  }
  if (h.encoding == "binary_compressed") {
    decompressed = decompressPcdRecords(data, h, path);
    return reinterpret_cast<const unsigned char*>(decompressed.data());
  }
  if (h.encoding == "ascii") {
    std::size_t tokens = 0;
    for (const auto& f : h.fields) tokens += f.count;
    if (h.points > (available + 1) / (2 * tokens))
      throw InputError(
          path, "header says " + std::to_string(h.points) + " points but the file is too short for them");
    return nullptr;
  }
  throw InputError(path, "unknown PCD DATA encoding '" + h.encoding + "'");
}

// One scalar of a record: a coordinate, an attribute (its setter) or PCL's "_" padding.
struct PcdSlot {
  int setter;
  std::size_t offset;
  ScalarType type;
  bool coordinate;
  int axis;
};

// One setter per scalar (fields with COUNT > 1 become name_0, name_1, ...; PCL's "_" padding is dropped).
std::vector<PcdSlot> pcdSlots(const PcdHeader& h, PointCloud& cloud, std::vector<FieldSetter>& setters) {
  std::vector<PcdSlot> slots;
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    const auto& f = h.fields[k];
    for (std::size_t c = 0; c < f.count; ++c) {
      PcdSlot slot{-1, f.offset + c * f.size, f.scalar, false, 0};
      if (int(k) == h.xi || int(k) == h.yi || int(k) == h.zi) {
        slot.coordinate = true;
        slot.axis = int(k) == h.xi ? 0 : int(k) == h.yi ? 1 : 2;
      } else if (f.name != "_") {
        std::string name = f.count == 1 ? f.name : f.name + "_" + std::to_string(c);
        ScalarType type = f.scalar;
        // Packed colour is a float whose bits are 8-bit channels; keep the bits, not the (often NaN) value.
        if (isPackedColour(f.name) && f.scalar == ScalarType::Float32) type = ScalarType::UInt32;
        slot.setter = int(setters.size());
        slot.type = type;
        setters.emplace_back(cloud, name, type, h.points);
      }
      slots.push_back(slot);
    }
  }
  return slots;
}

}  // namespace

PointCloud readPcd(const std::string& path) {
  const std::string data = readWholeFile(path);
  const PcdHeader h = readPcdHeader(data, path);
  std::string decompressed;
  const unsigned char* records = pcdRecords(data, h, path, decompressed);
  PointCloud cloud;
  cloud.points.resize(h.points);
  std::vector<FieldSetter> setters;
  const std::vector<PcdSlot> slots = pcdSlots(h, cloud, setters);
  const bool doubleCoordinates = h.fields[std::size_t(h.xi)].scalar == ScalarType::Float64;
  TextCursor text(data, h.body, path);
  for (std::size_t i = 0; i < h.points; ++i) {
    double xyz[3] = {0, 0, 0};
    for (const auto& slot : slots) {
      double v;
      if (records)
        v = decodeScalar(records + i * h.recordSize + slot.offset, slot.type, false);
      else
        v = text.number("PCD point data");
      if (slot.coordinate)
        xyz[slot.axis] = v;
      else if (slot.setter >= 0)
        setters[slot.setter].set(i, v);
    }
    if (!records) text.skipLine();
    if (i == 0 && doubleCoordinates) cloud.origin = chooseOrigin(xyz[0], xyz[1], xyz[2]);
    cloud.points[i] = {float(xyz[0] - cloud.origin[0]), float(xyz[1] - cloud.origin[1]),
                       float(xyz[2] - cloud.origin[2])};
  }
  if (h.height > 1) {
    cloud.width = std::uint32_t(h.width);
    cloud.height = std::uint32_t(h.height);
  }
  return cloud;
}

void writePcd(const PointCloud& cloud, const std::string& path, const std::string& encoding) {
  if (encoding != "ascii" && encoding != "binary" && encoding != "binary_compressed")
    throw UsageError("pcd-encoding must be ascii, binary or binary_compressed, not '" + encoding + "'");
  const auto attributes = listAttributes(cloud);
  const bool shifted = cloud.origin != std::array<double, 3>{0, 0, 0};
  // PCD has no origin: shifted clouds are written with double coordinates so nothing is lost.
  const ScalarType coordType = shifted ? ScalarType::Float64 : ScalarType::Float32;
  struct Column {
    std::string name;
    ScalarType type;
    const FieldView* view;
    int axis;
  };
  std::vector<Column> columns = {
      {"x", coordType, nullptr, 0}, {"y", coordType, nullptr, 1}, {"z", coordType, nullptr, 2}};
  for (const auto& a : attributes) columns.push_back({a.name, a.type, &a, -1});

  std::string out = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (const auto& c : columns) out += " " + c.name;
  std::string sizes = "SIZE", types = "TYPE", counts = "COUNT";
  std::size_t recordSize = 0;
  for (const auto& c : columns) {
    char type;
    std::size_t size;
    pcdTypeOf(c.type, type, size);
    if (isPackedColour(c.name) && c.type == ScalarType::UInt32) type = 'F';
    sizes += " " + std::to_string(size);
    types += std::string(" ") + type;
    counts += " 1";
    recordSize += size;
  }
  const bool organised = cloud.isOrganised();
  out += "\n" + sizes + "\n" + types + "\n" + counts + "\n";
  out += "WIDTH " + std::to_string(organised ? cloud.width : cloud.size()) + "\n";
  out += "HEIGHT " + std::to_string(organised ? cloud.height : 1) + "\n";
  out += "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(cloud.size()) + "\nDATA " + encoding + "\n";

  auto value = [&](const Column& c, std::size_t i) -> double {
    if (c.axis >= 0) {
      const auto& p = cloud.points[i];
      float f = c.axis == 0 ? p.x : c.axis == 1 ? p.y : p.z;
      return shifted ? cloud.origin[c.axis] + double(f) : double(f);
    }
    return c.view->get(i);
  };
  if (encoding == "ascii") {
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      for (std::size_t k = 0; k < columns.size(); ++k) {
        if (k) out += ' ';
        appendValue(out, value(columns[k], i), columns[k].type);
      }
      out += '\n';
    }
  } else if (encoding == "binary") {
    out.reserve(out.size() + recordSize * cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i)
      for (const auto& c : columns) encodeScalar(out, value(c, i), c.type, false);
  } else {
    std::string fieldMajor;
    fieldMajor.reserve(recordSize * cloud.size());
    for (const auto& c : columns)
      for (std::size_t i = 0; i < cloud.size(); ++i) encodeScalar(fieldMajor, value(c, i), c.type, false);
    std::string compressed =
        lzfCompress(reinterpret_cast<const unsigned char*>(fieldMajor.data()), fieldMajor.size());
    appendLittle<std::uint32_t>(out, std::uint32_t(compressed.size()));
    appendLittle<std::uint32_t>(out, std::uint32_t(fieldMajor.size()));
    out += compressed;
  }
  AtomicFile file(path);
  file.write(out);
  file.commit();
}

}  // namespace sieve::io
