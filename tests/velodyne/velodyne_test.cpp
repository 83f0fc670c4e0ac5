// Velodyne logs (issue 6): simulate -> pcap -> decode gives the simulated points within the packet
// quantisation; the HDL-64E, VLP-32C and VLS-128 layouts decode what was packed; dual returns, link layers
// and calibration files; the real VLP-16 capture against an independent decoder; bad captures are refused or
// skipped and counted.
#include <gtest/gtest.h>

#include <tuple>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>

#include "core/angles.h"
#include "core/config.h"
#include "core/errors.h"
#include "io/cloud_io.h"
#include "io/scan_source.h"
#include "sim/simulate.h"
#include "support/test_support.h"
#include "velodyne/velodyne.h"

namespace sieve::velodyne {
namespace {

constexpr double kDeg = kPi / 180.0;

std::vector<Frame> readAll(const std::string& path, DecodeOptions options = {}) {
  LogReader reader(path, options);
  std::vector<Frame> frames;
  Frame f;
  while (reader.next(f)) frames.push_back(std::move(f));
  return frames;
}

// ---- A capture written byte by byte, independent of PcapWriter (link layers, dual packets, damage) ----

void put16(std::string& s, std::size_t at, std::uint16_t v) {
  s[at] = char(v & 0xFF);
  s[at + 1] = char(v >> 8);
}
void put32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s[at + std::size_t(k)] = char((v >> (8 * k)) & 0xFF);
}

struct Capture {
  int linkType = 1;  // 1 Ethernet, 113 Linux cooked, 101 raw IPv4
  bool vlan = false;
  std::string bytes;
  Capture(int link = 1, bool tagged = false) : linkType(link), vlan(tagged) {
    bytes.assign(24, '\0');
    put32(bytes, 0, 0xA1B2C3D4);
    put16(bytes, 4, 2);
    put16(bytes, 6, 4);
    put32(bytes, 16, 65535);
    put32(bytes, 20, std::uint32_t(link));
  }
  void add(const std::string& payload, int port, double time, int protocol = 17) {
    std::string frame;
    if (linkType == 1) {
      frame.assign(12, '\xFF');
      if (vlan) frame += std::string("\x81\x00\x00\x05", 4);
      frame += std::string("\x08\x00", 2);
    } else if (linkType == 113) {
      frame.assign(14, '\0');
      frame += std::string("\x08\x00", 2);
    }
    std::string ip(20, '\0');
    ip[0] = 0x45;
    const std::size_t total = 20 + 8 + payload.size();
    ip[2] = char(total >> 8);
    ip[3] = char(total & 0xFF);
    ip[8] = 64;
    ip[9] = char(protocol);
    std::string udp(8, '\0');
    udp[0] = char(port >> 8);
    udp[1] = char(port & 0xFF);
    udp[2] = char(port >> 8);
    udp[3] = char(port & 0xFF);
    udp[4] = char((8 + payload.size()) >> 8);
    udp[5] = char((8 + payload.size()) & 0xFF);
    frame += ip + udp + payload;
    std::string record(16, '\0');
    put32(record, 0, std::uint32_t(time));
    put32(record, 4, std::uint32_t(std::lround((time - std::floor(time)) * 1e6)));
    put32(record, 8, std::uint32_t(frame.size()));
    put32(record, 12, std::uint32_t(frame.size()));
    bytes += record + frame;
  }
  void save(const std::string& path) const { test::writeBytes(path, bytes); }
};

// A VLP-16 packet: 12 blocks at azimuth0 + k * step (dual: pairs share an azimuth), every laser with a
// return of `range` m (last) and `range + 1` m (strongest) in dual mode.
std::string vlp16Packet(double azimuth0, double stepDeg, std::uint32_t micros, bool dual, double range) {
  std::string p(1206, '\0');
  for (int b = 0; b < 12; ++b) {
    const std::size_t at = std::size_t(b) * 100;
    put16(p, at, 0xEEFF);
    const int firing = dual ? b / 2 : b;
    put16(p, at + 2, std::uint16_t(std::lround((azimuth0 + firing * stepDeg) * 100)) % 36000);
    const bool strongestBlock = dual && b % 2 == 1;
    for (int c = 0; c < 32; ++c) {
      const double r = range + (strongestBlock && c % 2 == 0 ? 1.0 : 0.0);  // odd channels: identical returns
      put16(p, at + 4 + std::size_t(c) * 3, std::uint16_t(std::lround(r / 0.002)));
      p[at + 6 + std::size_t(c) * 3] = char(strongestBlock ? 200 : 50);
    }
  }
  put32(p, 1200, micros);
  p[1204] = char(dual ? 0x39 : 0x37);
  p[1205] = 0x22;
  return p;
}

// Two turns of VLP-16 packets at 10 Hz: 0.4 deg per block in strongest mode (0.2 per firing sequence).
Capture vlp16Capture(bool dual, int link = 1, bool vlan = false) {
  Capture c(link, vlan);
  const double step = 0.4;  // deg per block (strongest) or per block pair (dual)
  const int firingsPerPacket = dual ? 6 : 12;
  const double packetDeg = step * firingsPerPacket;
  const int packets = int(std::lround(2.5 * 360.0 / packetDeg));
  const double packetSeconds = packetDeg / 3600.0;  // 600 rpm
  for (int k = 0; k < packets; ++k) {
    const double az = std::fmod(k * packetDeg, 360.0);
    const std::uint32_t micros = std::uint32_t(std::lround(1e6 * (10.0 + k * packetSeconds)));
    c.add(vlp16Packet(az, step, micros, dual, 5.0), 2368, 1700000000.0 + k * packetSeconds);
  }
  return c;
}

// ---- simulate -> pcap -> decode ----

struct SimulatedPair {
  std::vector<PointCloud> truth;  // per frame, firing order
  std::vector<Frame> decoded;
  SensorModel sensor;
  int columns = 0;
};

SimulatedPair simulateBoth(const std::string& sensorName, const test::ScratchDir& dir) {
  sim::SimulationOptions o;
  o.sensor = loadSensorPreset(sensorName);
  o.scene.kind = "urban";
  o.scene.seed = 11;
  o.frames = 2;
  o.rateHz = 10;
  o.order = "firing";
  o.format = "pcd";
  sim::runSimulation(o, dir.path("pcd"));
  o.format = "pcap";
  sim::runSimulation(o, dir.path("pcap"));
  SimulatedPair pair;
  pair.sensor = o.sensor;
  pair.columns = sim::columnsForRate(o.sensor, 10);
  for (int f = 0; f < 2; ++f) {
    char name[64];
    std::snprintf(name, sizeof name, "pcd/scans/%06d.pcd", f);
    pair.truth.push_back(io::readCloud(dir.path(name)));
  }
  pair.decoded = readAll(dir.path("pcap/scans/log.pcap"));
  return pair;
}

void expectDecodedEqualsSimulated(const std::string& sensorName) {
  test::ScratchDir dir;
  const SimulatedPair pair = simulateBoth(sensorName, dir);
  const Calibration calibration = defaultCalibration(modelFromName(sensorName));
  ASSERT_EQ(pair.decoded.size(), 2u) << "both simulated turns come back whole";
  std::vector<int> laserOfRing(calibration.lasers.size());
  for (std::size_t k = 0; k < calibration.lasers.size(); ++k)
    laserOfRing[calibration.lasers[k].ring] = int(k);
  double worstRange = 0, worstAngleDeg = 0, worstTime = 0;
  for (std::size_t f = 0; f < 2; ++f) {
    const PointCloud& truth = pair.truth[f];
    const PointCloud& decoded = pair.decoded[f].cloud;
    ASSERT_TRUE(pair.decoded[f].complete);
    ASSERT_EQ(decoded.size(), truth.size()) << "frame " << f;
    // The packets hold each firing's lasers in laser-id order; the simulator writes rings in order.
    std::vector<std::size_t> order(truth.size());
    std::vector<std::pair<int, int>> key(truth.size());
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const double delay = pair.sensor.firingOffsetsUs[truth.ring[i]] * 1e-6;
      key[i] = {int(std::lround((truth.time[i] - delay) * 10.0 * pair.columns)), laserOfRing[truth.ring[i]]};
      order[i] = i;
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
    const ExtraField* azimuth = decoded.findExtra("azimuth");
    ASSERT_NE(azimuth, nullptr);
    for (std::size_t i = 0; i < decoded.size(); ++i) {
      const Point3f& p = decoded.points[i];
      const Point3f& q = truth.points[order[i]];
      ASSERT_EQ(decoded.ring[i], truth.ring[order[i]]) << i;
      ASSERT_EQ(decoded.returnNumber[i], 1);
      const double rp = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
      const double rq = std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z);
      worstRange = std::max(worstRange, std::abs(rp - rq));
      const double cosine = (double(p.x) * q.x + double(p.y) * q.y + double(p.z) * q.z) / (rp * rq);
      worstAngleDeg = std::max(worstAngleDeg, std::acos(std::min(1.0, cosine)) / kDeg);
      worstTime = std::max(worstTime, std::abs(decoded.time[i] - truth.time[order[i]]));
      ASSERT_NEAR(std::remainder(azimuth->values[i] - std::atan2(p.y, p.x), 2 * kPi), 0.0, 1e-3);
      ASSERT_EQ(decoded.intensity[i], truth.intensity[order[i]]);
    }
  }
  std::printf("%s: worst range error %.5f m, worst direction error %.5f deg, worst time error %.2f us\n",
              sensorName.c_str(), worstRange, worstAngleDeg, worstTime * 1e6);
  EXPECT_LE(worstRange, 0.0011);    // half the 2 mm distance unit, plus float rounding
  EXPECT_LE(worstAngleDeg, 0.011);  // the 0.01 deg azimuth unit (and the published vs preset elevations)
  // Firings are timed by the manual's cycle (46.08 / 110.592 us per block); the simulator spreads 2160 / 1800
  // columns over 0.1 s (46.3 / 111.1 us), which drifts by up to 0.5 us per block within a packet.
  EXPECT_LE(worstTime, 8e-6);
}

