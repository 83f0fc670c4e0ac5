// PLY (ascii, binary little/big endian) with arbitrary scalar vertex properties; other elements and list
// properties are skipped. Writer: our output contract (README "Formats") — x y z float, then every attribute
// with its type, and "comment origin X Y Z" when the origin is not zero.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <sstream>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../core/format.h"
#include "binary.h"
#include "cloud_io.h"
#include "text.h"

namespace sieve::io {

namespace {

bool plyType(const std::string& name, ScalarType& type) {
  static const std::pair<const char*, ScalarType> kTypes[] = {
      {"char", ScalarType::Int8},      {"int8", ScalarType::Int8},       {"uchar", ScalarType::UInt8},
      {"uint8", ScalarType::UInt8},    {"short", ScalarType::Int16},     {"int16", ScalarType::Int16},
      {"ushort", ScalarType::UInt16},  {"uint16", ScalarType::UInt16},   {"int", ScalarType::Int32},
      {"int32", ScalarType::Int32},    {"uint", ScalarType::UInt32},     {"uint32", ScalarType::UInt32},
      {"float", ScalarType::Float32},  {"float32", ScalarType::Float32}, {"double", ScalarType::Float64},
      {"float64", ScalarType::Float64}};
  for (const auto& [n, t] : kTypes)
    if (name == n) {
      type = t;
      return true;
    }
  return false;
}

const char* plyTypeName(ScalarType type) {
  switch (type) {
    case ScalarType::Int8:
      return "char";
    case ScalarType::UInt8:
      return "uchar";
    case ScalarType::Int16:
      return "short";
    case ScalarType::UInt16:
      return "ushort";
    case ScalarType::Int32:
      return "int";
    case ScalarType::UInt32:
      return "uint";
    case ScalarType::Float32:
      return "float";
    default:
      return "double";  // PLY has no 64-bit integers
  }
}

ScalarType plyStorable(ScalarType type) {
  return (type == ScalarType::Int64 || type == ScalarType::UInt64) ? ScalarType::Float64 : type;
}

struct PlyProperty {
  std::string name;
  ScalarType type = ScalarType::Float32;
  bool isList = false;
  ScalarType countType = ScalarType::UInt8;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyEncoding { Ascii, Little, Big };

// The bytes of a binary list's items, read from its count; a count the rest of the file cannot hold is an
// error before it is multiplied (an 8-byte count near 2^64 would overflow).
std::size_t listBytes(ByteReader& reader, const PlyProperty& p, bool swap, const std::string& path) {
  const double count = decodeScalar(reader.pointer(scalarSize(p.countType), "PLY list"), p.countType, swap);
  if (count < 0) throw InputError(path, "negative PLY list length");
  if (count > double(reader.remaining() / scalarSize(p.type)))
    throw InputError(path, "a PLY list of " + formatFixed(count, 0) + " items is longer than the file");
  return std::size_t(count) * scalarSize(p.type);
}

// The header: encoding, elements with their properties, and the comments Sieve writes (origin, organised).
struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
  std::array<double, 3> origin{0, 0, 0};
  std::uint32_t organisedWidth = 0, organisedHeight = 0;
  std::size_t bodyStart = 0;
};

PlyProperty parsePlyProperty(std::istringstream& words, const std::function<void(const std::string&)>& bad) {
  PlyProperty property;
  std::string type;
  words >> type;
  if (type == "list") {
    std::string countType, itemType;
    words >> countType >> itemType >> property.name;
    property.isList = true;
    if (!plyType(countType, property.countType) || !plyType(itemType, property.type))
      bad("unknown list type '" + countType + " " + itemType + "'");
    if (!isIntegerType(property.countType)) bad("list count type must be an integer");
  } else {
    words >> property.name;
    if (!plyType(type, property.type)) bad("unknown property type '" + type + "'");
  }
  if (property.name.empty()) bad("property without a name");
  return property;
}

// One header line into `h`; sets haveFormat at the format line.
void parsePlyHeaderLine(const std::string& keyword, std::istringstream& words, PlyHeader& h, bool& haveFormat,
                        const std::function<void(const std::string&)>& bad) {
  if (keyword == "comment") {
    std::string what;
    words >> what;
    if (what == "origin") {
      double x, y, z;
      if (!(words >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        bad("bad 'comment origin' line");
      h.origin = {x, y, z};
    } else if (what == "organised") {
      if (!(words >> h.organisedWidth >> h.organisedHeight)) bad("bad 'comment organised' line");
    }
  } else if (keyword == "format") {
    std::string kind, version;
    words >> kind >> version;
    if (kind == "ascii")
      h.encoding = PlyEncoding::Ascii;
    else if (kind == "binary_little_endian")
      h.encoding = PlyEncoding::Little;
    else if (kind == "binary_big_endian")
      h.encoding = PlyEncoding::Big;
    else
      bad("unknown format '" + kind + "'");
    haveFormat = true;
  } else if (keyword == "element") {
    PlyElement element;
    std::string count;
    words >> element.name >> count;
    if (!parseUnsigned(count, element.count)) bad("bad element count '" + count + "'");
    h.elements.push_back(element);
  } else if (keyword == "property") {
    if (h.elements.empty()) bad("property before any element");
    h.elements.back().properties.push_back(parsePlyProperty(words, bad));
  } else {
    bad("unknown keyword '" + keyword + "'");
  }
}

PlyHeader readPlyHeader(const std::string& data, const std::string& path) {
  if (data.compare(0, 3, "ply") != 0 || data.size() < 4 || (data[3] != '\n' && data[3] != '\r'))
    throw InputError(path, "not a PLY file (no 'ply' magic line)");
  std::size_t headerEnd = data.find("end_header");
  if (headerEnd == std::string::npos) throw InputError(path, "PLY header has no end_header");
  std::size_t bodyStart = data.find('\n', headerEnd);
  if (bodyStart == std::string::npos) throw InputError(path, "truncated after end_header");
  PlyHeader h;
  h.bodyStart = bodyStart + 1;
  bool haveFormat = false;
  std::istringstream header(data.substr(0, headerEnd));
  std::string line;
  int lineNumber = 0;
  while (std::getline(header, line)) {
    ++lineNumber;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    auto bad = [&](const std::string& why) {
      throw InputError(path, "PLY header line " + std::to_string(lineNumber) + ": " + why);
    };
    if (keyword.empty() || keyword == "ply" || keyword == "obj_info") continue;
    parsePlyHeaderLine(keyword, words, h, haveFormat, bad);
  }
  if (!haveFormat) throw InputError(path, "PLY header has no format line");
  return h;
}

// Where the body is read: binary through the byte reader, ascii through the text cursor.
struct PlyBody {
  ByteReader reader;
  TextCursor text;
  PlyEncoding encoding;
  bool swap;
  std::size_t position() const {
    return encoding == PlyEncoding::Ascii ? text.position() : reader.position();
  }
};

// An element's count checked against the bytes left before anything is allocated for it.
void checkElementCount(const PlyElement& element, const PlyBody& body, std::size_t fileSize,
                       const std::string& path) {
  std::size_t minRecord = 0;
  for (const auto& p : element.properties)
    minRecord += p.isList ? scalarSize(p.countType) : scalarSize(p.type);
  const std::size_t remaining = fileSize - body.position();
  const std::size_t perItem = body.encoding == PlyEncoding::Ascii
                                  ? 2 * std::max<std::size_t>(1, element.properties.size()) - 1
                                  : minRecord;
  if (element.count > 0 && perItem > 0 && element.count > (remaining + 1) / perItem)
    throw InputError(path, "header says " + std::to_string(element.count) + " " + element.name +
                               " elements but the file is too short for them");
}

void skipPlyElement(const PlyElement& element, PlyBody& body, const std::string& path) {
  // An element without properties has empty records: nothing to read however large its count (a count near
  // 2^64 would otherwise loop for ever).
  if (element.properties.empty()) return;
  for (std::size_t i = 0; i < element.count; ++i) {
    if (body.encoding == PlyEncoding::Ascii) {
      body.text.skipLine();
      continue;
    }
    for (const auto& p : element.properties) {
      if (p.isList) {
        body.reader.skip(listBytes(body.reader, p, body.swap, path), "PLY list");
      } else {
        body.reader.skip(scalarSize(p.type), "PLY element");
      }
    }
  }
}

// One vertex's property values (lists skipped).
void readVertexValues(const PlyElement& element, PlyBody& body, const std::string& path,
                      std::vector<double>& values) {
  if (body.encoding == PlyEncoding::Ascii) {
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const auto& p = element.properties[k];
      if (p.isList) {
        std::size_t count = 0;
        if (!parseUnsigned(body.text.token("PLY list length"), count))
          throw InputError(path, "bad PLY list length");
        for (std::size_t c = 0; c < count; ++c) body.text.token("PLY list item");
        continue;
      }
      values[k] = body.text.number("PLY vertex value");
    }
    body.text.skipLine();
    return;
  }
  for (std::size_t k = 0; k < element.properties.size(); ++k) {
    const auto& p = element.properties[k];
    if (p.isList) {
      body.reader.skip(listBytes(body.reader, p, body.swap, path), "PLY list");
      continue;
    }
    values[k] = decodeScalar(body.reader.pointer(scalarSize(p.type), "PLY vertex data"), p.type, body.swap);
  }
}

// The vertex element: x y z relative to the origin (the comment's, else whole metres near the first vertex
// when the coordinates are doubles), every other scalar property an attribute.
void readPlyVertices(const PlyElement& element, PlyBody& body, const std::string& path, PointCloud& cloud) {
  int xi = -1, yi = -1, zi = -1;
  for (std::size_t k = 0; k < element.properties.size(); ++k) {
    const auto& name = element.properties[k].name;
    if (element.properties[k].isList) continue;
    if (name == "x") xi = int(k);
    if (name == "y") yi = int(k);
    if (name == "z") zi = int(k);
  }
  if (xi < 0 || yi < 0 || zi < 0) throw InputError(path, "PLY vertex element has no x, y and z properties");
  const bool doubleCoordinates = element.properties[xi].type == ScalarType::Float64 ||
                                 element.properties[yi].type == ScalarType::Float64;
  const std::size_t n = element.count;
  cloud.points.resize(n);
  std::vector<int> setterOf(element.properties.size(), -1);
  std::vector<FieldSetter> setters;
  for (std::size_t k = 0; k < element.properties.size(); ++k) {
    const auto& p = element.properties[k];
    if (p.isList || int(k) == xi || int(k) == yi || int(k) == zi) continue;
    setterOf[k] = int(setters.size());
    setters.emplace_back(cloud, p.name, p.type, n);
  }
  const bool originFromComment = cloud.origin != std::array<double, 3>{0, 0, 0};
  std::vector<double> values(element.properties.size());
  for (std::size_t i = 0; i < n; ++i) {
    readVertexValues(element, body, path, values);
    if (i == 0 && doubleCoordinates && !originFromComment)
      cloud.origin = chooseOrigin(values[xi], values[yi], values[zi]);
    cloud.points[i] = {float(values[xi] - (originFromComment ? 0 : cloud.origin[0])),
                       float(values[yi] - (originFromComment ? 0 : cloud.origin[1])),
                       float(values[zi] - (originFromComment ? 0 : cloud.origin[2]))};
    for (std::size_t k = 0; k < element.properties.size(); ++k)
      if (setterOf[k] >= 0) setters[setterOf[k]].set(i, values[k]);
  }
}

}  // namespace

PointCloud readPly(const std::string& path) {
  const std::string data = readWholeFile(path);
  const PlyHeader h = readPlyHeader(data, path);
  PointCloud cloud;
  cloud.origin = h.origin;
  const bool swap = h.encoding == PlyEncoding::Big;
  PlyBody body{ByteReader(data, path, swap), TextCursor(data, h.bodyStart, path), h.encoding, swap};
  body.reader.seek(h.bodyStart, "PLY body");
  bool haveVertices = false;
  for (const PlyElement& element : h.elements) {
    checkElementCount(element, body, data.size(), path);
    if (element.name == "vertex" && !haveVertices) {
      haveVertices = true;
      readPlyVertices(element, body, path, cloud);
    } else {
      skipPlyElement(element, body, path);
    }
  }
  if (!haveVertices) throw InputError(path, "PLY file has no vertex element");
  if (h.organisedHeight > 1 && std::size_t(h.organisedWidth) * h.organisedHeight == cloud.size()) {
    cloud.width = h.organisedWidth;
    cloud.height = h.organisedHeight;
  }
  return cloud;
}

namespace {

// The body goes out in chunks of about 8 MB: the file is never held whole in memory.
constexpr std::size_t kPlyChunkBytes = std::size_t(8) << 20;

PlyEncoding plyEncodingFromName(const std::string& name) {
  if (name == "binary" || name == "binary-little-endian") return PlyEncoding::Little;
  if (name == "binary-big-endian") return PlyEncoding::Big;
  if (name == "ascii") return PlyEncoding::Ascii;
  throw UsageError("ply-encoding must be binary, binary-big-endian or ascii, not '" + name + "'");
}

std::string plyHeader(const PointCloud& cloud, const std::vector<FieldView>& fields, PlyEncoding encoding) {
  std::string out = "ply\nformat ";
  out += encoding == PlyEncoding::Ascii    ? "ascii"
         : encoding == PlyEncoding::Little ? "binary_little_endian"
                                           : "binary_big_endian";
  out += " 1.0\ncomment written by sieve\n";
  if (cloud.origin != std::array<double, 3>{0, 0, 0}) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "comment origin %.17g %.17g %.17g\n", cloud.origin[0], cloud.origin[1],
                  cloud.origin[2]);
    out += buf;
  }
  if (cloud.isOrganised())
    out += "comment organised " + std::to_string(cloud.width) + " " + std::to_string(cloud.height) + "\n";
  out += "element vertex " + std::to_string(cloud.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  for (const auto& f : fields) out += std::string("property ") + plyTypeName(f.type) + " " + f.name + "\n";
  out += "end_header\n";
  return out;
}

// `out` holds the header; the rows follow it, one line per point.
void writePlyAsciiBody(const PointCloud& cloud, const std::vector<FieldView>& fields, std::string& out,
                       AtomicFile& file) {
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    appendFloat(out, p.x);
    out += ' ';
    appendFloat(out, p.y);
    out += ' ';
    appendFloat(out, p.z);
    for (const auto& f : fields) {
      out += ' ';
      appendValue(out, f.get(i), f.type);
    }
    out += '\n';
    if (out.size() >= kPlyChunkBytes) {
      file.write(out);
      out.clear();
    }
  }
  file.write(out);
}

// Binary records: the points' and the core attributes' own bytes (each of these types is stored as it is
// held), byte-swapped for big-endian files; extras, held as doubles, are converted to their declared type.
void writePlyBinaryBody(const PointCloud& cloud, const std::vector<FieldView>& fields, bool swap,
                        AtomicFile& file) {
  struct RecordField {
    const unsigned char* raw;  // native values, or nullptr for one converted value by value
    std::size_t size;
  };
  std::vector<RecordField> recordFields;
  std::size_t record = 3 * sizeof(float);
  for (const auto& f : fields) {
    const std::size_t size = scalarSize(plyStorable(f.type));
    const bool storedAsHeld = !f.isExtra && plyStorable(f.type) == f.type;
    recordFields.push_back({storedAsHeld ? static_cast<const unsigned char*>(f.data) : nullptr, size});
    record += size;
  }
  std::string converted;  // one extra value
  std::vector<unsigned char> chunk(std::max<std::size_t>(record, kPlyChunkBytes / record * record));
  unsigned char* at = chunk.data();
  auto put = [&](const unsigned char* bytes, std::size_t size) {
    if (swap)
      for (std::size_t b = 0; b < size; ++b) at[b] = bytes[size - 1 - b];
    else
      std::memcpy(at, bytes, size);
    at += size;
  };
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float xyz[3] = {cloud.points[i].x, cloud.points[i].y, cloud.points[i].z};
    for (const float& v : xyz) put(reinterpret_cast<const unsigned char*>(&v), sizeof(float));
    for (std::size_t k = 0; k < fields.size(); ++k) {
      const RecordField& f = recordFields[k];
      if (f.raw) {
        put(f.raw + i * f.size, f.size);
      } else {
        converted.clear();
        encodeScalar(converted, fields[k].get(i), plyStorable(fields[k].type), swap);
        std::memcpy(at, converted.data(), f.size);
        at += f.size;
      }
    }
    if (std::size_t(at - chunk.data()) + record > chunk.size()) {
      file.write(chunk.data(), std::size_t(at - chunk.data()));
      at = chunk.data();
    }
  }
  file.write(chunk.data(), std::size_t(at - chunk.data()));
}

}  // namespace

void writePly(const PointCloud& cloud, const std::string& path, const std::string& encodingName) {
  const PlyEncoding encoding = plyEncodingFromName(encodingName);
  const auto fields = listAttributes(cloud);
  std::string out = plyHeader(cloud, fields, encoding);
  AtomicFile file(path);
  if (encoding == PlyEncoding::Ascii) {
    writePlyAsciiBody(cloud, fields, out, file);
  } else {
    file.write(out);
    writePlyBinaryBody(cloud, fields, encoding == PlyEncoding::Big, file);
  }
  file.commit();
}

}  // namespace sieve::io
