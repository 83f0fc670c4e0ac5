// Reading pcap/pcapng captures with libpcap and decoding Velodyne data packets into frames, one revolution at
// a time. Link layers: Ethernet (with 802.1Q tags), Linux cooked (v1, v2), raw IPv4, BSD loopback; IPv4 UDP
// only (fragments are skipped and counted).
#include <pcap/pcap.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>

#include "../core/angles.h"
#include "../core/errors.h"
#include "../core/log.h"
#include "packet_layout.h"
#include "velodyne.h"

namespace sieve::velodyne {

namespace {

constexpr int kTableSize = 36000;          // 0.01 deg steps, the packets' azimuth unit
constexpr double kMaxGroupGapDeg = 5.0;    // larger jumps inside one packet mean a damaged packet
constexpr double kMaxSensorRange = 327.0;  // m: the largest a 16-bit distance can say (VLS-128, 4 mm)

struct Udp {
  const std::uint8_t* payload = nullptr;
  std::size_t size = 0;
  int destinationPort = -1;
};

// The UDP payload of a captured frame, or size 0 when the record is not IPv4 UDP (or is a fragment).
Udp extractUdp(int linkType, const std::uint8_t* data, std::size_t length) {
  Udp udp;
  std::size_t ip = 0;
  auto be16 = [&](std::size_t at) { return int((data[at] << 8) | data[at + 1]); };
  switch (linkType) {
    case DLT_EN10MB: {
      if (length < 14) return udp;
      std::size_t at = 12;
      int type = be16(at);
      while ((type == 0x8100 || type == 0x88A8) && at + 6 <= length) {  // 802.1Q / 802.1ad tags
        at += 4;
        type = be16(at);
      }
      if (type != 0x0800) return udp;
      ip = at + 2;
      break;
    }
    case DLT_LINUX_SLL:
      if (length < 16 || be16(14) != 0x0800) return udp;
      ip = 16;
      break;
#ifdef DLT_LINUX_SLL2
    case DLT_LINUX_SLL2:
      if (length < 20 || be16(0) != 0x0800) return udp;
      ip = 20;
      break;
#endif
    case DLT_RAW:
#ifdef DLT_IPV4
    case DLT_IPV4:
#endif
      ip = 0;
      break;
    case DLT_NULL:
      if (length < 4) return udp;
      ip = 4;
      break;
    default:
      return udp;
  }
  if (length < ip + 20 || (data[ip] >> 4) != 4) return udp;
  const std::size_t headerBytes = std::size_t(data[ip] & 0x0F) * 4;
  if (headerBytes < 20 || length < ip + headerBytes + 8 || data[ip + 9] != 17) return udp;
  const int fragment = be16(ip + 6);
  if ((fragment & 0x2000) || (fragment & 0x1FFF)) return udp;  // more fragments, or not the first
  const std::size_t at = ip + headerBytes;
  const std::size_t udpLength = std::size_t(be16(at + 4));
  if (udpLength < 8) return udp;
  udp.destinationPort = be16(at + 2);
  udp.payload = data + at + 8;
  udp.size = std::min(udpLength - 8, length - at - 8);
  return udp;
}

}  // namespace

struct PcapCloser {
  void operator()(pcap_t* p) const { pcap_close(p); }
};

struct LogReader::State {
  std::string path;
  DecodeOptions options;
  std::unique_ptr<pcap_t, PcapCloser>
      pcap;  // closed however the reader ends, a throwing constructor included
  int linkType = 0;
  LogStatistics stats;
  Calibration calibration;
  bool calibrated = false;
  bool ended = false;

  // Tables: cos/sin per 0.01 deg; per laser sin/cos of the elevation.
  std::vector<float> cosTable, sinTable;
  struct Laser {
    float cosElevation, sinElevation, distanceCorrection, verticalOffset, horizontalOffset;
    double rotationDeg;
    std::uint16_t ring;
  };
  std::vector<Laser> lasers;

  // Clocks: device time (us past the hour, unwrapped over hours) anchored to the capture clock.
  bool haveTime = false;
  double hours = 0, lastDevice = 0, captureAnchor = 0, deviceAnchor = 0;
  double lastGapDeg = 0, lastGroupAzimuth = -1, groupPeriodUs = 0;