TEST(VelodyneLog, SimulatedHdl32eDecodesToTheSimulatedPoints) {
  expectDecodedEqualsSimulated("hdl32e");
}

TEST(VelodyneLog, SimulatedVlp16DecodesToTheSimulatedPoints) {
  expectDecodedEqualsSimulated("vlp16");
}

// ---- the other layouts: pack firings, decode, compare with the model equations ----

struct Packed {
  std::vector<Firing> firings;
  std::vector<Frame> frames;
};

Packed packAndDecode(const Calibration& calibration, const std::string& path, DecodeOptions options,
                     double turns = 3.2) {
  PcapWriter writer(path, calibration);
  const double rate = PcapWriter::firingRate(calibration.model);
  const int perTurn = int(std::lround(rate / 10.0));  // 10 Hz
  Packed packed;
  const int count = int(turns * perTurn);
  for (int k = 0; k < count; ++k) {
    Firing f;
    f.azimuthDeg = std::fmod(360.0 * k / perTurn + 180.0, 360.0);  // the log starts mid-turn
    f.time = 5.0 + k / rate;
    for (std::size_t l = 0; l < calibration.lasers.size(); ++l) {
      f.range.push_back(k % 7 == 3 && l % 5 == 0 ? 0.0 : 3.0 + 0.037 * double(l) + 0.01 * (k % 13));
      f.intensity.push_back(std::uint8_t((l * 7 + std::size_t(k)) % 256));
    }
    writer.add(f);
    packed.firings.push_back(f);
  }
  writer.close();
  packed.frames = readAll(path, options);
  return packed;
}

