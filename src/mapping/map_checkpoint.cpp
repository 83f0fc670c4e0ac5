#include "map_checkpoint.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../io/binary.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'S', 'I', 'E', 'V', 'E', 'C', 'K', 'P'};
constexpr std::uint32_t kVersion = 1;
constexpr char kEnd[4] = {'E', 'N', 'D', '!'};
const char* const kKeyFile = "run.key";

// Host-order binary records: a checkpoint is read back by the build that wrote it, on the same machine.
class RecordWriter {
 public:
  template <typename T>
  void put(T value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void putBytes(const void* data, std::size_t size) {
    if (size) bytes_.append(static_cast<const char*>(data), size);
  }
  void putTransform(const RigidTransform& t) {
    putBytes(t.rotation.data(), 9 * sizeof(double));
    putBytes(t.translation.data(), 3 * sizeof(double));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

RigidTransform readTransform(io::ByteReader& in) {
  RigidTransform t;
  std::memcpy(t.rotation.data(), in.pointer(9 * sizeof(double), "pose"), 9 * sizeof(double));
  std::memcpy(t.translation.data(), in.pointer(3 * sizeof(double), "pose"), 3 * sizeof(double));
  return t;
}

void putSegments(RecordWriter& out, const ColumnGroundResult& s) {
  out.put<std::uint64_t>(s.classification.size());
  out.putBytes(s.classification.data(), s.classification.size());
  out.putBytes(s.segment.data(), s.segment.size() * sizeof(std::uint32_t));
  out.put<std::uint64_t>(s.segments.size());
  for (const SegmentSummary& g : s.segments) {
    out.put<std::uint32_t>(g.id);
    out.put<std::uint64_t>(g.points);
    for (const auto* v : {&g.centroid, &g.eigenvalues, &g.boundsMin, &g.boundsMax})
      out.putBytes(v->data(), 24);
    out.put(g.heightAboveGround);
    out.put(g.groundZ);
  }
}

void readSegments(io::ByteReader& in, ColumnGroundResult& s) {
  const auto n = in.read<std::uint64_t>("point count");
  if (n > in.remaining() / 5) throw InputError("checkpoint", "point count beyond the record");
  s.classification.resize(n);
  s.segment.resize(n);
  if (n > 0) {  // an empty vector's data() may be null, which memcpy must not be given
    std::memcpy(s.classification.data(), in.pointer(n, "classes"), n);
    std::memcpy(s.segment.data(), in.pointer(n * 4, "segments"), n * 4);
  }
  const auto segments = in.read<std::uint64_t>("segment count");
  if (segments > in.remaining() / 124) throw InputError("checkpoint", "segment count beyond the record");
  s.segments.resize(segments);
  for (SegmentSummary& g : s.segments) {
    g.id = in.read<std::uint32_t>("segment");
    g.points = in.read<std::uint64_t>("segment");
    for (auto* v : {&g.centroid, &g.eigenvalues, &g.boundsMin, &g.boundsMax})
      std::memcpy(v->data(), in.pointer(24, "segment"), 24);
    g.heightAboveGround = in.read<double>("segment");
    g.groundZ = in.read<double>("segment");
  }
}

// The first line where two keys differ, for the message that refuses a resume.
std::string firstDifference(const std::string& was, const std::string& now) {
  std::istringstream a(was), b(now);
  std::string x, y;
  while (true) {
    const bool more = bool(std::getline(a, x)), moreNow = bool(std::getline(b, y));
    if (!more && !moreNow) return "";
    if (!more) x = "(nothing)";
    if (!moreNow) y = "(nothing)";
    if (x == y) continue;
    // Around the first character that differs: the option's name and both values.
    std::size_t at = 0;
    while (at < x.size() && at < y.size() && x[at] == y[at]) ++at;
    const std::size_t from = at > 40 ? at - 40 : 0;
    return "was '" + x.substr(from, at - from + 20) + "', now '" + y.substr(from, at - from + 20) + "'";
  }
}

}  // namespace

MapCheckpoint::MapCheckpoint(const MapCheckpointOptions& options, const std::string& mapKey)
    : folder_(options.folder) {
  if (folder_.empty()) return;
  const std::string key = mapKey + "\n" + options.runKey + "\n";
  const std::string keyPath = (fs::path(folder_) / kKeyFile).string();
  std::error_code ec;
  if (options.resume && fs::exists(keyPath, ec)) {
    const std::string was = readWholeFile(keyPath);
    if (was != key)
      throw UsageError(folder_ + ": the checkpoint is of another run (" + firstDifference(was, key) +
                       "); run without --resume to start over");
    while (fs::exists(recordPath(recorded_), ec)) ++recorded_;
    return;
  }
  fs::remove_all(folder_, ec);
  fs::create_directories(folder_, ec);
  if (ec) throw InputError(folder_, "cannot create the checkpoint folder: " + ec.message());
  writeWholeFile(keyPath, key);
}

std::string MapCheckpoint::recordPath(std::size_t frame) const {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.frame", frame);
  return (fs::path(folder_) / name).string();
}

void MapCheckpoint::save(std::size_t frame, std::uint64_t pointsHash, std::uint64_t pointCount, bool skipped,
                         bool usedRangeGround, const ColumnGroundResult& segmentation,
                         const FrameRegistration& registration) {
  if (folder_.empty()) return;
  RecordWriter out;
  out.putBytes(kMagic, sizeof kMagic);
  out.put(kVersion);
  out.put<std::uint64_t>(frame);
  out.put(pointsHash);
  out.put(pointCount);
  out.put<std::uint8_t>(skipped);
  out.put<std::uint8_t>(usedRangeGround);
  if (!skipped) {
    putSegments(out, segmentation);
    out.putTransform(registration.pose);
    out.put<std::uint8_t>(std::uint8_t(registration.status));
    out.put<std::uint64_t>(registration.points);
    out.put<std::int32_t>(registration.iterations);
    out.put(registration.residual);
    out.put<std::uint64_t>(registration.note.size());
    out.putBytes(registration.note.data(), registration.note.size());
    out.putTransform(registration.deskewMotion);
    out.put<std::uint8_t>(registration.deskewed);
  }
  out.putBytes(kEnd, sizeof kEnd);
  writeWholeFile(recordPath(frame), out.bytes());
  recorded_ = std::max(recorded_, frame + 1);
}

void MapCheckpoint::load(std::size_t frame, FrameCheckpoint& r) const {
  const std::string path = recordPath(frame);
  const std::string bytes = readWholeFile(path);
  io::ByteReader in(bytes, path);
  if (in.readString(sizeof kMagic, "magic") != std::string(kMagic, sizeof kMagic) ||
      in.read<std::uint32_t>("version") != kVersion || in.read<std::uint64_t>("frame") != frame)
    throw InputError(path, "not a checkpoint record of this build (run without --resume to start over)");
  r.pointsHash = in.read<std::uint64_t>("hash");
  r.pointCount = in.read<std::uint64_t>("count");
  r.skipped = in.read<std::uint8_t>("flags") != 0;
  r.usedRangeGround = in.read<std::uint8_t>("flags") != 0;
  r.segmentation = ColumnGroundResult{};
  r.registration = FrameRegistration{};
  if (!r.skipped) {
    readSegments(in, r.segmentation);
    r.registration.pose = readTransform(in);
    const auto status = in.read<std::uint8_t>("status");
    if (status > std::uint8_t(FrameStatus::Skipped)) throw InputError(path, "damaged checkpoint record");
    r.registration.status = FrameStatus(status);
    r.registration.points = in.read<std::uint64_t>("registration");
    r.registration.iterations = in.read<std::int32_t>("registration");
    r.registration.residual = in.read<double>("registration");
    const auto noteSize = in.read<std::uint64_t>("note");
    r.registration.note = in.readString(noteSize, "note");
    r.registration.deskewMotion = readTransform(in);
    r.registration.deskewed = in.read<std::uint8_t>("registration") != 0;
  }
  if (in.readString(sizeof kEnd, "end") != std::string(kEnd, sizeof kEnd) || in.remaining() != 0)
    throw InputError(path, "damaged checkpoint record (run without --resume to start over)");
}

void MapCheckpoint::discard() {
  if (folder_.empty()) return;
  std::error_code ec;
  fs::remove_all(folder_, ec);
  const fs::path parent = fs::path(folder_).parent_path();
  if (!parent.empty() && fs::is_empty(parent, ec)) fs::remove(parent, ec);
}

}  // namespace sieve
