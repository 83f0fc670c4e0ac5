// ASCII point lists (.xyz .txt .csv .asc .pts): x y z [intensity] [more], separated by whitespace, commas or
// semicolons. Leading lines that are not numbers are headers; a header that names every column (with or
// without a leading # or //) gives the column names. `columns` overrides them ("skip" drops a column).
#include <algorithm>
#include <cctype>
#include <cmath>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "cloud_io.h"
#include "text.h"

namespace sieve::io {

namespace {

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() &&
           (std::isspace(static_cast<unsigned char>(line[i])) || line[i] == ',' || line[i] == ';'))
      ++i;
    if (i >= line.size()) break;
    std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i])) && line[i] != ',' &&
           line[i] != ';')
      ++i;
    out.push_back(line.substr(start, i - start));
  }
  return out;
}

int decimalsOf(std::string_view token) {
  auto dot = token.find('.');
  if (dot == std::string_view::npos) return 0;
  std::size_t end = dot + 1;
  while (end < token.size() && std::isdigit(static_cast<unsigned char>(token[end]))) ++end;
  return int(end - dot - 1);
}

std::string lowerCase(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

}  // namespace

namespace {

bool namesXyzOnce(const std::vector<std::string>& names) {
  return std::count(names.begin(), names.end(), "x") == 1 &&
         std::count(names.begin(), names.end(), "y") == 1 && std::count(names.begin(), names.end(), "z") == 1;
}

// A header line's words (comment marks stripped), lower case: possible column names.
std::vector<std::string> headerWords(std::string_view text) {
  while (!text.empty() &&
         (text[0] == '#' || text[0] == '/' || std::isspace(static_cast<unsigned char>(text[0]))))
    text.remove_prefix(1);
  std::vector<std::string> words;
  for (auto w : splitFields(text)) words.push_back(lowerCase(w));
  return words;
}

// The columns' names: given (--columns), else the header's when it names x, y and z once each, else x y z
// [intensity] column_N.
std::vector<std::string> columnNames(const std::vector<std::string>& given,
                                     const std::vector<std::string>& header, std::size_t columnCount) {
  if (!given.empty()) return given;
  if (header.size() == columnCount && namesXyzOnce(header)) return header;
  std::vector<std::string> names = {"x", "y", "z"};
  if (columnCount > 3) names.push_back("intensity");
  for (std::size_t c = names.size(); c < columnCount; ++c) names.push_back("column_" + std::to_string(c + 1));
  return names;
}

// What each column holds: 0/1/2 an axis, 3 + k the k-th attribute, -1 skipped.
struct XyzColumns {
  std::vector<int> role;
  std::vector<std::string> attributeNames;
};

XyzColumns assignColumns(const std::string& path, const std::vector<std::string>& names) {
  XyzColumns columns;
  int axes[3] = {-1, -1, -1};
  columns.role.assign(names.size(), -1);
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& name = names[c];
    if (name == "x" || name == "y" || name == "z") {
      int a = name[0] - 'x';
      if (axes[a] >= 0) throw InputError(path, "column '" + name + "' given twice");
      axes[a] = int(c);
      columns.role[c] = a;
    } else if (name != "skip") {
      columns.role[c] = 3 + int(columns.attributeNames.size());
      columns.attributeNames.push_back(name);
    }
  }
  if (axes[0] < 0 || axes[1] < 0 || axes[2] < 0) throw InputError(path, "columns must include x, y and z");
  return columns;
}

// The cloud being read: its points, the attributes' values per column, the most decimals of a coordinate.
struct XyzReading {
  PointCloud cloud;
  XyzColumns columns;
  std::vector<std::vector<double>> attributeValues;
  std::vector<double> values;
  int decimals = 0;
};

void addDataLine(const std::string& path, std::size_t lineNumber, const std::vector<std::string_view>& fields,
                 XyzReading& r) {
  const std::size_t columnCount = r.columns.role.size();
  if (fields.size() != columnCount)
    throw InputError(path, "line " + std::to_string(lineNumber) + ": " + std::to_string(fields.size()) +
                               " columns, expected " + std::to_string(columnCount));
  for (std::size_t c = 0; c < columnCount; ++c)
    if (!parseDouble(fields[c], r.values[c]))
      throw InputError(path, "line " + std::to_string(lineNumber) + ": bad number '" +
                                 std::string(fields[c].substr(0, 40)) + "'");
  double xyz[3] = {0, 0, 0};
  for (std::size_t c = 0; c < columnCount; ++c)
    if (r.columns.role[c] >= 0 && r.columns.role[c] < 3) {
      xyz[r.columns.role[c]] = r.values[c];
      r.decimals = std::max(r.decimals, decimalsOf(fields[c]));
    }
  PointCloud& cloud = r.cloud;
  if (cloud.points.empty()) cloud.origin = chooseOrigin(xyz[0], xyz[1], xyz[2]);
  cloud.points.push_back(
      {float(xyz[0] - cloud.origin[0]), float(xyz[1] - cloud.origin[1]), float(xyz[2] - cloud.origin[2])});
  for (std::size_t c = 0; c < columnCount; ++c)
    if (r.columns.role[c] >= 3) r.attributeValues[std::size_t(r.columns.role[c] - 3)].push_back(r.values[c]);
}

}  // namespace