// Expected point of a laser fired at Velodyne azimuth `azimuthDeg` with range r (db.xml model, REP-103).
Point3f expectedPoint(const LaserCalibration& l, double azimuthDeg, double r) {
  const double theta = (azimuthDeg - l.azimuthOffsetDeg) * kDeg, omega = l.elevationDeg * kDeg;
  const double d = r;  // ranges were packed with their distance correction removed
  const double xy = d * std::cos(omega) - l.verticalOffset * std::sin(omega);
  const double xv = xy * std::sin(theta) - l.horizontalOffset * std::cos(theta);
  const double yv = xy * std::cos(theta) + l.horizontalOffset * std::sin(theta);
  const double z = d * std::sin(omega) + l.verticalOffset * std::cos(omega);
  return {float(yv), float(-xv), float(z)};
}

void expectLayoutDecodes(const Calibration& calibration, DecodeOptions options) {
  test::ScratchDir dir;
  const Packed packed = packAndDecode(calibration, dir.path("log.pcap"), options);
  ASSERT_EQ(packed.frames.size(), 2u)
      << modelName(calibration.model) << ": the half turns at the ends are dropped";
  const double rate = PcapWriter::firingRate(calibration.model);
  const int perTurn = int(std::lround(rate / 10.0));
  // Frame 0 starts at the first firing at or after azimuth 0.
  int firing = 0;
  while (packed.firings[std::size_t(firing)].azimuthDeg > 1.0) ++firing;
  double worst = 0;
  std::size_t checked = 0;
  for (const Frame& frame : packed.frames) {
    ASSERT_TRUE(frame.complete);
    std::size_t i = 0;
    for (int k = 0; k < perTurn; ++k, ++firing) {
      const Firing& f = packed.firings[std::size_t(firing)];
      // Per-laser azimuth: the firing's plus the turn made until that laser fires.
      for (int bank = 0; bank * 32 < int(calibration.lasers.size()); ++bank)
        for (int channel = 0; channel < 32 && bank * 32 + channel < int(calibration.lasers.size());
             ++channel) {
          const int laser = bank * 32 + channel;
          if (f.range[std::size_t(laser)] == 0) continue;
          const double offset = PcapWriter::laserTimeOffset(calibration.model, laser);
          const double azimuth = f.azimuthDeg + 360.0 * (rate / perTurn) * offset;
          ASSERT_LT(i, frame.cloud.size());
          const Point3f e =
              expectedPoint(calibration.lasers[std::size_t(laser)], azimuth, f.range[std::size_t(laser)]);
          const Point3f& p = frame.cloud.points[i];
          worst = std::max(worst, double(std::hypot(p.x - e.x, p.y - e.y, p.z - e.z)));
          ASSERT_EQ(frame.cloud.ring[i], calibration.lasers[std::size_t(laser)].ring);
          ASSERT_EQ(frame.cloud.intensity[i], float(f.intensity[std::size_t(laser)]));
          ++i;
          ++checked;
        }
    }
    EXPECT_EQ(i, frame.cloud.size());
  }
  std::printf("%s: %zu points, worst position error %.4f m\n", modelName(calibration.model), checked, worst);
  // Packets quantise azimuth to 0.01 deg (1.3 mm at the 7.7 m of the farthest simulated laser) and range to
  // the distance unit.
  EXPECT_LT(worst, 0.0035);
}

TEST(VelodyneLog, Vlp32cLayoutDecodes) {
  expectLayoutDecodes(defaultCalibration(Model::Vlp32c), {});
}

TEST(VelodyneLog, Vls128LayoutDecodes) {
  expectLayoutDecodes(defaultCalibration(Model::Vls128), {});
}

// A db.xml like a real HDL-64E S2 unit's: per-laser rotational, distance and offset corrections.
std::string hdl64eDbXml() {
  const SensorModel preset = loadSensorPreset("hdl64e");
  std::string xml = "<?xml version=\"1.0\"?>\n<boost_serialization><DB><points_><count>64</count>\n";
  for (int k = 0; k < 64; ++k) {
    // Upper block lasers 0-31 are the upper beams; ids interleave like the real units.
    const int ring = k < 32 ? 32 + (k % 2 ? 16 + k / 2 : k / 2) : (k % 2 ? 16 + (k - 32) / 2 : (k - 32) / 2);
    char item[512];
    std::snprintf(
        item, sizeof item,
        "<item><px><id_>%d</id_><rotCorrection_>%.4f</rotCorrection_><vertCorrection_>%.4f"
        "</vertCorrection_><distCorrection_>%.2f</distCorrection_><vertOffsetCorrection_>%.2f"
        "</vertOffsetCorrection_><horizOffsetCorrection_>%.2f</horizOffsetCorrection_></px></item>\n",
        k, -5.0 + 0.15 * k, preset.elevationDeg[std::size_t(ring)], 110.0 + k % 9, 19.5 + 0.1 * (k % 3),
        k % 2 ? 2.6 : -2.6);
    xml += item;
  }
  return xml + "</points_></DB></boost_serialization>\n";
}

