#include "simulate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <thread>

#include "../core/angles.h"
#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../core/log.h"
#include "../io/cloud_io.h"
#include "../io/poses.h"
#include "../velodyne/velodyne.h"

namespace sieve::sim {

namespace fs = std::filesystem;

namespace {

std::string frameName(int frame) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", frame);
  return buf;
}

// Each point's firing (column) and laser id: the column from its time less its beam's firing offset.
struct FiringSlot {
  int column = 0, laser = 0;
};

std::vector<FiringSlot> firingSlots(const SimulatedScan& scan, const SpinningOptions& spinning,
                                    const velodyne::Calibration& calibration) {
  std::vector<int> laserOfRing(calibration.lasers.size(), 0);
  for (std::size_t k = 0; k < calibration.lasers.size(); ++k)
    laserOfRing[calibration.lasers[k].ring] = int(k);
  const auto& offsets = spinning.sensor.firingOffsetsUs;
  std::vector<FiringSlot> slots(scan.cloud.size());
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const std::uint16_t ring = scan.cloud.ring[i];
    const double delay = offsets.empty() ? 0.0 : offsets[ring] * 1e-6;
    slots[i].column = int(std::lround((scan.cloud.time[i] - delay) * spinning.rateHz * spinning.columns));
    slots[i].laser = laserOfRing[ring];
  }
  return slots;
}

// The order in which the packets hold a scan's points: firing by firing, lasers in packet order.
std::vector<std::size_t> packetOrder(const SimulatedScan& scan, const SpinningOptions& spinning,
                                     const velodyne::Calibration& calibration) {
  const auto slots = firingSlots(scan, spinning, calibration);
  std::vector<std::size_t> order(scan.cloud.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return slots[a].column != slots[b].column ? slots[a].column < slots[b].column
                                              : slots[a].laser < slots[b].laser;
  });
  return order;
}

// One firing per column of the scan (its ranges by laser id), in the sensor's clockwise azimuths.
void addToPcap(const SimulatedScan& scan, const SpinningOptions& spinning,
               const velodyne::Calibration& calibration, velodyne::PcapWriter& writer) {
  const auto slots = firingSlots(scan, spinning, calibration);
  const int columns = spinning.columns;
  const std::size_t lasers = calibration.lasers.size();
  std::vector<velodyne::Firing> firings(static_cast<std::size_t>(columns));
  for (int c = 0; c < columns; ++c) {
    velodyne::Firing& f = firings[std::size_t(c)];
    f.azimuthDeg = 360.0 * c / columns;
    f.time = scan.referenceTime + double(c) / (spinning.rateHz * columns);
    f.range.assign(lasers, 0.0);
    f.intensity.assign(lasers, 0);
  }
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const Point3f& p = scan.cloud.points[i];
    if (!isValidPoint(p) || slots[i].column < 0 || slots[i].column >= columns) continue;
    velodyne::Firing& f = firings[std::size_t(slots[i].column)];
    f.range[std::size_t(slots[i].laser)] =
        std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    f.intensity[std::size_t(slots[i].laser)] =
        std::uint8_t(std::clamp(scan.cloud.intensity[i], 0.0f, 255.0f));
  }
  for (const auto& f : firings) writer.add(f);
}

using PoseList = std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>>;

// Stations along the path: at time k of the drive (spacing m apart), levelled, with a random heading.
PoseList surveyStations(const Scene& scene, const SimulationOptions& options) {
  PoseList poses;
  for (int k = 0; k < options.stations; ++k) {
    const Eigen::Matrix4d along = scene.sensorPose(double(k));
    const double yaw = 2 * kPi * uniform01(mixBits(options.scene.seed ^ 0x57A7109EULL) + std::uint64_t(k));
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    pose.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.topRightCorner<3, 1>() = along.topRightCorner<3, 1>();
    poses.push_back(pose);
  }
  return poses;
}

