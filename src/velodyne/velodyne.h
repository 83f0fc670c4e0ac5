// Velodyne logs: pcap captures of the sensor's UDP packets, decoded one revolution at a time (issue 6).
// Models HDL-32E, VLP-16, VLP-32C, HDL-64E and VLS-128; strongest, last and dual return modes; per-laser
// calibration from Velodyne's db.xml or a YAML laser table. Points come out in REP-103 axes
// (docs/velodyne.md): x forward, y left, z up; `ring` = elevation-sorted beam index; `azimuth` (extra field,
// rad, counter-clockwise = atan2(y, x) of the firing direction); `time` (s after the frame's first firing);
// `return` (1 strongest or the only return, 2 the last return when it differs from the strongest).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "../core/point_cloud.h"

namespace sieve::velodyne {

// The Velodyne sensors whose packets the decoder reads.
enum class Model { Unknown, Hdl32e, Vlp16, Vlp32c, Hdl64e, Vls128 };

const char* modelName(Model model);            // "hdl32e", ... (the sensor preset names)
Model modelFromName(const std::string& name);  // Unknown for another name
// The product id byte (byte 1205 of a data packet); HDL-64E packets carry status bytes there instead.
Model modelFromFactoryByte(std::uint8_t byte);
std::uint8_t factoryByte(Model model);

// A log's return mode: its packets' mode byte, dual where second returns show.
enum class ReturnMode { Strongest, Last, Dual };
const char* returnModeName(ReturnMode mode);  // strongest | last | dual

// One laser's corrections, in the conventions of Velodyne's db.xml (converted to metres and degrees).
struct LaserCalibration {
  double elevationDeg = 0;        // vertical angle of the beam
  double azimuthOffsetDeg = 0;    // rotational correction: the beam points at (block azimuth - offset)
  double distanceCorrection = 0;  // m added to every range
  double verticalOffset = 0;      // m, beam origin above the sensor's optical centre
  double horizontalOffset = 0;    // m, beam origin beside it
  std::uint16_t ring = 0;         // elevation-sorted index (filled by finalise())
};

// The lasers' corrections of one sensor.
struct Calibration {
  Model model = Model::Unknown;          // the sensor they belong to
  double distanceResolution = 0.002;     // m per distance unit in the packet
  std::vector<LaserCalibration> lasers;  // by laser id in the packet
  std::string source;                    // "built-in" or the file

  // Fills each laser's ring from the elevation order (ties keep laser order).
  void finalise();
};

// The published table of a model (HDL-64E has none: every unit has its own db.xml).
Calibration defaultCalibration(Model model);
// Velodyne db.xml (angles in degrees, distances in cm) or a YAML laser table (lasers: - {laser_id,
// vert_correction (rad), rot_correction (rad), dist_correction (m), vert_offset_correction (m),
// horiz_offset_correction (m)}, num_lasers, distance_resolution). Throws InputError.
Calibration loadCalibration(const std::string& path, Model model);

// How a log is decoded into frames.
struct DecodeOptions {
  Model model = Model::Unknown;  // Unknown: from the factory byte of the first data packet
  std::string calibrationFile;   // calibration: db.xml or YAML; empty = the model's published table
  int dataPort = 2368;           // data-port: UDP destination port of data packets
  int positionPort = 8308;       // position-port: GPS/position packets (counted, not decoded)
  double minRange = 0.3;         // m, decode-min-range: closer returns are dropped
  double maxRange = 300.0;       // m, decode-max-range
  double cutAngleDeg = 0.0;      // deg, cut-angle: frames start when the firing azimuth (Velodyne's,
                                 // clockwise from forward) passes this angle
  std::size_t firstFrame = 0;    // frames: first frame to return (0-based)
  std::size_t lastFrame = std::size_t(-1);  // last frame to return (inclusive)
  bool keepPartialFrames = false;           // the first and last frames of a log rarely cover a whole turn
  // azimuth-model: how a return's azimuth is interpolated within its block (docs/velodyne.md). Manual: the
  // manuals' firing times (VLP-32C lasers fire in pairs). Nebula: as Tier IV's ROS 2 driver decodes
  // (VLP-16, VLP-32C, VLS-128; the HDL models fall back to the manual's), so maps match ones made with it.
  enum class AzimuthModel { Manual, Nebula } azimuthModel = AzimuthModel::Manual;
};

// What a log held, counted while reading.
struct LogStatistics {
  std::size_t packets = 0;           // records in the capture
  std::size_t dataPackets = 0;       // decoded data packets
  std::size_t positionPackets = 0;   // position/GPS packets (ignored)
  std::size_t otherPackets = 0;      // other protocols, ports or sizes (skipped)
  std::size_t badPackets = 0;        // data packets refused (bad block headers, azimuths, wrong model)
  std::size_t backwardsPackets = 0;  // data packets whose timestamp went backwards (skipped)
  std::size_t truncatedRecords = 0;  // records cut short (snap length, or a capture cut mid-packet)
  std::size_t frames = 0;            // frames completed so far (partial ones included)
  std::size_t points = 0;
  Model model = Model::Unknown;
  ReturnMode returnMode = ReturnMode::Strongest;
  double firstTime = 0, lastTime = 0;  // s, capture timestamps of the first and last data packet
};

// One revolution of the sensor.
struct Frame {
  std::size_t index = 0;  // 0-based revolution in the log
  double startTime = 0;   // s since the epoch (capture clock) of the frame's first firing
  bool complete = false;  // began and ended at the cut angle
  PointCloud cloud;       // x y z intensity ring time (s from startTime), returns in firing order
};

// A pcap/pcapng capture read packet by packet; frames are assembled one revolution at a time, so memory
// holds one frame, never the log. Throws InputError when the file is not a readable capture or holds no
// usable data packet; individual bad packets are skipped and counted (statistics()).
class LogReader {
 public:
  LogReader(const std::string& path, DecodeOptions options);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;
  // The next frame in [firstFrame, lastFrame]; false at the end of the log.
  bool next(Frame& frame);
  const LogStatistics& statistics() const;
  const Calibration& calibration() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// ---- Writing (the simulator's pcap writer and the tests) ----

// One firing of every laser at one azimuth: ranges in m (0 = no return) and intensities, by laser id.
struct Firing {
  double azimuthDeg = 0;  // Velodyne azimuth (clockwise from forward) of the firing's first laser
  double time = 0;        // s, device clock of the firing's first laser
  std::vector<double> range;
  std::vector<std::uint8_t> intensity;
};

// Packs firings into 1206-byte data packets of the model's layout (single strongest return), as the sensor
// does: HDL-32E/VLP-32C one firing per block, VLP-16 two per block, HDL-64E upper+lower block pairs, VLS-128
// four banks. Writes a classic pcap (Ethernet, IPv4, UDP) with a position packet every `positionEvery` s.
class PcapWriter {
 public:
  PcapWriter(const std::string& path, const Calibration& calibration, double epochSeconds = 1767225600.0,
             double positionEvery = 0.1);
  ~PcapWriter();
  void add(const Firing& firing);
  void close();  // flushes the last packet and renames the temp file into place
  // Per-laser firing time after the firing's first laser, s (the model's timing table).
  static double laserTimeOffset(Model model, int laser);
  // Firings per second of the model (the sensor's rotation rate does not change it).
  static double firingRate(Model model);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace sieve::velodyne