  // Frame assembly.
  PointCloud current;
  std::vector<double>* currentAzimuth = nullptr;
  bool started = false, startedAtCut = false;
  double currentStart = 0, currentStartDevice = 0;
  double previousCutDistance = -1;
  std::size_t nextIndex = 0;
  std::deque<Frame> ready;

  void setUpCalibration(Model model) {
    calibration = options.calibrationFile.empty() ? defaultCalibration(model)
                                                  : loadCalibration(options.calibrationFile, model);
    calibrated = true;
    stats.model = model;
    cosTable.resize(kTableSize + 1);
    sinTable.resize(kTableSize + 1);
    for (int k = 0; k <= kTableSize; ++k) {
      cosTable[std::size_t(k)] = float(std::cos(k * 0.01 * kDegToRad));
      sinTable[std::size_t(k)] = float(std::sin(k * 0.01 * kDegToRad));
    }
    lasers.clear();
    for (const auto& l : calibration.lasers)
      lasers.push_back({float(std::cos(l.elevationDeg * kDegToRad)),
                        float(std::sin(l.elevationDeg * kDegToRad)), float(l.distanceCorrection),
                        float(l.verticalOffset), float(l.horizontalOffset), l.azimuthOffsetDeg, l.ring});
    groupPeriodUs = layout::groupPeriodUs(model);
    if (model == Model::Hdl64e) groupPeriodUs = 48.0;  // until measured from the packet period
  }

  void startFrame(double absoluteTime, double deviceTime, bool atCut) {
    current = PointCloud();
    current.extras.push_back({"azimuth", ScalarType::Float32, {}});
    currentAzimuth = &current.extras.back().values;
    started = true;
    startedAtCut = atCut;
    currentStart = absoluteTime;
    currentStartDevice = deviceTime;
  }

  void finishFrame(bool endsAtCut) {
    if (!started) return;
    started = false;
    ++stats.frames;
    const bool complete = startedAtCut && endsAtCut;
    if (!complete && !options.keepPartialFrames) return;
    const std::size_t index = nextIndex++;
    if (index < options.firstFrame || index > options.lastFrame) return;
    Frame f;
    f.index = index;
    f.startTime = currentStart;
    f.complete = complete;
    f.cloud = std::move(current);
    currentAzimuth = nullptr;
    ready.push_back(std::move(f));
  }

  // Where an azimuth lies after the cut angle, in [0, 360).
  double cutDistance(double azimuthDeg) const {
    double d = std::fmod(azimuthDeg - options.cutAngleDeg, 360.0);
    return d < 0 ? d + 360.0 : d;
  }

  // theta: the beam's azimuth (Velodyne's, clockwise, deg) after the laser's rotational correction.
  void addPoint(const Laser& laser, std::uint16_t raw, std::uint8_t reflectivity, double theta, double time,
                std::uint8_t returnNumber) {
    const float distance = float(raw * calibration.distanceResolution) + laser.distanceCorrection;
    if (distance < options.minRange || distance > options.maxRange) return;
    // cos and sin by table + first order.
    theta -= 360.0 * std::floor(theta / 360.0);
    const double scaled = theta * 100.0;
    int index = int(scaled);
    if (index >= kTableSize) index = kTableSize - 1;
    const float fraction = float((scaled - index) * 0.01 * kDegToRad);
    const float c0 = cosTable[std::size_t(index)], s0 = sinTable[std::size_t(index)];
    const float cosTheta = c0 - fraction * s0, sinTheta = s0 + fraction * c0;
    const float xy = distance * laser.cosElevation - laser.verticalOffset * laser.sinElevation;
    const float xVelodyne = xy * sinTheta - laser.horizontalOffset * cosTheta;
    const float yVelodyne = xy * cosTheta + laser.horizontalOffset * sinTheta;
    const float z = distance * laser.sinElevation + laser.verticalOffset * laser.cosElevation;
    // REP-103: x forward (Velodyne's y), y left (minus Velodyne's x).
    current.points.push_back({yVelodyne, -xVelodyne, z});
    current.intensity.push_back(float(reflectivity));
    current.ring.push_back(laser.ring);
    current.time.push_back(time);
    current.returnNumber.push_back(returnNumber);
    double phi = -theta * kDegToRad;
    if (phi <= -kPi) phi += 2 * kPi;
    currentAzimuth->push_back(phi);
    ++stats.points;
  }