TEST(VelodyneLog, Hdl64eDecodesWithItsDbXml) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("db.xml"), hdl64eDbXml());
  const Calibration calibration = loadCalibration(dir.path("db.xml"), Model::Hdl64e);
  ASSERT_EQ(calibration.lasers.size(), 64u);
  EXPECT_NEAR(calibration.lasers[3].distanceCorrection, 1.13, 1e-9);  // cm in the file
  EXPECT_NEAR(calibration.lasers[1].horizontalOffset, 0.026, 1e-9);
  DecodeOptions options;
  options.model = Model::Hdl64e;
  options.calibrationFile = dir.path("db.xml");
  expectLayoutDecodes(calibration, options);
  // Without --calibration the 64E is refused with a reason.
  PcapWriter writer(dir.path("64.pcap"), calibration);
  Firing f;
  f.range.assign(64, 10.0);
  f.intensity.assign(64, 1);
  writer.add(f);
  writer.close();
  DecodeOptions bare;
  bare.model = Model::Hdl64e;
  EXPECT_THROW(LogReader(dir.path("64.pcap"), bare), UsageError);
  // Its packets carry no product id: detection asks for --sensor.
  try {
    readAll(dir.path("64.pcap"));
    FAIL() << "an HDL-64E log without --sensor must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--sensor hdl64e"), std::string::npos) << e.what();
  }
}

// An HDL-64E has no return-mode byte: a bank repeated at one azimuth with returns is its second return.
TEST(VelodyneLog, Hdl64eDualBlocksGiveBothReturns) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("db.xml"), hdl64eDbXml());
  Capture capture;
  const int packets = 2 * 2083 / 3 + 10;  // three firings (upper, upper, lower, lower) per packet, 2+ turns
  for (int k = 0; k < packets; ++k) {
    std::string p(1206, '\0');
    for (int b = 0; b < 12; ++b) {
      const std::size_t at = std::size_t(b) * 100;
      put16(p, at, b % 4 < 2 ? 0xEEFF : 0xDDFF);
      put16(p, at + 2,
            std::uint16_t(std::lround(std::fmod((k * 3 + b / 4) * 360.0 / 2083, 360.0) * 100)) % 36000);
      const bool second = b % 2 == 1;
      for (int c = 0; c < 32; ++c)
        put16(p, at + 4 + std::size_t(c) * 3, std::uint16_t((second ? 9.0 : 7.0) / 0.002));
    }
    put32(p, 1200, std::uint32_t(1000000 + k * 144));
    capture.add(p, 2368, 1700000000.0 + k * 144e-6);
  }
  capture.save(dir.path("64dual.pcap"));
  DecodeOptions options;
  options.model = Model::Hdl64e;
  options.calibrationFile = dir.path("db.xml");
  LogReader reader(dir.path("64dual.pcap"), options);
  Frame frame;
  ASSERT_TRUE(reader.next(frame));
  EXPECT_EQ(reader.statistics().returnMode, ReturnMode::Dual);
  std::size_t strongest = 0, last = 0;
  for (std::size_t i = 0; i < frame.cloud.size(); ++i)
    (frame.cloud.returnNumber[i] == 1 ? strongest : last) += 1;
  EXPECT_GT(strongest, 0u);
  EXPECT_EQ(strongest, last);  // every laser, both returns
  EXPECT_EQ(frame.cloud.size() % 128, 0u);
}

// ---- dual returns, link layers, frame ranges ----

TEST(VelodyneLog, DualReturnsKeepBothAndWriteIdenticalOnce) {
  test::ScratchDir dir;
  vlp16Capture(true).save(dir.path("dual.pcap"));
  LogReader reader(dir.path("dual.pcap"), {});
  Frame frame;
  ASSERT_TRUE(reader.next(frame));
  EXPECT_EQ(reader.statistics().returnMode, ReturnMode::Dual);
  std::size_t strongest = 0, last = 0;
  for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
    const Point3f& p = frame.cloud.points[i];
    const double r = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    if (frame.cloud.returnNumber[i] == 1) {
      ++strongest;
      EXPECT_EQ(frame.cloud.intensity[i], 200.0f);
    } else {
      ++last;
      EXPECT_NEAR(r, 5.0, 0.002);
      EXPECT_EQ(frame.cloud.intensity[i], 50.0f);
    }
  }
  // Per firing: 16 lasers strongest; the 8 whose returns differ also give their last return.
  EXPECT_EQ(strongest, 2 * last);
  EXPECT_EQ(strongest + last, frame.cloud.size());
  // 0.4 deg per block pair, two sequences each: 1800 firings per turn, 16 lasers, 1.5 points each.
  EXPECT_EQ(frame.cloud.size(), std::size_t(900 * 2 * 24));
}

TEST(VelodyneLog, LinkLayersAndVlanTagsDecodeAlike) {
  test::ScratchDir dir;
  vlp16Capture(false, 1, false).save(dir.path("eth.pcap"));
  vlp16Capture(false, 1, true).save(dir.path("vlan.pcap"));
  vlp16Capture(false, 113).save(dir.path("sll.pcap"));
  vlp16Capture(false, 101).save(dir.path("raw.pcap"));
  const auto reference = readAll(dir.path("eth.pcap"));
  ASSERT_EQ(reference.size(), 2u);
  EXPECT_EQ(reference[0].cloud.size(), std::size_t(1800 * 16));
  for (const char* name : {"vlan.pcap", "sll.pcap", "raw.pcap"}) {
    const auto frames = readAll(dir.path(name));
    ASSERT_EQ(frames.size(), reference.size()) << name;
    test::expectSamePoints(frames[1].cloud, reference[1].cloud);
  }
  // The time of a point: the packet's microseconds plus its place in the firing table.
  const PointCloud& c = reference[0].cloud;
  EXPECT_NEAR(c.time[17], 55.296e-6 + 1 * 2.304e-6, 1e-9);  // block 0, second sequence, laser 1
}

