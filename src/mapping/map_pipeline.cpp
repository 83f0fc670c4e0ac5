#include "map_pipeline.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/log.h"
#include "../core/memory_limit.h"
#include "../io/segment_set.h"
#include "../range/scan_structure.h"
#include "../registration/station_registration.h"
#include "map_folder.h"
#include "map_quality.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// One scan on its way through the pipeline: read, then segmented by a worker, then registered in order.
struct ScanJob {
  io::ScanItem item;
  std::string readError;  // the scan could not be read: skipped
  ColumnGroundResult segmentation;
  bool usedRangeGround = false;
  std::string error;  // a segmentation failure that ends the run
  double segmentSeconds = 0;
  bool done = false;
  // Replayed from the checkpoint: segmentation (above) and registration come from the record.
  std::optional<FrameCheckpoint> record;
};

// Workers segmenting scans in parallel, each with its own ScanSegmenter (their buffers are per stream).
class SegmentationPool {
 public:
  SegmentationPool(const ScanSegmentationParams& params, const std::optional<SensorModel>& sensor,
                   int threads)
      : params_(params), sensor_(sensor) {
    for (int k = 0; k < threads; ++k) workers_.emplace_back([this] { work(); });
  }
  ~SegmentationPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }
  void submit(std::shared_ptr<ScanJob> job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(job));
    }
    wake_.notify_one();
  }
  void waitFor(const ScanJob& job) {
    std::unique_lock<std::mutex> lock(mutex_);
    finished_.wait(lock, [&] { return job.done; });
  }
  static void segment(ScanSegmenter& segmenter, ScanJob& job) {
    const auto start = Clock::now();
    try {
      if (job.readError.empty()) {
        segmenter.segment(job.item.cloud, job.item.source, job.segmentation);
        job.usedRangeGround = segmenter.usedRangeGround();
      }
    } catch (const std::exception& e) {
      job.error = e.what();
    }
    job.segmentSeconds = secondsSince(start);
  }

 private:
  void work() {
    ScanSegmenter segmenter(params_, sensor_);
    for (;;) {
      std::shared_ptr<ScanJob> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
      }
      segment(segmenter, *job);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        job->done = true;
      }
      finished_.notify_all();
    }
  }

  ScanSegmentationParams params_;
  std::optional<SensorModel> sensor_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::deque<std::shared_ptr<ScanJob>> queue_;
  bool stop_ = false;
};

// FNV-1a over a scan's coordinates: two scans with the same hash and size are taken for duplicates.
std::uint64_t pointsHash(const std::vector<Point3f>& points) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto* bytes = reinterpret_cast<const unsigned char*>(points.data());
  for (std::size_t i = 0, n = points.size() * sizeof(Point3f); i < n; ++i)
    h = (h ^ bytes[i]) * 1099511628211ULL;
  return h;
}

bool isMovingSemanticKitti(std::uint32_t label) {
  const std::uint32_t id = label & 0xFFFF;
  return id >= 252 && id <= 259;
}

RigidTransform translation(const std::array<double, 3>& t) {
  RigidTransform r;
  r.translation = Eigen::Vector3d(t[0], t[1], t[2]);
  return r;
}