  std::string refusal;  // why the last refused packet was refused
  bool refuse(std::string why) {
    refusal = std::move(why);
    return false;
  }

  // The azimuth each group turns by to the next one (deg). A sensor set to a restricted field of view jumps
  // from its end to its start inside a packet: one jump between regular steps is that edge, and the group
  // before it turns as its neighbour does (the interpolation is split there, not the packet refused); more
  // than one jump is damage. False for damage.
  static bool groupGaps(const int* azimuth, const int* groupStart, int groups, double* gaps) {
    int jumps = 0, jumpAt = -1;
    for (int g = 0; g + 1 < groups; ++g) {
      const int d = (azimuth[groupStart[g + 1]] - azimuth[groupStart[g]] + kTableSize) % kTableSize;
      gaps[g] = d * 0.01;
      if (gaps[g] > kMaxGroupGapDeg) {
        ++jumps;
        jumpAt = g;
      }
    }
    if (jumps == 0) return true;
    if (jumps > 1 || groups < 3) return false;
    gaps[jumpAt] = jumpAt > 0 ? gaps[jumpAt - 1] : gaps[jumpAt + 1];
    return gaps[jumpAt] <= kMaxGroupGapDeg;
  }

  // Nebula's per-block azimuth and the turn it interpolates over (both in 0.01 deg), as its VLP-16, VLP-32C
  // and VLS-128 decoders take them: the difference comes from the next block (the next pair in dual mode),
  // so it is 0 where blocks share an azimuth (the VLS-128's banks of one firing); a packet's last block gets
  // 0 in single-return mode and the previous difference otherwise; in dual mode the second block of a pair
  // takes the next pair's azimuth, uninterpolated (docs/velodyne.md).
  static void nebulaBlockAzimuths(const std::uint8_t* packet, Model model, bool dual, double* azimuth,
                                  double* difference) {
    const int blocks = layout::kBlocks, used = model == Model::Vls128 && dual ? 8 : blocks;
    const int lastBlock = model == Model::Vlp16 ? blocks - int(dual) - 1 : blocks - 4 * int(dual) - 1;
    int next = 0;
    double lastDifference = 0;
    for (int i = 0; i < used; ++i) {
      const int here = i == 0 ? layout::read16(packet + 2) : next;
      double d;
      if (i < blocks - (1 + int(dual))) {
        next = layout::read16(packet + (i + 1 + int(dual)) * layout::kBlockBytes + 2);
        d = double((kTableSize + next - here) % kTableSize);
        lastDifference = d;
      } else {
        d = i == lastBlock ? 0 : lastDifference;
      }
      azimuth[i] = here;
      difference[i] = d;
    }
  }

  // The part of the block's difference a channel of bank `bank` turns by before it fires, in Nebula's terms:
  // VLP-16 by its two firings of 16, VLP-32C by the channel (not the pair), VLS-128 by its firing group of 8
  // with the recharge after every eighth.
  static double nebulaChannelFraction(Model model, int bank, int channel) {
    switch (model) {
      case Model::Vlp16:
        return ((channel % 16) * 2.304 + (channel / 16) * 55.296) / 110.592;
      case Model::Vlp32c:
        return channel * 2.304 / 55.296;
      case Model::Vls128: {
        const int group = (channel + 32 * bank) / 8;
        return (group + group / 8) * 2.665 / 53.3;
      }
      default:
        return 0;
    }
  }

  static bool nebulaDecodes(Model model) {
    return model == Model::Vlp16 || model == Model::Vlp32c || model == Model::Vls128;
  }