// The same packets as a pcapng file (section header, interface description, enhanced packet blocks).
std::string toPcapng(const Capture& classic) {
  auto block = [](std::uint32_t type, const std::string& body) {
    std::string padded = body;
    while (padded.size() % 4) padded += '\0';
    std::string b(8, '\0');
    put32(b, 0, type);
    put32(b, 4, std::uint32_t(12 + padded.size()));
    b += padded;
    std::string tail(4, '\0');
    put32(tail, 0, std::uint32_t(12 + padded.size()));
    return b + tail;
  };
  std::string shb(16, '\0');
  put32(shb, 0, 0x1A2B3C4D);
  put16(shb, 4, 1);
  for (int k = 8; k < 16; ++k) shb[std::size_t(k)] = '\xFF';  // section length unknown
  std::string idb(8, '\0');
  put16(idb, 0, std::uint16_t(classic.linkType));
  put32(idb, 4, 65535);
  std::string out = block(0x0A0D0D0A, shb) + block(1, idb);
  std::size_t at = 24;
  while (at + 16 <= classic.bytes.size()) {
    const std::string& b = classic.bytes;
    auto get32 = [&](std::size_t k) {
      return std::uint32_t((unsigned char)b[k]) | (std::uint32_t((unsigned char)b[k + 1]) << 8) |
             (std::uint32_t((unsigned char)b[k + 2]) << 16) | (std::uint32_t((unsigned char)b[k + 3]) << 24);
    };
    const std::uint64_t micros = std::uint64_t(get32(at)) * 1000000ULL + get32(at + 4);
    const std::uint32_t length = get32(at + 8);
    std::string epb(20, '\0');
    put32(epb, 4, std::uint32_t(micros >> 32));
    put32(epb, 8, std::uint32_t(micros & 0xFFFFFFFFULL));
    put32(epb, 12, length);
    put32(epb, 16, length);
    out += block(6, epb + b.substr(at + 16, length));
    at += 16 + length;
  }
  return out;
}

TEST(VelodyneLog, PcapngCutAngleAndRangeFilter) {
  test::ScratchDir dir;
  const Capture classic = vlp16Capture(false);
  classic.save(dir.path("log.pcap"));
  test::writeBytes(dir.path("log.pcapng"), toPcapng(classic));
  const auto a = readAll(dir.path("log.pcap")), b = readAll(dir.path("log.pcapng"));
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    test::expectSamePoints(a[k].cloud, b[k].cloud);
    EXPECT_NEAR(a[k].startTime, b[k].startTime, 1e-6);
  }
  // A cut at 90 deg (Velodyne's clockwise azimuth): every turn starts at the firing at 90 deg, i.e. at
  // REP-103 azimuth -90 deg.
  DecodeOptions cut;
  cut.cutAngleDeg = 90;
  const auto turned = readAll(dir.path("log.pcap"), cut);
  ASSERT_EQ(turned.size(), 2u);
  const ExtraField* azimuth = turned[0].cloud.findExtra("azimuth");
  ASSERT_NE(azimuth, nullptr);
  EXPECT_NEAR(azimuth->values[0], -kPi / 2, 0.2 * kDeg);
  EXPECT_EQ(turned[0].cloud.size(), a[0].cloud.size());
  // Every return is 5 m away: a range window that excludes it leaves no point, one that includes it all.
  DecodeOptions nearOnly;
  nearOnly.maxRange = 4.0;
  nearOnly.keepPartialFrames = true;
  const auto none = readAll(dir.path("log.pcap"), nearOnly);
  ASSERT_EQ(none.size(), 3u);  // the turns are there, empty
  for (const auto& f : none) EXPECT_EQ(f.cloud.size(), 0u);
}

TEST(VelodyneLog, FrameRangeAndPartialTurns) {
  test::ScratchDir dir;
  vlp16Capture(false).save(dir.path("log.pcap"));
  DecodeOptions options;
  options.keepPartialFrames = true;
  const auto all = readAll(dir.path("log.pcap"), options);
  ASSERT_EQ(all.size(), 3u);  // 2.5 turns from azimuth 0: two whole, one half
  EXPECT_TRUE(all[0].complete && all[1].complete);
  EXPECT_FALSE(all[2].complete);
  EXPECT_NEAR(all[1].startTime - all[0].startTime, 0.1, 1e-4);
  io::ReadOptions read;
  read.frames = "1:1";
  io::ScanSource source({dir.path("log.pcap")}, read);
  io::ScanItem item;
  ASSERT_TRUE(source.next(item));
  EXPECT_EQ(item.name, "000001");
  test::expectSamePoints(item.cloud, all[1].cloud);
  EXPECT_FALSE(source.next(item));
  std::size_t first, last;
  EXPECT_THROW(io::parseFrameRange("3:1", first, last), UsageError);
  EXPECT_THROW(io::parseFrameRange("a:b", first, last), UsageError);
  io::parseFrameRange("4:", first, last);
  EXPECT_EQ(first, 4u);
  EXPECT_EQ(last, std::size_t(-1));
}

// ---- calibration files ----