// The scans' own ground as evidence for the map's (ours): a map segment whose points their scans called
// ground (at least `vote` of them) is ground, as is an unsegmented object point its scan called ground. [B]'s
// columns on a merged map miss ground that one scan's range image finds, chiefly a hillside's patches that no
// partition join reaches (a park drive at 10 m/s: map ground F1 0.985 -> 0.996, the scans' own 0.996).
// Segment ids are renumbered 1..n.
void applyScanGroundVotes(const std::vector<std::uint8_t>& scanClass, double vote, ColumnGroundResult& r) {
  constexpr std::uint8_t kGround = 2, kObject = 1;
  std::vector<std::size_t> ground(r.segments.size() + 1, 0), total(r.segments.size() + 1, 0);
  for (std::size_t i = 0; i < r.segment.size(); ++i) {
    const std::uint32_t id = r.segment[i];
    if (id == 0 || id > r.segments.size()) continue;
    ++total[id];
    ground[id] += scanClass[i] == kGround;
  }
  std::vector<std::uint32_t> renumber(r.segments.size() + 1, 0);
  std::vector<SegmentSummary> kept;
  for (const SegmentSummary& s : r.segments) {
    if (total[s.id] > 0 && double(ground[s.id]) >= vote * double(total[s.id])) continue;
    renumber[s.id] = std::uint32_t(kept.size() + 1);
    kept.push_back(s);
    kept.back().id = renumber[s.id];
  }
  std::size_t groundPoints = 0;
  for (std::size_t i = 0; i < r.segment.size(); ++i) {
    const std::uint32_t id = r.segment[i];
    if (id > 0 && id <= r.segments.size() && renumber[id] == 0) {
      r.classification[i] = kGround;
      r.segment[i] = 0;
    } else if (id == 0 && r.classification[i] == kObject && scanClass[i] == kGround) {
      r.classification[i] = kGround;
    } else if (id > 0) {
      r.segment[i] = renumber[id];
    }
    groundPoints += r.classification[i] == kGround;
  }
  r.segments = std::move(kept);
  r.stats.segments = r.segments.size();
  r.stats.groundPoints = groundPoints;
}

// Everything the ordered part of the pipeline keeps between scans.
class MapBuilder {
 public:
  MapBuilder(const MapParams& params, const std::optional<SensorModel>& sensor,
             const std::optional<PosePrior>& prior, const std::optional<MapTruth>& truth,
             MapCheckpoint& checkpoint)
      : params_(params),
        sensor_(sensor),
        prior_(prior ? &*prior : nullptr),
        truth_(truth),
        checkpoint_(checkpoint),
        sequence_(params.registration),
        stations_(params.registration, params.stationVoxels) {}

  // The points registered on, once the survey is known.
  static RegistrationParams resolved(const MapParams& params, const std::string& survey) {
    RegistrationParams r = params.registration;
    // Registration runs in scan order on one thread while the others segment scans ahead, which takes a
    // fraction of the time: the ICP's correspondences are shared out among all of them.
    r.icp.threads = params.threads;
    r.pointSet = params.pointSet != "auto" ? params.pointSet : survey == "stations" ? "all" : "segments";
    return r;
  }

  void decideSurvey(const io::ScanItem& first) {
    std::string survey = params_.survey;
    if (survey == "auto") {
      const bool terrestrial = sensor_ && sensor_->kind == "terrestrial";
      const bool ptx = io::formatFromPath(first.source) == io::CloudFormat::Ptx;
      survey = terrestrial || ptx ? "stations" : "sequence";
    }
    if (survey != "sequence" && survey != "stations")
      throw UsageError("survey must be auto, sequence or stations, not '" + params_.survey + "'");
    result_.survey = survey;
    sequence_ = ScanRegistration(resolved(params_, survey));
    stations_ = StationRegistration(resolved(params_, survey), params_.stationVoxels);
    result_.pointSet = resolved(params_, survey).pointSet;
  }

  void process(const std::shared_ptr<ScanJob>& job);
  MapResult finish();

 private:
  std::optional<std::string> skipReason(const ScanJob& job, std::uint64_t hash);
  void takeGivenPose(const ScanJob& job, std::size_t frame);
  void skipFrame(const ScanJob& job, std::size_t frame, FrameRecord& record, const std::string& reason);
  void checkSameSensor(const ScanJob& job);
  void checkReplay(const ScanJob& job, std::size_t frame, std::uint64_t hash, bool skipped) const;
  void saveRecord(const ScanJob& job, std::size_t frame, std::uint64_t hash,
                  const FrameRegistration* registration);
  RigidTransform priorPose(std::size_t frame) const {
    return RigidTransform::fromMatrix(prior_->poses.poses[frame]);
  }
  // The map frame: sensor-to-map poses act on absolute coordinates (origin + p); inside, every scan is
  // relative to the first scan's origin and the map relative to its own origin.
  RigidTransform toInternal(const RigidTransform& pose) const {
    return translation({-origin_[0], -origin_[1], -origin_[2]}) * pose * translation(firstOrigin_);
  }
  RigidTransform toPose(const RigidTransform& internal) const {
    return translation(origin_) * internal *
           translation({-firstOrigin_[0], -firstOrigin_[1], -firstOrigin_[2]});
  }
  void start(const io::ScanItem& first);
  void relativeToFirst(const PointCloud& cloud, std::vector<Point3f>& out) const;
  void merge(const ScanJob& job, std::size_t frame, const RigidTransform& deskewMotion, double interval,
             bool deskew);
  void scoreFrameTruth(const ScanJob& job);
  FrameRegistration registerFrame(const RegistrationInput& input, std::size_t frame,
                                  const FrameRegistration* recorded);
  RigidTransform priorMotion(std::size_t frame) const;
  RigidTransform guess(std::size_t frame) const;
  double frameInterval(const ScanJob& job) const;