PointCloud readXyz(const std::string& path, const std::vector<std::string>& columnOverride) {
  const std::string data = readWholeFile(path);
  std::vector<std::string> headerNames;
  XyzReading r;
  std::size_t pos = 0, lineNumber = 0;
  bool inData = false;
  // Each data line holds at least 3 numbers: reserve from the size, never from a count in the file.
  r.cloud.points.reserve(std::min<std::size_t>(data.size() / 6 + 1, 1u << 24));
  while (pos < data.size()) {
    std::size_t end = data.find('\n', pos);
    if (end == std::string::npos) end = data.size();
    std::string_view line(data.data() + pos, end - pos);
    pos = end + 1;
    ++lineNumber;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    auto fields = splitFields(line);
    if (fields.empty()) continue;
    double first;
    if (!inData) {
      if (!parseDouble(fields[0], first)) {  // a header line
        headerNames = headerWords(line);
        if (lineNumber > 100) throw InputError(path, "no numeric data in the first 100 lines");
        continue;
      }
      inData = true;
      const std::size_t columnCount = fields.size();
      if (columnCount < 3)
        throw InputError(path, "line " + std::to_string(lineNumber) + ": need at least x y z");
      const std::vector<std::string> names = columnNames(columnOverride, headerNames, columnCount);
      if (names.size() != columnCount)
        throw InputError(path, "columns names " + std::to_string(names.size()) +
                                   " columns but the data has " + std::to_string(columnCount));
      r.columns = assignColumns(path, names);
      r.attributeValues.resize(r.columns.attributeNames.size());
      r.values.resize(columnCount);
    }
    addDataLine(path, lineNumber, fields, r);
  }
  // The type is unknown in text; float64 keeps any value that was written.
  PointCloud& cloud = r.cloud;
  for (std::size_t k = 0; k < r.columns.attributeNames.size(); ++k) {
    FieldSetter setter(cloud, r.columns.attributeNames[k], ScalarType::Float64, cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) setter.set(i, r.attributeValues[k][i]);
  }
  // A header naming x, y and z with no rows is an empty cloud; any other text without numbers is not ours.
  if (!inData && !namesXyzOnce(headerNames) && data.find_first_not_of(" \t\r\n") != std::string::npos)
    throw InputError(path, "no numeric data (is this really an ASCII point file?)");
  cloud.metadata.asciiDecimals = r.decimals;
  return cloud;
}

namespace {

// The decimals the source's coordinates carry: an ASCII source's own, or those of a LAS source's scale (the
// fewest that make every axis' scale a whole number of units: 0.01 -> 2, 0.00025 -> 5); -1 when unknown.
int coordinateDecimals(const CloudMetadata& metadata) {
  if (metadata.asciiDecimals >= 0 || !metadata.hasQuantization) return metadata.asciiDecimals;
  int decimals = 0;
  for (double scale : metadata.scale) {
    int d = 0;
    while (d < 9 && std::abs(scale * std::pow(10.0, d) - std::round(scale * std::pow(10.0, d))) >
                        1e-6 * scale * std::pow(10.0, d))
      ++d;
    decimals = std::max(decimals, d);
  }
  return decimals;
}

}  // namespace

void writeXyz(const PointCloud& cloud, const std::string& path, char delimiter) {
  const auto attributes = listAttributes(cloud);
  const bool shifted = cloud.origin != std::array<double, 3>{0, 0, 0};
  std::string out = "# x";
  out += delimiter;
  out += 'y';
  out += delimiter;
  out += 'z';
  for (const auto& a : attributes) (out += delimiter) += a.name;
  out += '\n';
  out.reserve(out.size() + cloud.size() * (24 + 8 * attributes.size()));
  const int decimals = coordinateDecimals(cloud.metadata);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    const float c[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) {
      if (a) out += delimiter;
      if (!shifted) {
        appendFloat(out, c[a]);
      } else if (decimals >= 0 && decimals <= 9) {
        // The source's own precision: world = origin + float, rounded to the decimals the file had.
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.*f", decimals, cloud.origin[a] + double(c[a]));
        out += buf;
      } else {
        appendDouble(out, cloud.origin[a] + double(c[a]));
      }
    }
    for (const auto& f : attributes) {
      out += delimiter;
      appendValue(out, f.get(i), f.type);
    }
    out += '\n';
  }
  AtomicFile file(path);
  file.write(out);
  file.commit();
}

}  // namespace sieve::io