TEST(VelodyneCalibration, YamlFlowAndBlockStylesAndDbXmlAgree) {
  test::ScratchDir dir;
  // ROS driver style (flow mappings).
  std::string flow = "lasers:\n";
  std::string xml = "<boost_serialization><DB><points_>\n";
  for (int k = 0; k < 16; ++k) {
    const double e = (k % 2 ? 1 + (k - 1) : -15 + k) * kDeg;
    char line[300];
    std::snprintf(line, sizeof line,
                  "- {dist_correction: 0.01, laser_id: %d, rot_correction: %.6f, vert_correction: %.12f,\n"
                  "  vert_offset_correction: 0.0112, horiz_offset_correction: 0.0}\n",
                  k, 0.01 * k, e);
    flow += line;
    std::snprintf(line, sizeof line,
                  "<item><px><id_>%d</id_><rotCorrection_>%.9f</rotCorrection_><vertCorrection_>%.9f"
                  "</vertCorrection_><distCorrection_>1.0</distCorrection_><vertOffsetCorrection_>1.12"
                  "</vertOffsetCorrection_></px></item>\n",
                  k, 0.01 * k / kDeg, e / kDeg);
    xml += line;
  }
  flow += "num_lasers: 16\ndistance_resolution: 0.002\n";
  test::writeBytes(dir.path("flow.yaml"), flow);
  test::writeBytes(dir.path("db.xml"), xml + "</points_></DB></boost_serialization>\n");
  const Calibration a = loadCalibration(dir.path("flow.yaml"), Model::Vlp16);
  const Calibration b = loadCalibration(dir.path("db.xml"), Model::Vlp16);
  const Calibration builtIn = defaultCalibration(Model::Vlp16);
  ASSERT_EQ(a.lasers.size(), 16u);
  for (std::size_t k = 0; k < 16; ++k) {
    EXPECT_NEAR(a.lasers[k].elevationDeg, builtIn.lasers[k].elevationDeg, 1e-9);
    EXPECT_NEAR(a.lasers[k].elevationDeg, b.lasers[k].elevationDeg, 1e-6);
    EXPECT_NEAR(a.lasers[k].azimuthOffsetDeg, b.lasers[k].azimuthOffsetDeg, 1e-6);
    EXPECT_NEAR(a.lasers[k].distanceCorrection, b.lasers[k].distanceCorrection, 1e-9);
    EXPECT_NEAR(a.lasers[k].verticalOffset, b.lasers[k].verticalOffset, 1e-9);
    EXPECT_EQ(a.lasers[k].ring, builtIn.lasers[k].ring);
  }
  EXPECT_EQ(builtIn.lasers[1].ring, 8);  // +1 deg is the ninth beam from the bottom
  // The block style of the nebula table shipped with the real capture.
  SIEVE_REQUIRE_DATA("velodyne_vlp16/VLP16.yaml");
  const Calibration nebula = loadCalibration(dataFile, Model::Vlp16);
  for (std::size_t k = 0; k < 16; ++k)
    EXPECT_NEAR(nebula.lasers[k].elevationDeg, builtIn.lasers[k].elevationDeg, 1e-9);
}

TEST(VelodyneCalibration, BadTablesAreRefusedWithTheirReason) {
  test::ScratchDir dir;
  auto refused = [&](const std::string& text, Model model, const std::string& reason) {
    test::writeBytes(dir.path("c.yaml"), text);
    try {
      loadCalibration(dir.path("c.yaml"), model);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  refused("lasers:\n- {laser_id: 0, vert_correction: 0.1}\n", Model::Vlp16, "1 lasers, but the vlp16 has 16");
  refused("hello: world\n", Model::Vlp16, "no 'lasers:'");
  refused("lasers:\n- {laser_id: 0, vert_correction: 9.0}\n", Model::Unknown, "out of range");
  refused("lasers:\n- {laser_id: 0, vert_correction: abc}\n- {laser_id: 1}\n", Model::Unknown,
          "no vert_correction");
  refused("<px><id_>0</id_><vertCorrection_>1</vertCorrection_></px>", Model::Unknown, "rotCorrection_");
  EXPECT_THROW(loadCalibration(dir.path("absent.xml"), Model::Vlp16), InputError);
}

// The settings the Nebula reference clouds were decoded with (VLP16.param.yaml, VLP32.param.yaml): the
// calibration beside the capture, 0.3 to 300 m.
DecodeOptions nebulaSettings(const std::string& folder, const std::string& calibration) {
  DecodeOptions options;
  options.calibrationFile = folder + "/" + calibration;
  options.minRange = 0.3;
  options.maxRange = 300.0;
  return options;
}

// ---- the real VLP-16 capture against an independent decoder (nebula, VLP16.param.yaml) ----

TEST(VelodyneLog, RealVlp16CaptureMatchesTheIndependentDecoder) {
  SIEVE_REQUIRE_DATA("velodyne_vlp16/vlp16.pcap");
  const std::string folder = std::filesystem::path(dataFile).parent_path().string();
  const PointCloud reference = io::readCloud(folder + "/reference_1673400472138016708.pcd");
  const DecodeOptions options = nebulaSettings(folder, "VLP16.yaml");
  LogReader reader(dataFile, options);
  // The reference frame is the turn that ends at its stamp (1673400472.138 s).
  Frame frame, match;
  bool found = false;
  while (reader.next(frame))
    if (std::abs(frame.startTime + 0.1 - 1673400472.138) < 0.01) {
      match = frame;
      found = true;
    }
  ASSERT_TRUE(found);
  EXPECT_EQ(reader.statistics().model, Model::Vlp16);
  EXPECT_EQ(reader.statistics().returnMode, ReturnMode::Dual);
  const PointCloud& ours = match.cloud;
  EXPECT_NEAR(double(ours.size()), double(reference.size()), 0.01 * reference.size());
  // Index our points by ring and distance unit.
  std::map<std::pair<int, long>, std::vector<std::size_t>> byRingAndRange;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    const Point3f& p = ours.points[i];
    byRingAndRange[{ours.ring[i],
                    std::lround(std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z) /
                                0.002)}]
        .push_back(i);
  }
  std::size_t within1cm = 0, sameReturn = 0;
  for (std::size_t j = 0; j < reference.size(); ++j) {
    const Point3f& q = reference.points[j];
    const double r = std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z);
    double nearest = 1e9, nearestAzimuth = 1e9;
    for (long d = -1; d <= 1; ++d) {
      auto it = byRingAndRange.find({reference.ring[j], std::lround(r / 0.002) + d});
      if (it == byRingAndRange.end()) continue;
      for (std::size_t i : it->second) {
        const Point3f& p = ours.points[i];
        nearest = std::min(nearest, double(std::hypot(p.x - q.x, p.y - q.y, p.z - q.z)));
        nearestAzimuth = std::min(
            nearestAzimuth, std::abs(std::remainder(std::atan2(p.y, p.x) - std::atan2(q.y, q.x), 2 * kPi)));
      }
    }
    within1cm += nearest <= 0.01;
    // The same return: same beam, same range, azimuth within one block pair (0.4 deg).
    sameReturn += nearestAzimuth <= 0.41 * kDeg;
  }
  const double fraction1cm = double(within1cm) / double(reference.size());
  const double fractionSame = double(sameReturn) / double(reference.size());
  std::printf("VLP-16 reference: %zu points, ours %zu; within 1 cm %.4f; same beam, range and block %.4f\n",
              reference.size(), ours.size(), fraction1cm, fractionSame);
  // Every reference return is ours; positions agree within 1 cm except where the reference decoder places
  // dual-return blocks without the per-laser azimuth interpolation of the VLP-16 manual (docs/velodyne.md).
  EXPECT_GE(fractionSame, 0.995);
  EXPECT_GE(fraction1cm, 0.95);
}