  const MapParams& params_;
  const std::optional<SensorModel>& sensor_;
  // The poses given with the scans: --initial-poses / --fixed-poses, or those the files carry (PTX
  // registration matrices), gathered scan by scan into filePoses_.
  const PosePrior* prior_;
  PosePrior filePoses_;
  const std::optional<MapTruth>& truth_;
  MapCheckpoint& checkpoint_;
  MapResult result_;
  ScanRegistration sequence_;
  StationRegistration stations_;
  std::unique_ptr<AccumulatedMap> map_;
  std::array<double, 3> origin_{0, 0, 0}, firstOrigin_{0, 0, 0};
  bool started_ = false, firstUsedRange_ = false;
  // Skips before the first usable scan, said once the map starts; when none is usable, the first of them is
  // the one-line error (design rule: one line, naming the file).
  std::vector<std::pair<std::string, std::string>> earlySkips_;  // source, reason
  std::uint64_t lastHash_ = 0;
  std::size_t lastSize_ = 0;
  double lastTime_ = NAN;
  std::vector<Point3f> local_, deskewed_, moved_;
  std::vector<std::uint8_t> keep_;
  MapTruthScores scores_;
  double registerSeconds_ = 0, mergeSeconds_ = 0;
  std::shared_ptr<ScanJob> pending_;  // the first timed scan, until the motion that deskews it is known
  std::size_t pendingFrame_ = 0;
};

void MapBuilder::start(const io::ScanItem& first) {
  started_ = true;
  for (const auto& [where, reason] : earlySkips_) logWarning(where + ": skipped: " + reason);
  earlySkips_.clear();
  firstOrigin_ = first.cloud.origin;
  const RigidTransform pose0 = prior_ && !prior_->poses.poses.empty() ? priorPose(0) : RigidTransform{};
  const Eigen::Vector3d at = pose0 * Eigen::Vector3d(firstOrigin_[0], firstOrigin_[1], firstOrigin_[2]);
  origin_ = io::chooseOrigin(at.x(), at.y(), at.z());
  result_.origin = origin_;
  map_ = std::make_unique<AccumulatedMap>(params_.accumulation, origin_);
  result_.crs = first.cloud.metadata.vlrs;
  if (truth_) {
    scores_.ground = !truth_->labelsDir.empty();
  }
}

std::optional<std::string> MapBuilder::skipReason(const ScanJob& job, std::uint64_t hash) {
  if (!job.readError.empty()) return job.readError;
  const PointCloud& cloud = job.item.cloud;
  const std::size_t valid = countPoints(cloud).valid;
  if (valid == 0) return std::string("no valid points");
  const bool duplicate = started_ && hash == lastHash_ && cloud.size() == lastSize_;
  lastHash_ = hash;
  lastSize_ = cloud.size();
  if (duplicate) return std::string("the same points as the scan before it (a duplicated scan)");
  if (job.item.fromLog) {
    if (std::isfinite(lastTime_) && job.item.startTime <= lastTime_) {
      char text[120];
      std::snprintf(text, sizeof text, "out of time order (starts %.6f s, the scan before at %.6f s)",
                    job.item.startTime, lastTime_);
      return std::string(text);
    }
    lastTime_ = job.item.startTime;
  }
  return std::nullopt;
}

double MapBuilder::frameInterval(const ScanJob& job) const {
  if (job.item.fromLog && std::isfinite(lastTime_) && !result_.frames.empty() &&
      std::isfinite(result_.frames.back().time) && job.item.startTime > result_.frames.back().time)
    return job.item.startTime - result_.frames.back().time;
  return 1.0 / params_.scanRateHz;
}

