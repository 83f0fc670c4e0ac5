// Scans one at a time from files, folders and Velodyne logs: every command that takes scans reads them
// through this, so a .pcap is streamed one revolution at a time like a folder of files (issue 6).
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "../core/rigid_transform.h"
#include "cloud_io.h"
#include "ptx.h"

namespace sieve::io {

struct ScanItem {
  std::string name;    // output stem: the file's stem, or the frame number of a log ("000012", or
                       // "<log stem>_000012" when several inputs are read)
  std::string source;  // the file it came from
  PointCloud cloud;
  bool fromLog = false;
  std::size_t frame = 0;  // frame index within its log
  double startTime = 0;   // s since the epoch of the frame's first firing (logs only)
  bool complete = true;   // logs: the frame covers a whole turn
  // The pose the file gives the scan (a PTX scan's registration matrix: scanner to registered frame); the
  // cloud is then in the scanner's own frame.
  std::optional<RigidTransform> givenPose;
};

// Parses frames "A:B" (inclusive), "A:", ":B" or "A" into first/last; throws UsageError.
void parseFrameRange(const std::string& text, std::size_t& first, std::size_t& last);

class ScanSource {
 public:
  // `files` as expanded from the command line (folders already listed).
  ScanSource(std::vector<std::string> files, ReadOptions options);
  ~ScanSource();
  bool next(ScanItem& item);
  // Statistics of the log read last (nullptr before any log); its warnings are printed when it ends.
  const velodyne::LogStatistics* logStatistics() const;
  // The file read last (the one a read error came from).
  const std::string& lastSource() const { return lastSource_; }

 private:
  void finishLog();
  std::vector<std::string> files_;
  ReadOptions options_;
  std::size_t nextFile_ = 0;
  std::unique_ptr<velodyne::LogReader> log_;
  std::string logPath_;
  std::size_t logFrames_ = 0;
  velodyne::LogStatistics lastStatistics_;
  bool haveStatistics_ = false;
  std::string lastSource_;
  std::deque<PtxScan> ptxScans_;  // the scans of a PTX file not handed out yet
  std::string ptxPath_;
  std::size_t ptxCount_ = 0, ptxNext_ = 0;
};

// Refuses, before anything is written, the output folder of a command over many scans (a folder, a list or a
// log) when it names a cloud file (`-o X.ply` for a log), an existing file, the input or a folder holding it,
// or a folder holding anything but files of `extensions` (".ply", ".csv": what an earlier run wrote there;
// the folder is replaced as a whole). Throws UsageError naming the folder and the problem.
void checkScanOutputFolder(const std::string& input, const std::string& output,
                           const std::vector<std::string>& extensions);

// The first frame of options.frames of a log (readCloud's answer for a .pcap).
PointCloud readFirstLogFrame(const std::string& path, const ReadOptions& options);

}  // namespace sieve::io