// A rough placement's error: a translation uniform in the ball of station-perturb m, a rotation of up to
// station-perturb-deg about a uniformly random axis (applied in the station's frame).
Eigen::Matrix4d perturbation(const SimulationOptions& options, std::uint64_t station) {
  const std::uint64_t key = mixBits(options.scene.seed ^ 0xBADC0FFEEULL) ^ mixBits(station);
  auto unit = [&](std::uint64_t k) {
    Eigen::Vector3d v(gaussian(key + 3 * k), gaussian(key + 3 * k + 1), gaussian(key + 3 * k + 2));
    return Eigen::Vector3d(v.normalized());
  };
  const double radius = options.stationPerturb * std::cbrt(uniform01(key ^ 0x11ULL));
  const double angle = options.stationPerturbDeg * kDegToRad * uniform01(key ^ 0x22ULL);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, unit(1)).toRotationMatrix();
  m.topRightCorner<3, 1>() = radius * unit(2);
  return m;
}

// A log's calibration: the packets carry the HDL-32E's and the VLP-16's beams as the simulator casts them.
velodyne::Calibration pcapCalibration(const SimulationOptions& options) {
  const velodyne::Model model = velodyne::modelFromName(options.sensor.name);
  if (options.sensor.kind != "spinning" || model == velodyne::Model::Unknown ||
      model == velodyne::Model::Hdl64e || !options.sensor.azimuthClockwise)
    throw UsageError("format pcap needs the hdl32e or vlp16 preset, not '" + options.sensor.name + "'");
  velodyne::Calibration calibration = velodyne::defaultCalibration(model);
  // The simulator's beams share their firing's azimuth; models whose beams point beside it (VLP-32C,
  // VLS-128 rotational corrections) would need that in the ray casting first.
  for (const auto& laser : calibration.lasers)
    if (laser.azimuthOffsetDeg != 0)
      throw UsageError("format pcap simulates the HDL-32E and VLP-16; the " + options.sensor.name +
                       "'s beams point beside their firing azimuth, which the simulator does not model");
  if (int(calibration.lasers.size()) != options.sensor.rings)
    throw UsageError("sensor '" + options.sensor.name + "' has " + std::to_string(options.sensor.rings) +
                     " rings, its packets " + std::to_string(calibration.lasers.size()) + " lasers");
  return calibration;
}

SpinningOptions spinningOptions(const SimulationOptions& options) {
  SpinningOptions spinning;
  spinning.sensor = options.sensor;
  spinning.rateHz = options.rateHz;
  spinning.columns = options.columns > 0 ? options.columns : columnsForRate(options.sensor, options.rateHz);
  spinning.order = options.order == "auto" ? (options.sensor.pointOrder == "kitti"       ? "kitti"
                                              : options.sensor.pointOrder == "organised" ? "organised"
                                                                                         : "firing")
                                           : options.order;
  spinning.reverseAlternateLines = options.reverseAlternateLines;
  spinning.selfHits = options.selfHits;
  spinning.dropout = options.dropout;
  if (spinning.reverseAlternateLines && spinning.order != "ring")
    throw UsageError("reverse-alternate-lines needs point-order ring");
  if (spinning.order == "organised" && options.format == "bin")
    throw UsageError("organised output needs format pcd or ply");
  if (options.sensor.kind == "spinning" && options.sensor.rings <= 0)
    throw UsageError("sensor '" + options.sensor.name + "' has no beams");
  return spinning;
}

void checkSimulationOptions(const SimulationOptions& options) {
  if (options.frames < 1 || options.frames > 100000) throw UsageError("frames must be between 1 and 100000");
  if (!(options.rateHz >= 1 && options.rateHz <= 50)) throw UsageError("rate must be between 1 and 50 Hz");
  if (options.format != "bin" && options.format != "pcd" && options.format != "ply" &&
      options.format != "las" && options.format != "pcap")
    throw UsageError("format must be bin, pcd, ply, las or pcap");
}

void checkSurveyOptions(const SimulationOptions& options) {
  if (options.stations < 1 || options.stations > 1000)
    throw UsageError("stations must be between 1 and 1000");
  if (options.stations > 1 && options.sensor.kind != "terrestrial")
    throw UsageError("stations are for the terrestrial sensor (--sensor tls)");
}

// What every scan of a run shares.
struct SimulationRun {
  const SimulationOptions& options;
  const Scene& scene;
  const RayCaster& caster;
  const SpinningOptions& spinning;
  const TerrestrialOptions& terrestrial;
  const PoseList& stationPoses;
  bool survey, pcap;
  const velodyne::Calibration& calibration;
  io::WriteOptions write;
  std::string outputDir;
};