// The motion from scan frame - 1 to scan frame that the given trajectory says, in the map's inside frame.
RigidTransform MapBuilder::priorMotion(std::size_t frame) const {
  return toInternal(priorPose(frame - 1)).inverse() * toInternal(priorPose(frame));
}

// Where a scan is guessed to be (inside frame): a sequence's constant velocity (or the trajectory's motion
// chained on the last estimate), a station's given pose.
RigidTransform MapBuilder::guess(std::size_t frame) const {
  if (prior_ && (prior_->fixed || result_.survey == "stations" || sequence_.registered() == 0))
    return toInternal(priorPose(frame));
  if (result_.survey == "stations" || sequence_.registered() == 0) return RigidTransform{};
  if (prior_) {
    const RigidTransform motion = priorMotion(frame);
    return sequence_.predict(&motion);
  }
  return sequence_.predict(nullptr);
}

// recorded: the frame's registration in the checkpoint, replayed instead of registering again.
FrameRegistration MapBuilder::registerFrame(const RegistrationInput& input, std::size_t frame,
                                            const FrameRegistration* recorded) {
  const RigidTransform start = guess(frame);
  if (result_.survey == "stations") return stations_.registerStation(input, start, recorded);
  // The motion a trajectory gives into this scan (for the first scan, the motion out of it).
  std::optional<RigidTransform> motion;
  if (prior_ && frame > 0) motion = priorMotion(frame);
  if (prior_ && frame == 0 && prior_->poses.poses.size() > 1) motion = priorMotion(1);
  if (prior_ && prior_->fixed)
    return sequence_.addScan(input, start, FrameStatus::Ok, motion ? &*motion : nullptr);
  if (sequence_.registered() == 0)
    return sequence_.addScan(input, start, FrameStatus::Ok, motion ? &*motion : nullptr);
  if (recorded) return sequence_.replayScan(input, start, motion ? &*motion : nullptr, *recorded);
  return sequence_.registerScan(input, start, motion ? &*motion : nullptr);
}

// A replayed scan must be the one recorded: same points, same fate.
void MapBuilder::checkReplay(const ScanJob& job, std::size_t frame, std::uint64_t hash, bool skipped) const {
  const FrameCheckpoint& r = *job.record;
  const std::uint64_t count = job.readError.empty() ? job.item.cloud.size() : 0;
  if (r.pointsHash != hash || r.pointCount != count || r.skipped != skipped)
    throw InputError(job.item.source, "is not the scan the checkpoint recorded as scan " +
                                          std::to_string(frame) +
                                          " (did the input change?); run without --resume to start over");
}

void MapBuilder::saveRecord(const ScanJob& job, std::size_t frame, std::uint64_t hash,
                            const FrameRegistration* registration) {
  if (job.record || !checkpoint_.enabled()) return;
  checkpoint_.save(frame, hash, job.readError.empty() ? job.item.cloud.size() : 0, registration == nullptr,
                   job.usedRangeGround, job.segmentation, registration ? *registration : FrameRegistration{});
}

// Every scan relative to the first one's origin (whole metres apart: exact in float for any map extent).
void MapBuilder::relativeToFirst(const PointCloud& cloud, std::vector<Point3f>& out) const {
  out.resize(cloud.size());
  const double shift[3] = {cloud.origin[0] - firstOrigin_[0], cloud.origin[1] - firstOrigin_[1],
                           cloud.origin[2] - firstOrigin_[2]};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    out[i] =
        isValidPoint(p) ? Point3f{float(p.x + shift[0]), float(p.y + shift[1]), float(p.z + shift[2])} : p;
  }
}

// A segmentation failure ends the run, named by its scan.
void throwSegmentationError(const ScanJob& job) {
  const std::string named = job.item.source + ": ";  // an InputError names its file already
  throw InputError(job.item.source,
                   job.error.rfind(named, 0) == 0 ? job.error.substr(named.size()) : job.error);
}