  // Decodes one 1206-byte data packet; false when it is refused (counted by the caller).
  bool decode(const std::uint8_t* packet, double captureTime) {
    const Model model = stats.model;
    const std::uint8_t modeByte = packet[layout::kReturnModeOffset];
    if (model != Model::Hdl64e) {
      if (modeByte != layout::kStrongest && modeByte != layout::kLast && modeByte != layout::kDual &&
          modeByte != layout::kDualConfidence)
        return refuse("unknown return mode byte");
      const Model product = modelFromFactoryByte(packet[layout::kProductOffset]);
      if (product != Model::Unknown && product != model)  // another sensor on the port, or a wrong --sensor
        return refuse(std::string("packets of a ") + modelName(product) + ", decoding as " +
                      modelName(model));
    }
    const bool dual =
        model != Model::Hdl64e && (modeByte == layout::kDual || modeByte == layout::kDualConfidence);
    const int usedBlocks = model == Model::Vls128 && dual ? 8 : layout::kBlocks;
    bool sawSecondReturn = false;
    // Blocks: header -> bank, azimuth; groups of consecutive blocks with one azimuth are one firing.
    int bank[layout::kBlocks], azimuth[layout::kBlocks];
    const int banks = layout::banksOf(model);
    for (int b = 0; b < usedBlocks; ++b) {
      const std::uint8_t* block = packet + b * layout::kBlockBytes;
      const std::uint16_t header = layout::read16(block);
      bank[b] = -1;
      for (int k = 0; k < banks; ++k)
        if (header == layout::kBankHeader[k]) bank[b] = k;
      azimuth[b] = layout::read16(block + 2);
      if (bank[b] < 0) return refuse("a block header that is not a laser bank");
      if (azimuth[b] >= kTableSize) return refuse("an azimuth beyond 359.99 deg");
    }
    int groupStart[layout::kBlocks + 1], groups = 0;
    for (int b = 0; b < usedBlocks; ++b)
      if (b == 0 || azimuth[b] != azimuth[b - 1]) groupStart[groups++] = b;
    groupStart[groups] = usedBlocks;
    double gaps[layout::kBlocks];
    if (!groupGaps(azimuth, groupStart, groups, gaps)) return refuse("azimuths jumping within a packet");
    // Time: us past the hour, unwrapped; backwards steps are refused.
    const std::uint32_t stamp = layout::read32(packet + layout::kTimestampOffset);
    if (stamp >= 3600u * 1000000u) return refuse("a timestamp beyond one hour");
    double device = hours * 3600.0 + stamp * 1e-6;
    if (haveTime && device < lastDevice - 1800.0) {
      hours += 1;
      device += 3600.0;
    }
    if (haveTime && device < lastDevice) {
      ++stats.backwardsPackets;
      return true;  // counted separately, not a bad packet
    }
    if (!haveTime) {
      haveTime = true;
      captureAnchor = captureTime;
      deviceAnchor = device;
    } else if (model == Model::Hdl64e && device - lastDevice > 0 && device - lastDevice < 0.002) {
      groupPeriodUs = (device - lastDevice) * 1e6 / groups;  // measured: the 64E publishes no firing period
    }
    lastDevice = device;
    // The last group has no next one in the packet: it turns as the group before it did, or (a packet of one
    // group) as far as from the previous packet's last group, or as the last gap seen.
    if (groups > 1) {
      gaps[groups - 1] = gaps[groups - 2];
    } else {
      const int d =
          lastGroupAzimuth >= 0 ? (azimuth[0] - int(lastGroupAzimuth) + kTableSize) % kTableSize : 0;
      gaps[0] = d > 0 && d * 0.01 <= kMaxGroupGapDeg ? d * 0.01 : lastGapDeg;
    }
    lastGapDeg = gaps[groups - 1];
    lastGroupAzimuth = azimuth[groupStart[groups - 1]];
    const double packetDevice = device - layout::timestampLeadUs(model) * 1e-6;
    const bool nebula = options.azimuthModel == DecodeOptions::AzimuthModel::Nebula && nebulaDecodes(model);
    double nebulaAzimuth[layout::kBlocks], nebulaDifference[layout::kBlocks];
    if (nebula) nebulaBlockAzimuths(packet, model, dual, nebulaAzimuth, nebulaDifference);

    for (int g = 0; g < groups; ++g) {
      const double groupAzimuth = azimuth[groupStart[g]] * 0.01;
      const double groupDevice = packetDevice + g * groupPeriodUs * 1e-6;
      // A frame ends where the firing azimuth passes the cut angle.
      const double cut = cutDistance(groupAzimuth);
      const bool crossed = previousCutDistance >= 0 && cut < previousCutDistance;
      previousCutDistance = cut;
      if (crossed) finishFrame(true);
      // A log that begins within a degree after the cut angle begins a whole turn.
      if (!started)
        startFrame(captureAnchor + (groupDevice - deviceAnchor), groupDevice, crossed || cut < 1.0);
      const double relative = groupDevice - currentStartDevice;
      // The blocks of the group: the first block of a bank holds the last (or only) return, a second block
      // of the same bank the strongest (dual mode).
      const std::uint8_t* first[4] = {nullptr, nullptr, nullptr, nullptr};
      const std::uint8_t* second[4] = {nullptr, nullptr, nullptr, nullptr};
      int firstBlock[4] = {0, 0, 0, 0}, secondBlock[4] = {0, 0, 0, 0};
      for (int b = groupStart[g]; b < groupStart[g + 1]; ++b) {
        const std::uint8_t* data = packet + b * layout::kBlockBytes + 4;
        if (!first[bank[b]]) {
          first[bank[b]] = data;
          firstBlock[bank[b]] = b;
        } else if (!second[bank[b]]) {
          // Dual mode: the other return. The HDL-64E has no return-mode byte, so there a repeated bank that
          // holds returns is taken as dual; all-zero repeats are padding (a writer's last packet).
          bool any = false;
          for (int c = 0; c < layout::kChannelsPerBlock && !any; ++c) any = layout::read16(data + 3 * c) != 0;
          if (dual || (model == Model::Hdl64e && any)) {
            second[bank[b]] = data;
            secondBlock[bank[b]] = b;
            sawSecondReturn = true;
          }
        }
      }
      const double period = groupPeriodUs > 0 ? groupPeriodUs : 1.0;
      for (int k = 0; k < banks; ++k) {
        if (!first[k]) continue;
        for (int channel = 0; channel < layout::kChannelsPerBlock; ++channel) {
          const int laserId = layout::laserOf(model, k, channel);
          if (laserId >= int(lasers.size())) continue;
          const Laser& laser = lasers[std::size_t(laserId)];
          const double offsetUs = layout::channelOffsetUs(model, k, channel);
          const double time = relative + offsetUs * 1e-6;
          // The corrected azimuth of the channel's return in a block: the manual's interpolation over the
          // firing group, or Nebula's over its block difference, rounded to 0.01 deg as it does.
          const auto thetaIn = [&](int block) {
            if (!nebula) return groupAzimuth + gaps[g] * offsetUs / period - laser.rotationDeg;
            const double hundredths = nebulaAzimuth[block] +
                                      nebulaDifference[block] * nebulaChannelFraction(model, k, channel) -
                                      laser.rotationDeg * 100.0;
            return double(int(std::round(hundredths < 0 ? hundredths + kTableSize : hundredths)) %
                          kTableSize) *
                   0.01;
          };
          const std::uint8_t* a = first[k] + channel * 3;
          const std::uint16_t rawA = layout::read16(a);
          if (second[k]) {
            // Dual: the second block holds the strongest return, the first the last; one point when they
            // are the same return (at the first block's azimuth, where Nebula keeps it).
            const std::uint8_t* s = second[k] + channel * 3;
            const std::uint16_t rawS = layout::read16(s);
            if (rawS && rawS == rawA) {
              addPoint(laser, rawS, s[2], thetaIn(firstBlock[k]), time, 1);
            } else {
              if (rawS) addPoint(laser, rawS, s[2], thetaIn(secondBlock[k]), time, 1);
              if (rawA) addPoint(laser, rawA, a[2], thetaIn(firstBlock[k]), time, 2);
            }
          } else if (rawA) {
            addPoint(laser, rawA, a[2], thetaIn(firstBlock[k]), time, 1);
          }
        }
      }
    }
    stats.returnMode = dual || sawSecondReturn     ? ReturnMode::Dual
                       : modeByte == layout::kLast ? ReturnMode::Last
                                                   : ReturnMode::Strongest;
    return true;
  }