SimulatedScan simulateScan(const SimulationRun& run, int frame) {
  const auto& options = run.options;
  const std::string& kind = options.sensor.kind;
  SimulatedScan scan;
  if (kind == "spinning")
    scan = simulateSpinningScan(run.scene, run.caster, run.spinning, frame, options.scene.seed);
  else if (run.survey)
    scan = simulateTerrestrialScan(run.caster, run.terrestrial,
                                   options.scene.seed ^ mixBits(std::uint64_t(frame) + 1),
                                   run.stationPoses[std::size_t(frame)]);
  else if (kind == "terrestrial")
    scan = simulateTerrestrialScan(run.scene, run.caster, run.terrestrial, options.scene.seed);
  else
    scan = simulateAirborneScan(run.scene, run.caster, options.airborne, options.scene.seed);
  // LAS users expect the truth in the classification field too (and the instance as segment).
  if (options.format == "las") {
    io::applySemanticKittiLabels(scan.cloud, scan.labels);
    scan.cloud.classification = scan.truthClass;
  }
  return scan;
}

// A scan's files: its cloud and labels, or (for a log) its labels in packet order, the scan kept for the log.
void writeScan(const SimulationRun& run, int frame, SimulatedScan& scan,
               std::vector<SimulatedScan>& pending) {
  const std::string name = frameName(frame);
  const std::string labels = (fs::path(run.outputDir) / "labels" / (name + ".label")).string();
  if (run.pcap) {
    // Packets go out in frame order after all frames are cast; the labels follow the packets' order.
    const std::vector<std::size_t> order = packetOrder(scan, run.spinning, run.calibration);
    std::vector<std::uint32_t> packetLabels;
    for (std::size_t i : order) packetLabels.push_back(scan.labels[i]);
    io::writeSemanticKittiLabels(labels, packetLabels);
    pending[std::size_t(frame)] = std::move(scan);
  } else {
    io::writeCloud(scan.cloud,
                   (fs::path(run.outputDir) / "scans" / (name + "." + run.options.format)).string(),
                   run.write);
    io::writeSemanticKittiLabels(labels, scan.labels);
  }
}

// poses.txt: the sensor frame of scan i at its reference time in the map frame (scan 0's sensor frame); a
// survey's initial_poses.txt, each station but the first perturbed.
void writeSimulationPoses(
    const SimulationOptions& options, bool survey,
    const std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>>& referencePoses,
    const std::string& outputDir) {
  const bool airborne = options.sensor.kind == "airborne";
  const int frames = int(referencePoses.size());
  io::PoseSequence poses;
  const Eigen::Matrix4d worldToMap =
      airborne ? Eigen::Matrix4d::Identity() : Eigen::Matrix4d(referencePoses[0].inverse());
  for (int frame = 0; frame < frames; ++frame) {
    poses.poses.push_back(airborne ? Eigen::Matrix4d::Identity()
                                   : Eigen::Matrix4d(worldToMap * referencePoses[std::size_t(frame)]));
    poses.timestamps.push_back(frame / options.rateHz);
  }
  io::writePoses((fs::path(outputDir) / "poses.txt").string(), poses, io::PoseFormat::Kitti);
  if (!survey) return;
  io::PoseSequence initial;
  for (int frame = 0; frame < frames; ++frame)
    initial.poses.push_back(frame == 0 ? poses.poses[0]
                                       : Eigen::Matrix4d(poses.poses[std::size_t(frame)] *
                                                         perturbation(options, std::uint64_t(frame))));
  io::writePoses((fs::path(outputDir) / "initial_poses.txt").string(), initial, io::PoseFormat::Kitti);
}

// The scene, long enough for the drive: one static station or flight over a still scene; a survey's stations
// one spacing apart along the path (station k at time k of a drive at spacing m/s).
Scene simulationScene(const SimulationOptions& options, int frames, bool survey) {
  const std::string& kind = options.sensor.kind;
  SceneOptions sceneOptions = options.scene;
  sceneOptions.duration = kind == "spinning" ? (frames + 1) / options.rateHz : survey ? frames : 1.0;
  sceneOptions.mountingHeight = kind == "airborne" ? 1.0 : options.sensor.mountingHeight;
  if (kind != "spinning") sceneOptions.speed = survey ? options.stationSpacing : 0;
  return generateScene(sceneOptions);
}

}  // namespace