// The poses given with the scans: a PTX scan's registration matrix is its given pose, unless a pose file was
// given; every scan needs one then.
void MapBuilder::takeGivenPose(const ScanJob& job, std::size_t frame) {
  if (frame == 0 && !prior_ && job.item.givenPose) prior_ = &filePoses_;
  if (prior_ == &filePoses_) {
    if (!job.item.givenPose && job.readError.empty())
      throw InputError(job.item.source,
                       "carries no registration matrix like the scans before it; give --initial-poses");
    filePoses_.poses.poses.push_back(job.item.givenPose ? job.item.givenPose->matrix()
                                                        : Eigen::Matrix4d::Identity());
  }
  if (prior_ && frame >= prior_->poses.poses.size())
    throw InputError(job.item.source, "no pose for scan " + std::to_string(frame) + " in the given poses (" +
                                          std::to_string(prior_->poses.poses.size()) + " poses)");
}

// A scan left out keeps its line, with the guess (before the first usable scan: the given pose, or the
// identity); its warning waits until a scan was usable.
void MapBuilder::skipFrame(const ScanJob& job, std::size_t frame, FrameRecord& record,
                           const std::string& reason) {
  const RigidTransform at = guess(frame);
  record.registration = sequence_.skipScan(at, reason);
  record.registration.pose = started_ ? toPose(at) : (prior_ ? priorPose(frame) : RigidTransform{});
  const std::string where = record.source + (job.item.fromLog ? " frame " + job.item.name : std::string());
  if (started_)
    logWarning(where + ": skipped: " + reason);
  else
    earlySkips_.push_back({where, reason});
  result_.frames.push_back(std::move(record));
}

// Every scan of a run must be grounded the same way (one sensor).
void MapBuilder::checkSameSensor(const ScanJob& job) {
  if (!started_) {
    start(job.item);
    firstUsedRange_ = job.usedRangeGround;
  } else if (job.usedRangeGround != firstUsedRange_) {
    throw InputError(job.item.source,
                     std::string("this scan ") + (job.usedRangeGround ? "fits" : "does not fit") +
                         " the rings of the " + (sensor_ ? sensor_->name : std::string("?")) +
                         " preset and the first did " + (firstUsedRange_ ? "" : "not") +
                         ": frames of different sensors cannot be mapped in one run");
  }
}

void logRegistration(const ScanJob& job, const FrameRecord& record, const FrameRegistration& registration) {
  const Eigen::Vector3d t = record.registration.pose.translation;
  char line[200];
  std::snprintf(line, sizeof line, "%s: %s, %zu points, %d iterations, residual %.3f m, at %.3f %.3f %.3f",
                record.name.c_str(), frameStatusName(registration.status), registration.points,
                registration.iterations, registration.residual, t.x(), t.y(), t.z());
  logDebug(line);
  if (registration.status != FrameStatus::Ok)
    logWarning(record.source + (job.item.fromLog ? " frame " + job.item.name : std::string()) + ": " +
               frameStatusName(registration.status) + " (" + registration.note + ")");
}