  // Reads records until a frame is ready or the capture ends.
  void pump() {
    while (ready.empty() && !ended) {
      pcap_pkthdr* header = nullptr;
      const u_char* data = nullptr;
      const int status = pcap_next_ex(pcap.get(), &header, &data);
      if (status == PCAP_ERROR_BREAK) {
        ended = true;
        break;
      }
      if (status == PCAP_ERROR) {
        ++stats.truncatedRecords;
        logWarning(path + ": capture ends with a damaged or cut record (" + pcap_geterr(pcap.get()) + ")");
        ended = true;
        break;
      }
      if (status != 1) continue;
      ++stats.packets;
      if (header->caplen < header->len) {
        ++stats.truncatedRecords;
        continue;
      }
      const Udp udp = extractUdp(linkType, data, header->caplen);
      const double captureTime = double(header->ts.tv_sec) + double(header->ts.tv_usec) * 1e-9;
      if (udp.size == layout::kPacketBytes && udp.destinationPort == options.dataPort) {
        if (!calibrated) {
          Model model = options.model;
          if (model == Model::Unknown) model = modelFromFactoryByte(udp.payload[layout::kProductOffset]);
          if (model == Model::Unknown) {
            char byte[8];
            std::snprintf(byte, sizeof byte, "0x%02X", udp.payload[layout::kProductOffset]);
            throw InputError(path,
                             std::string("data packets carry product id ") + byte +
                                 ", not an HDL-32E (0x21), VLP-16 (0x22), VLP-32C (0x28) or VLS-128 (0xA1); "
                                 "an HDL-64E log needs --sensor hdl64e --calibration db.xml");
          }
          setUpCalibration(model);
        }
        if (decode(udp.payload, captureTime)) {
          ++stats.dataPackets;
          if (stats.dataPackets == 1) stats.firstTime = captureTime;
          stats.lastTime = captureTime;
        } else {
          ++stats.badPackets;
        }
      } else if (udp.size > 0 &&
                 (udp.destinationPort == options.positionPort ||
                  (udp.size == layout::kPositionPacketBytes && udp.destinationPort != options.dataPort))) {
        ++stats.positionPackets;
      } else {
        ++stats.otherPackets;
      }
    }
    // The last frame is whole when its last firing came within a degree of the cut angle.
    if (ended && started) finishFrame(previousCutDistance > 359.0);
  }
};

LogReader::LogReader(const std::string& path, DecodeOptions options) : state_(std::make_unique<State>()) {
  state_->path = path;
  state_->options = std::move(options);
  if (state_->options.minRange < 0 || state_->options.maxRange <= state_->options.minRange)
    throw UsageError("decode-min-range must be >= 0 and below decode-max-range");
  if (state_->options.maxRange > kMaxSensorRange) state_->options.maxRange = kMaxSensorRange;
  if (state_->options.dataPort <= 0 || state_->options.dataPort > 65535)
    throw UsageError("data-port must be between 1 and 65535");
  char error[PCAP_ERRBUF_SIZE] = {0};
  state_->pcap.reset(
      pcap_open_offline_with_tstamp_precision(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, error));
  if (!state_->pcap) {
    std::string reason = error;
    if (reason.find("No such file") != std::string::npos) reason = "no such file";
    throw InputError(path, "not a readable pcap/pcapng capture (" + reason + ")");
  }
  state_->linkType = pcap_datalink(state_->pcap.get());
  if (state_->options.model != Model::Unknown && !state_->options.calibrationFile.empty())
    state_->calibration = loadCalibration(state_->options.calibrationFile, state_->options.model);
  else if (state_->options.model == Model::Hdl64e)
    state_->calibration = defaultCalibration(Model::Hdl64e);  // throws: the 64E needs a calibration file
}

LogReader::~LogReader() = default;

bool LogReader::next(Frame& frame) {
  State& s = *state_;
  if (s.nextIndex > s.options.lastFrame && s.ready.empty()) return false;
  s.pump();
  if (s.ready.empty()) {
    if (s.stats.dataPackets == 0 && s.stats.badPackets > 0)
      throw InputError(s.path, "all " + std::to_string(s.stats.badPackets) +
                                   " Velodyne data packets refused (" + s.refusal + ")");
    if (s.stats.dataPackets == 0 && s.stats.frames == 0)
      throw InputError(s.path, "no Velodyne data packets (1206-byte UDP payloads to port " +
                                   std::to_string(s.options.dataPort) + ") among " +
                                   std::to_string(s.stats.packets) + " records");
    return false;
  }
  frame = std::move(s.ready.front());
  s.ready.pop_front();
  return true;
}

const LogStatistics& LogReader::statistics() const {
  return state_->stats;
}

const Calibration& LogReader::calibration() const {
  return state_->calibration;
}

}  // namespace sieve::velodyne