void useSensor(SimulationOptions& options, const SensorModel& sensor) {
  options.sensor = sensor;
  options.terrestrial.rangeNoiseSigma = sensor.rangeNoiseSigma;
  options.terrestrial.maxRange = sensor.maxRange;
  options.airborne.rangeNoiseSigma = sensor.rangeNoiseSigma;
  options.airborne.altitude = sensor.mountingHeight;
}

SimulationSummary runSimulation(const SimulationOptions& options, const std::string& outputDir) {
  checkSimulationOptions(options);
  const bool pcap = options.format == "pcap";
  const velodyne::Calibration calibration = pcap ? pcapCalibration(options) : velodyne::Calibration{};
  const std::string kind = options.sensor.kind;
  const SpinningOptions spinning = spinningOptions(options);
  checkSurveyOptions(options);
  const bool survey = kind == "terrestrial" && options.stations > 1;
  const int frames = kind == "spinning" ? options.frames : survey ? options.stations : 1;
  TerrestrialOptions terrestrial = options.terrestrial;
  terrestrial.threads = options.threads;

  const Scene scene = simulationScene(options, frames, survey);
  const RayCaster caster(scene);
  const auto stationPoses = survey ? surveyStations(scene, options) : PoseList{};

  std::error_code ec;
  fs::create_directories(fs::path(outputDir) / "scans", ec);
  fs::create_directories(fs::path(outputDir) / "labels", ec);
  if (ec || !fs::is_directory(fs::path(outputDir) / "scans"))
    throw InputError(outputDir, "cannot create the output folder");

  SimulationRun run{options, scene, caster,      spinning, terrestrial, stationPoses,
                    survey,  pcap,  calibration, {},       outputDir};
  const bool withRing = kind == "spinning" && spinning.order != "kitti";
  run.write.binLayout = withRing ? "xyzir" : "xyzi";
  run.write.pcdEncoding = "binary_compressed";
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> referencePoses(
      static_cast<std::size_t>(frames));
  std::vector<std::size_t> pointCounts(std::size_t(frames), 0);
  std::atomic<int> next{0};
  std::mutex errorLock;
  std::string error;
  Progress progress("simulate", std::size_t(frames));
  std::atomic<int> done{0};
  std::vector<SimulatedScan> pending(pcap ? std::size_t(frames) : 0);
  auto worker = [&] {
    for (int frame = next++; frame < frames; frame = next++) {
      try {
        SimulatedScan scan = simulateScan(run, frame);
        referencePoses[std::size_t(frame)] = scan.referencePose;
        pointCounts[std::size_t(frame)] = scan.cloud.size();
        writeScan(run, frame, scan, pending);
        progress.update(std::size_t(++done));
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(errorLock);
        if (error.empty()) error = e.what();
        next = frames;
      }
    }
  };
  const int threadCount = std::max(1, std::min(options.threads, frames));
  std::vector<std::thread> threads;
  for (int k = 1; k < threadCount; ++k) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  progress.finish();
  if (!error.empty()) throw InputError(outputDir, error);
  if (pcap) {
    velodyne::PcapWriter writer((fs::path(outputDir) / "scans" / "log.pcap").string(), calibration);
    for (const SimulatedScan& scan : pending) addToPcap(scan, spinning, calibration, writer);
    writer.close();
  }
  writeSimulationPoses(options, survey, referencePoses, outputDir);
  AtomicFile description((fs::path(outputDir) / "scene.toml").string());
  description.write(options.sceneDescription);
  description.commit();

  SimulationSummary summary;
  summary.frames = frames;
  summary.primitives = scene.primitives.size();
  for (std::size_t n : pointCounts) summary.points += n;
  for (const auto& entry : fs::recursive_directory_iterator(outputDir, ec))
    if (entry.is_regular_file(ec)) summary.bytes += std::size_t(entry.file_size(ec));
  return summary;
}

}  // namespace sieve::sim