// One scan in order: its line, skipped or registered (or replayed from the checkpoint), then merged.
void MapBuilder::process(const std::shared_ptr<ScanJob>& shared) {
  ScanJob& job = *shared;
  if (!job.error.empty()) throwSegmentationError(job);
  const std::size_t frame = result_.frames.size();
  FrameRecord record;
  record.source = job.item.source;
  record.name = job.item.name;
  record.time = job.item.fromLog ? job.item.startTime : NAN;
  const PointCloud& cloud = job.item.cloud;
  record.points = job.readError.empty() ? countPoints(cloud).valid : 0;
  result_.pointsRead += record.points;
  takeGivenPose(job, frame);
  const std::uint64_t hash = job.readError.empty() ? pointsHash(cloud.points) : 0;
  const auto reason = skipReason(job, hash);
  if (job.record) checkReplay(job, frame, hash, reason.has_value());
  if (reason) {
    saveRecord(job, frame, hash, nullptr);
    skipFrame(job, frame, record, *reason);
    return;
  }
  checkSameSensor(job);
  record.usedRangeGround = job.usedRangeGround;
  relativeToFirst(cloud, local_);
  const bool timed =
      cloud.time.size() == cloud.size() && params_.deskew != "off" && result_.survey == "sequence";
  const auto registerStart = Clock::now();
  const double interval = frameInterval(job);
  RegistrationInput input{&local_,
                          &job.segmentation.classification,
                          &job.segmentation.segment,
                          &job.segmentation.segments,
                          timed ? &cloud.time : nullptr,
                          interval};
  const FrameRegistration* recorded = job.record ? &job.record->registration : nullptr;
  const FrameRegistration registration = registerFrame(input, frame, recorded);
  registerSeconds_ += secondsSince(registerStart);
  saveRecord(job, frame, hash, &registration);
  record.registration = registration;
  record.registration.pose = toPose(registration.pose);
  logRegistration(job, record, registration);
  result_.frames.push_back(std::move(record));
  if (timed) result_.deskewed = true;
  // The first timed scan merges once the next one tells the motion that deskews it.
  if (pending_) {
    merge(*pending_, pendingFrame_, registration.deskewMotion, interval, registration.deskewed);
    pending_.reset();
  }
  if (timed && !registration.deskewed) {
    pending_ = shared;
    pendingFrame_ = frame;
    return;
  }
  merge(job, frame, registration.deskewMotion, interval, registration.deskewed);
}

// Into the map: every valid point of the scan that is not noise, deskewed as registration deskewed it, moved
// by its pose.
void MapBuilder::merge(const ScanJob& job, std::size_t frame, const RigidTransform& deskewMotion,
                       double interval, bool deskew) {
  const auto mergeStart = Clock::now();
  const PointCloud& cloud = job.item.cloud;
  relativeToFirst(cloud, local_);
  const std::vector<Point3f>* points = &local_;
  if (deskew && cloud.time.size() == cloud.size()) {
    deskewPoints(local_, cloud.time, deskewMotion, interval, deskewed_);
    points = &deskewed_;
  }
  const RigidTransform t = toInternal(result_.frames[frame].registration.pose);
  const auto& classes = job.segmentation.classification;
  keep_.resize(cloud.size());
  moved_.resize(points->size());
  std::size_t kept = 0;
  for (std::size_t i = 0; i < points->size(); ++i) {
    const Point3f& p = (*points)[i];
    keep_[i] = isValidPoint(p) && classes[i] != 7 && classes[i] != 0;
    if (!keep_[i]) continue;
    ++kept;
    const Eigen::Vector3d q = t * Eigen::Vector3d(p.x, p.y, p.z);
    moved_[i] = {float(q.x()), float(q.y()), float(q.z())};
  }
  // What the map grows by at most: every kept point a new map point (its coordinates, attributes, scan
  // class and cell key: about 100 bytes).
  constexpr std::uint64_t kBytesPerMapPoint = 100;
  reserveMemory(kBytesPerMapPoint * kept, job.item.source,
                "merging " + std::to_string(kept) + " points into the map (" + std::to_string(map_->size()) +
                    " map points so far)");
  const std::size_t offeredBefore = map_->offered();
  map_->add(moved_, cloud.intensity, keep_, classes, std::uint32_t(frame));
  result_.frames[frame].mapPoints = map_->offered() - offeredBefore;
  result_.pointsOffered += result_.frames[frame].mapPoints;
  mergeSeconds_ += secondsSince(mergeStart);
  if (truth_) scoreFrameTruth(job);
}

void MapBuilder::scoreFrameTruth(const ScanJob& job) {
  if (truth_->labelsDir.empty()) return;
  const std::string path = (fs::path(truth_->labelsDir) / (job.item.name + ".label")).string();
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    scores_.ground = false;
    return;
  }
  const PointCloud& cloud = job.item.cloud;
  const auto labels = io::readSemanticKittiLabels(path, (long long)cloud.size());
  const auto truth = eval::groundTruthFromLabels(labels, eval::GroundProtocol::Exact);
  std::vector<bool> predicted(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) predicted[i] = job.segmentation.classification[i] == 2;
  const eval::BinaryConfusion c = eval::scoreGround(predicted, truth);
  scores_.frameGround += c;
  scores_.meanFrameGroundF1 += c.f1();
  ++scores_.framesScored;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (isMovingSemanticKitti(labels[i]) && isValidPoint(cloud.points[i])) ++scores_.movingPointsRead;
}