// The fraction of `reference`'s points with one of `ours` within `tolerance` (m), through a hash of
// tolerance-sized cells.
double fractionMatched(const PointCloud& ours, const PointCloud& reference, double tolerance) {
  std::map<std::array<long, 3>, std::vector<std::size_t>> cells;
  auto cellOf = [&](const Point3f& p) {
    return std::array<long, 3>{std::lround(std::floor(p.x / tolerance)),
                               std::lround(std::floor(p.y / tolerance)),
                               std::lround(std::floor(p.z / tolerance))};
  };
  for (std::size_t i = 0; i < ours.size(); ++i) cells[cellOf(ours.points[i])].push_back(i);
  std::size_t matched = 0;
  for (const Point3f& q : reference.points) {
    const auto c = cellOf(q);
    bool found = false;
    for (long dx = -1; dx <= 1 && !found; ++dx)
      for (long dy = -1; dy <= 1 && !found; ++dy)
        for (long dz = -1; dz <= 1 && !found; ++dz) {
          auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells.end()) continue;
          for (std::size_t i : it->second) {
            const Point3f& p = ours.points[i];
            if (std::hypot(p.x - q.x, p.y - q.y, p.z - q.z) <= tolerance) found = true;
          }
        }
    matched += found;
  }
  return reference.empty() ? 0 : double(matched) / double(reference.size());
}

// Issue 20: the VLP-32C capture scans 270 -> 90 deg; 5 of its 379 packets hold the jump across the unscanned
// sector, which is the field of view's edge, not damage.
TEST(VelodyneLog, RealVlp32cRestrictedFieldOfViewKeepsEveryPacket) {
  SIEVE_REQUIRE_DATA("velodyne_vlp32c/vlp32c.pcap");
  const std::string folder = std::filesystem::path(dataFile).parent_path().string();
  const PointCloud reference = io::readCloud(folder + "/reference_1713492677464078412.pcd");
  const DecodeOptions options = nebulaSettings(folder, "VLP32.yaml");
  LogReader reader(dataFile, options);
  // Nebula cuts its turns elsewhere: the reference is matched against all our frames together.
  Frame frame;
  PointCloud all;
  while (reader.next(frame))
    all.points.insert(all.points.end(), frame.cloud.points.begin(), frame.cloud.points.end());
  EXPECT_EQ(reader.statistics().badPackets, 0u);
  EXPECT_EQ(reader.statistics().model, Model::Vlp32c);
  const double within1cm = fractionMatched(all, reference, 0.01),
               within5cm = fractionMatched(all, reference, 0.05);
  std::printf("VLP-32C reference: %zu points; within 1 cm %.4f, 5 cm %.4f\n", reference.size(), within1cm,
              within5cm);
  // The manual's azimuths (pairs share an offset) against Nebula's (docs/velodyne.md): measured 0.873, 0.996.
  EXPECT_GE(within1cm, 0.85);
  EXPECT_GE(within5cm, 0.99);
}

// Issue 20: --azimuth-model nebula reproduces Tier IV's ROS 2 decoder on both real captures.
TEST(VelodyneLog, NebulaAzimuthModelReproducesTheRosDriver) {
  for (const auto& [capture, referenceName, calibrationName] :
       {std::tuple<std::string, std::string, std::string>{"velodyne_vlp16/vlp16.pcap",
                                                          "reference_1673400472138016708.pcd", "VLP16.yaml"},
        {"velodyne_vlp32c/vlp32c.pcap", "reference_1713492677464078412.pcd", "VLP32.yaml"}}) {
    const std::string path = test::dataDir() + "/" + capture;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
    const std::string folder = std::filesystem::path(path).parent_path().string();
    const PointCloud reference = io::readCloud(folder + "/" + referenceName);
    DecodeOptions options = nebulaSettings(folder, calibrationName);
    options.keepPartialFrames = true;
    PointCloud all[2];
    for (int model = 0; model < 2; ++model) {
      options.azimuthModel =
          model ? DecodeOptions::AzimuthModel::Nebula : DecodeOptions::AzimuthModel::Manual;
      LogReader reader(path, options);
      Frame frame;
      while (reader.next(frame))
        all[model].points.insert(all[model].points.end(), frame.cloud.points.begin(),
                                 frame.cloud.points.end());
    }
    const double manual = fractionMatched(all[0], reference, 0.01),
                 nebula = fractionMatched(all[1], reference, 0.01);
    std::printf("%s: within 1 cm of Nebula's points: manual %.4f, nebula %.4f\n", capture.c_str(), manual,
                nebula);
    EXPECT_GE(nebula, 0.999) << capture;
    EXPECT_GE(nebula, manual) << capture;
  }
}

