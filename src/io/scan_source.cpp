#include "scan_source.h"

#include <algorithm>
#include <filesystem>

#include "../core/errors.h"
#include "../core/log.h"

namespace sieve::io {

namespace {

velodyne::DecodeOptions decodeOptions(const ReadOptions& options) {
  velodyne::DecodeOptions d = options.velodyne;
  parseFrameRange(options.frames, d.firstFrame, d.lastFrame);
  return d;
}

std::string frameName(std::size_t frame) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", frame);
  return buf;
}

void warnAboutLog(const std::string& path, const velodyne::LogStatistics& s) {
  if (s.badPackets)
    logWarning(
        path + ": " + std::to_string(s.badPackets) +
        " data packets skipped (damaged block headers or azimuths, unknown return mode, another model)");
  if (s.backwardsPackets)
    logWarning(path + ": " + std::to_string(s.backwardsPackets) +
               " data packets skipped (timestamp went backwards)");
  if (s.truncatedRecords)
    logWarning(path + ": " + std::to_string(s.truncatedRecords) + " records cut short, skipped");
  if (s.otherPackets)
    logDebug(path + ": " + std::to_string(s.otherPackets) + " packets of other ports or protocols skipped");
}

}  // namespace

void parseFrameRange(const std::string& text, std::size_t& first, std::size_t& last) {
  first = 0;
  last = std::size_t(-1);
  if (text.empty()) return;
  auto number = [&](const std::string& part) -> std::size_t {
    if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos || part.size() > 12)
      throw UsageError("--frames '" + text + "': expected A:B, A:, :B or A with frame numbers from 0");
    return std::size_t(std::stoull(part));
  };
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) {
    first = last = number(text);
    return;
  }
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  if (!a.empty()) first = number(a);
  if (!b.empty()) last = number(b);
  if (a.empty() && b.empty()) throw UsageError("--frames ':' names no frames");
  if (last < first) throw UsageError("--frames '" + text + "': the last frame is before the first");
}

ScanSource::ScanSource(std::vector<std::string> files, ReadOptions options)
    : files_(std::move(files)), options_(std::move(options)) {
  std::size_t first, last;
  parseFrameRange(options_.frames, first, last);  // refuse a bad range before reading anything
}

ScanSource::~ScanSource() = default;

void ScanSource::finishLog() {
  if (!log_) return;
  lastStatistics_ = log_->statistics();
  haveStatistics_ = true;
  warnAboutLog(logPath_, lastStatistics_);
  if (logFrames_ == 0) {
    const auto& s = lastStatistics_;
    throw InputError(logPath_,
                     "no " + std::string(options_.velodyne.keepPartialFrames ? "" : "complete ") + "frame" +
                         (options_.frames.empty() ? "" : " in --frames " + options_.frames) + " (" +
                         std::to_string(s.dataPackets) + " data packets, " + std::to_string(s.frames) +
                         " frames in all; --keep-partial-frames keeps "
                         "turns cut short)");
  }
  log_.reset();
}

bool ScanSource::next(ScanItem& item) {
  for (;;) {
    if (!ptxScans_.empty()) {
      // One item per scan of a PTX file, in its scanner frame with the header's matrix as its pose.
      PtxScan& scan = ptxScans_.front();
      item.source = ptxPath_;
      item.fromLog = false;
      item.frame = ptxNext_;
      item.startTime = 0;
      item.complete = true;
      item.name = std::filesystem::path(ptxPath_).stem().string();
      if (ptxCount_ > 1) item.name += "_" + frameName(ptxNext_);
      item.cloud = std::move(scan.cloud);
      item.givenPose = scan.registration;
      ptxScans_.pop_front();
      ++ptxNext_;
      return true;
    }
    if (log_) {
      velodyne::Frame frame;
      if (log_->next(frame)) {
        ++logFrames_;
        item.source = logPath_;
        item.fromLog = true;
        item.frame = frame.index;
        item.startTime = frame.startTime;
        item.complete = frame.complete;
        item.cloud = std::move(frame.cloud);
        item.givenPose.reset();
        item.name = files_.size() > 1
                        ? std::filesystem::path(logPath_).stem().string() + "_" + frameName(frame.index)
                        : frameName(frame.index);
        return true;
      }
      finishLog();
      continue;
    }
    if (nextFile_ >= files_.size()) return false;
    const std::string& file = files_[nextFile_++];
    lastSource_ = file;
    if (formatFromPath(file) == CloudFormat::Ptx) {
      auto scans = readPtxScans(file);
      ptxScans_.assign(std::make_move_iterator(scans.begin()), std::make_move_iterator(scans.end()));
      ptxPath_ = file;
      ptxCount_ = ptxScans_.size();
      ptxNext_ = 0;
      continue;
    }
    if (formatFromPath(file) == CloudFormat::Pcap) {
      log_ = std::make_unique<velodyne::LogReader>(file, decodeOptions(options_));
      logPath_ = file;
      logFrames_ = 0;
      continue;
    }
    item.source = file;
    item.fromLog = false;
    item.frame = 0;
    item.startTime = 0;
    item.complete = true;
    item.name = std::filesystem::path(file).stem().string();
    item.givenPose.reset();
    item.cloud = readCloud(file, options_);
    return true;
  }
}

const velodyne::LogStatistics* ScanSource::logStatistics() const {
  if (log_) return &log_->statistics();
  return haveStatistics_ ? &lastStatistics_ : nullptr;
}

PointCloud readFirstLogFrame(const std::string& path, const ReadOptions& options) {
  ReadOptions one = options;
  std::size_t first, last;
  parseFrameRange(options.frames, first, last);
  one.frames = std::to_string(first);
  ScanSource source({path}, one);
  ScanItem item;
  if (!source.next(item)) throw InputError(path, "no frame " + std::to_string(first));
  return std::move(item.cloud);
}

void checkScanOutputFolder(const std::string& input, const std::string& output,
                           const std::vector<std::string>& extensions) {
  namespace fs = std::filesystem;
  if (formatFromPath(output) != CloudFormat::Unknown)
    throw UsageError(output + ": " + input + " holds many scans; give an output folder, not a file");
  std::error_code ec;
  if (!fs::exists(output, ec)) return;
  // The folder is replaced as a whole at the end: never the one the scans come from, nor one holding them.
  const auto resolved = [&](const std::string& path) {
    std::string p = fs::weakly_canonical(path, ec).string();
    while (p.size() > 1 && p.back() == '/') p.pop_back();  // "scans/" is the folder scans
    return p;
  };
  const std::string in = resolved(input), out = resolved(output);
  if (in == out || in.rfind(out + "/", 0) == 0)
    throw UsageError(output + ": holds the input " + input + "; give another output folder");
  if (!fs::is_directory(output, ec))
    throw UsageError(output + ": exists and is not a folder; " + input + " holds many scans");
  for (const auto& entry : fs::directory_iterator(output, ec)) {
    const fs::path& path = entry.path();
    const bool ours = entry.is_regular_file(ec) && std::find(extensions.begin(), extensions.end(),
                                                             path.extension().string()) != extensions.end();
    if (!ours)
      throw UsageError(output + ": holds " + path.filename().string() +
                       ", which no scan output is; give a new or empty folder (it is replaced as a whole)");
  }
}

}  // namespace sieve::io