// What [B]'s columns take over a merged map's points (its voxels, columns and the result's arrays): measured
// below 150 bytes a point.
constexpr std::uint64_t kBytesPerMapSegmentationPoint = 150;

MapResult MapBuilder::finish() {
  if (!started_) {
    if (earlySkips_.empty()) throw InputError("input", "not one usable scan");
    const std::string more =
        earlySkips_.size() > 1 ? "; " + std::to_string(earlySkips_.size() - 1) + " more scans skipped" : "";
    const auto& [where, reason] = earlySkips_.front();
    // A read error names its file already.
    const std::string why = reason.rfind(where + ": ", 0) == 0 ? reason.substr(where.size() + 2) : reason;
    throw InputError(where, "not one usable scan: " + why + more);
  }
  if (pending_) merge(*pending_, pendingFrame_, RigidTransform{}, 0.1, false);  // a single timed scan
  pending_.reset();
  const auto start = Clock::now();
  result_.map = map_->release();
  result_.stageSeconds.emplace_back("register", registerSeconds_);
  result_.stageSeconds.emplace_back("merge", mergeSeconds_);
  result_.sharpnessCells = occupiedCells(result_.map);
  // [B] Algorithms 1-2 on the merged map: its ground (under canopies: the lowest run of each column), its
  // overhangs kept, its objects numbered.
  reserveMemory(kBytesPerMapSegmentationPoint * result_.map.size(), "the merged map",
                "the ground and segments of its " + std::to_string(result_.map.size()) + " points");
  segmentByColumns(result_.map, params_.mapColumns, result_.mapSegments);
  if (params_.scanGroundVote > 0)
    applyScanGroundVotes(map_->scanClasses(), params_.scanGroundVote, result_.mapSegments);
  result_.map.classification = result_.mapSegments.classification;
  result_.map.segment = result_.mapSegments.segment;
  map_.reset();
  result_.stageSeconds.emplace_back("map-segment", secondsSince(start));
  if (truth_) {
    if (scores_.ground) {
      // The map's points traced back to their scans' labels (as `sieve evaluate ground` does on the folder).
      std::vector<std::string> names;
      for (const auto& f : result_.frames) names.push_back(f.name);
      const auto labels = mapTruthLabels(result_.map, names, truth_->labelsDir);
      const auto truth = eval::groundTruthFromLabels(labels, eval::GroundProtocol::Exact);
      std::vector<bool> predicted(result_.map.size());
      for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = result_.map.classification[i] == 2;
      scores_.mapGround = eval::scoreGround(predicted, truth);
      for (std::uint32_t label : labels) scores_.movingPointsKept += isMovingSemanticKitti(label) ? 1 : 0;
      result_.segmentTruthClasses = io::majorityClasses(result_.map.segment, result_.mapSegments.segments,
                                                        asprsFromSemanticKittiLabels(labels));
      if (scores_.framesScored) scores_.meanFrameGroundF1 /= double(scores_.framesScored);
    } else {
      scores_.ground = false;
    }
    if (!truth_->poses.poses.empty() && truth_->poses.poses.size() == result_.frames.size()) {
      io::PoseSequence predicted;
      for (const auto& f : result_.frames) predicted.poses.push_back(f.registration.pose.matrix());
      scores_.poseErrors = eval::evaluatePoses(predicted, truth_->poses);
      scores_.poses = true;
    }
    result_.truth = scores_;
  }
  return std::move(result_);
}

}  // namespace