// Issue 20: the VLS-128 YAML that circulates with some drivers says distance_resolution 0.007; the model's
// 0.004 m is used (with a warning), not the file's x1.75.
TEST(VelodyneCalibration, TheModelsDistanceUnitWinsOverTheFiles) {
  SIEVE_REQUIRE_DATA("velodyne_calibration/VLS128.yaml");
  EXPECT_DOUBLE_EQ(loadCalibration(dataFile, Model::Vls128).distanceResolution, 0.004);
  test::ScratchDir dir;
  std::string yaml = "lasers:\n";
  for (int k = 0; k < 16; ++k)
    yaml += "- {laser_id: " + std::to_string(k) +
            ", rot_correction: 0.0, vert_correction: " + std::to_string((-15 + 2 * k) * 3.14159265 / 180) +
            "}\n";
  test::writeBytes(dir.path("vlp16.yaml"), yaml + "num_lasers: 16\ndistance_resolution: 0.004\n");
  EXPECT_DOUBLE_EQ(loadCalibration(dir.path("vlp16.yaml"), Model::Vlp16).distanceResolution, 0.002);
}

// ---- bad captures ----

TEST(VelodyneLog, BadCapturesAreRefusedOrSkippedAndCounted) {
  test::ScratchDir dir;
  // Not a capture at all.
  test::writeBytes(dir.path("text.pcap"), "this is not a capture\n");
  EXPECT_THROW(LogReader(dir.path("text.pcap"), {}), InputError);
  EXPECT_THROW(LogReader(dir.path("absent.pcap"), {}), InputError);
  // A capture of another protocol: DNS-sized UDP and TCP, no Velodyne packet.
  Capture other;
  for (int k = 0; k < 20; ++k) other.add(std::string(80, 'x'), 53, 1.0 + k);
  for (int k = 0; k < 5; ++k) other.add(std::string(1206, 'x'), 2368, 30.0 + k, 6);
  other.save(dir.path("other.pcap"));
  try {
    readAll(dir.path("other.pcap"));
    ADD_FAILURE() << "a capture without Velodyne packets must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no Velodyne data packets"), std::string::npos) << e.what();
  }
  // Garbage payloads of the right size among good packets; azimuths out of range; timestamps backwards.
  Capture good = vlp16Capture(false);
  std::string damaged = good.bytes;
  {
    Capture extra;
    std::string garbage(1206, '\0');
    for (std::size_t k = 0; k < garbage.size(); ++k) garbage[k] = char((k * 131 + 7) % 251);
    garbage[1205] = 0x22;
    extra.add(garbage, 2368, 1700000001.0);
    std::string badAzimuth = vlp16Packet(10.0, 0.4, 10500000, false, 5.0);
    put16(badAzimuth, 2 + 500, 40000);
    extra.add(badAzimuth, 2368, 1700000001.1);
    extra.add(vlp16Packet(20.0, 0.4, 5, false, 5.0), 2368, 1700000001.2);  // from 10.4 s back to 5 us
    damaged += extra.bytes.substr(24);
  }
  test::writeBytes(dir.path("damaged.pcap"), damaged);
  LogReader reader(dir.path("damaged.pcap"), {});
  Frame f;
  std::size_t frames = 0;
  while (reader.next(f)) ++frames;
  EXPECT_EQ(frames, 2u);
  EXPECT_EQ(reader.statistics().badPackets, 2u);
  EXPECT_EQ(reader.statistics().backwardsPackets, 1u);
  // Cut mid-packet: the frames before the cut are kept and the cut record counted.
  test::writeBytes(dir.path("cut.pcap"), good.bytes.substr(0, good.bytes.size() - 700));
  LogReader cut(dir.path("cut.pcap"), {});
  frames = 0;
  while (cut.next(f)) ++frames;
  EXPECT_EQ(frames, 2u);
  EXPECT_EQ(cut.statistics().truncatedRecords, 1u);
}

// Damage anywhere in a capture (record headers, link/IP/UDP headers, payloads): every read either gives
// frames or a clear InputError, never a crash (the sanitizer tree runs this too) and never more points than
// the packets hold.
TEST(VelodyneLog, RandomDamageNeverCrashes) {
  test::ScratchDir dir;
  const std::string good = vlp16Capture(true).bytes;
  std::uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return state >> 33;
  };
  std::size_t refused = 0, read = 0;
  for (int trial = 0; trial < 150; ++trial) {
    std::string bytes = good;
    const int flips = 1 + int(next() % 40);
    for (int k = 0; k < flips; ++k) bytes[std::size_t(next() % bytes.size())] = char(next() & 0xFF);
    if (trial % 10 == 0) bytes.resize(std::size_t(next() % bytes.size()));  // and cut short
    if (trial % 15 == 0) bytes[0] = char(bytes[0] ^ 0x5A);                  // no longer a capture
    test::writeBytes(dir.path("damaged.pcap"), bytes);
    try {
      DecodeOptions options;
      options.keepPartialFrames = true;
      LogReader reader(dir.path("damaged.pcap"), options);
      Frame frame;
      std::size_t points = 0;
      while (reader.next(frame)) points += frame.cloud.size();
      EXPECT_LE(points, reader.statistics().dataPackets * 12 * 32 * 2);
      ++read;
    } catch (const InputError&) {
      ++refused;
    }
  }
  std::printf("%zu damaged captures read, %zu refused\n", read, refused);
  EXPECT_EQ(refused, 10u);  // exactly the files whose magic was broken
  EXPECT_EQ(read, 140u);    // every other damage leaves a log that reads
}

}  // namespace
}  // namespace sieve::velodyne