namespace {

// A recorded scan's segmentation goes into its job, which then needs no worker.
void replayFromCheckpoint(const MapCheckpoint& checkpoint, std::size_t frame, ScanJob& job) {
  job.record.emplace();
  checkpoint.load(frame, *job.record);
  job.segmentation = std::move(job.record->segmentation);
  job.usedRangeGround = job.record->usedRangeGround;
  job.done = true;
}

MapResult runMapBuild(io::ScanSource& source, const MapParams& params,
                      const std::optional<SensorModel>& sensor, const std::optional<PosePrior>& prior,
                      const std::optional<MapTruth>& truth, const MapProgress& progress,
                      MapCheckpoint& checkpoint) {
  MapBuilder builder(params, sensor, prior, truth, checkpoint);
  const auto start = Clock::now();
  double segmentSeconds = 0;
  // Scans are read in order; up to two per thread are segmented at once; each is registered once it and
  // every scan before it are done, so the result does not depend on the thread count.
  std::optional<SegmentationPool> pool;
  std::optional<ScanSegmenter> inlineSegmenter;
  if (params.threads > 1)
    pool.emplace(params.segmentation, sensor, params.threads);
  else
    inlineSegmenter.emplace(params.segmentation, sensor);
  std::deque<std::shared_ptr<ScanJob>> window;
  const std::size_t inFlight = std::size_t(2 * params.threads);
  bool more = true, surveyDecided = false;
  std::size_t done = 0, read = 0;
  while (true) {
    while (more && window.size() < inFlight) {
      auto job = std::make_shared<ScanJob>();
      try {
        more = source.next(job->item);
        if (!more) break;
      } catch (const InputError& e) {
        // A scan that cannot be read is skipped (its line stays), unless it is a whole log that fails.
        job->readError = e.what();
        job->item.source = source.lastSource();
        job->item.name = fs::path(job->item.source).stem().string();
      }
      if (!surveyDecided && job->readError.empty()) {
        builder.decideSurvey(job->item);
        surveyDecided = true;
      }
      window.push_back(job);
      if (read < checkpoint.recorded())
        replayFromCheckpoint(checkpoint, read, *job);
      else if (pool)
        pool->submit(job);
      else
        SegmentationPool::segment(*inlineSegmenter, *job), job->done = true;
      ++read;
    }
    if (window.empty()) break;
    std::shared_ptr<ScanJob> job = window.front();
    window.pop_front();
    if (pool) pool->waitFor(*job);
    segmentSeconds += job->segmentSeconds;
    if (!surveyDecided) builder.decideSurvey(job->item), surveyDecided = true;
    builder.process(job);
    if (progress) progress(++done);
  }
  pool.reset();
  MapResult result = builder.finish();
  result.sensor = sensor ? sensor->name : "";
  result.stageSeconds.insert(result.stageSeconds.begin(), {"segment (summed over threads)", segmentSeconds});
  result.stageSeconds.emplace_back("total", secondsSince(start));
  return result;
}

}  // namespace

MapResult buildMap(io::ScanSource& source, const MapParams& params, const std::optional<SensorModel>& sensor,
                   const std::optional<PosePrior>& prior, const std::optional<MapTruth>& truth,
                   const MapProgress& progress, const MapCheckpointOptions& checkpointOptions) {
  if (params.threads < 1 || params.threads > 256) throw UsageError("threads must be between 1 and 256");
  if (prior && prior->poses.poses.empty()) throw UsageError("the given pose file holds no pose");
  MapCheckpoint checkpoint(
      checkpointOptions, mapParamsJson(params) + "\nsensor " + (sensor ? sensor->name : std::string("none")));
  const std::size_t checkpointedAtStart = checkpoint.recorded();
  const bool resumed = checkpointedAtStart > 0;
  if (resumed)
    logInfo(checkpointOptions.folder + ": resuming: " + std::to_string(checkpoint.recorded()) +
            " scans replayed from the checkpoint");
  try {
    MapResult result = runMapBuild(source, params, sensor, prior, truth, progress, checkpoint);
    result.framesReplayed = std::min(checkpointedAtStart, result.frames.size());
    return result;
  } catch (...) {
    // A failed run leaves nothing, but a resumed run keeps the checkpoint it was given.
    if (!resumed) checkpoint.discard();
    throw;
  }
}

std::optional<SensorModel> detectSensorOfScans(const std::vector<std::string>& files,
                                               const io::ReadOptions& read) {
  for (const auto& file : files) {
    try {
      io::ScanSource first({file}, read);
      io::ScanItem item;
      if (first.next(item) && !item.cloud.empty()) return detectSensorPreset(item.cloud, item.source);
    } catch (const InputError&) {
    }
  }
  return std::nullopt;
}

}  // namespace sieve
