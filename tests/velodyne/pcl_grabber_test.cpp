// Differential test against PCL's own Velodyne grabbers (issue 6): the same simulated capture decoded by
// pcl::HDLGrabber / pcl::VLPGrabber and by Sieve gives the same returns. The grabbers replay a capture in
// real time, so the captures are short and the wait has a timeout. PCL's grabbers keep
// Velodyne's own axes (x right, y forward) and do not turn the azimuth per laser within a firing (the HDL-32E
// not at all, the VLP-16 only between its two sequences); the comparison allows that turn and nothing more.
#include <gtest/gtest.h>

#include <pcl/io/hdl_grabber.h>
#include <pcl/io/vlp_grabber.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "core/angles.h"
#include "core/config.h"
#include "sim/simulate.h"
#include "support/test_support.h"
#include "velodyne/velodyne.h"

namespace sieve::velodyne {
namespace {


struct Sweeps {
  std::mutex lock;
  std::condition_variable changed;
  std::vector<pcl::PointCloud<pcl::PointXYZI>> clouds;
};

template <class Grabber>
std::vector<pcl::PointCloud<pcl::PointXYZI>> grab(Grabber& grabber, std::size_t wanted) {
  Sweeps sweeps;
  std::function<void(const pcl::PointCloud<pcl::PointXYZI>::ConstPtr&)> callback =
      [&](const pcl::PointCloud<pcl::PointXYZI>::ConstPtr& cloud) {
        std::lock_guard<std::mutex> guard(sweeps.lock);
        sweeps.clouds.push_back(*cloud);
        sweeps.changed.notify_all();
      };
  boost::signals2::connection connection = grabber.registerCallback(callback);
  grabber.start();
  {
    std::unique_lock<std::mutex> guard(sweeps.lock);
    sweeps.changed.wait_for(guard, std::chrono::seconds(30), [&] { return sweeps.clouds.size() >= wanted; });
  }
  grabber.stop();
  connection.disconnect();
  std::lock_guard<std::mutex> guard(sweeps.lock);
  return sweeps.clouds;
}

// Share of PCL's returns that Sieve has too: same beam (nearest elevation), same range (within one distance
// unit), azimuth within the turn the grabber leaves out.
double matchedShare(const pcl::PointCloud<pcl::PointXYZI>& theirs, const PointCloud& ours, double maxTurnDeg,
                    std::size_t& compared) {
  std::map<std::pair<int, long>, std::vector<std::size_t>> index;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    const Point3f& p = ours.points[i];
    index[{ours.ring[i],
           std::lround(std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z) / 0.002)}]
        .push_back(i);
  }
  // Our rings by elevation, to name the beam of a PCL point.
  std::map<int, double> ringElevation;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    const Point3f& p = ours.points[i];
    ringElevation[ours.ring[i]] = std::atan2(p.z, std::hypot(p.x, p.y));
  }
  std::size_t matched = 0;
  compared = 0;
  for (const auto& q : theirs.points) {
    if (!std::isfinite(q.x)) continue;
    // REP-103 from Velodyne's axes: x forward = Velodyne y, y left = -Velodyne x.
    const double x = q.y, y = -q.x, z = q.z;
    const double r = std::sqrt(x * x + y * y + z * z);
    if (r < 0.3) continue;
    ++compared;
    const double elevation = std::atan2(z, std::hypot(x, y));
    int ring = -1;
    double best = 1e9;
    for (const auto& [k, e] : ringElevation)
      if (std::abs(e - elevation) < best) {
        best = std::abs(e - elevation);
        ring = k;
      }
    bool found = false;
    for (long d = -1; d <= 1 && !found; ++d) {
      auto it = index.find({ring, std::lround(r / 0.002) + d});
      if (it == index.end()) continue;
      for (std::size_t i : it->second) {
        const Point3f& p = ours.points[i];
        const double turn = std::abs(std::remainder(std::atan2(p.y, p.x) - std::atan2(y, x), 2 * kPi));
        if (turn <= maxTurnDeg * kPi / 180.0) {
          found = true;
          break;
        }
      }
    }
    matched += found;
  }
  return compared ? double(matched) / double(compared) : 0.0;
}

void compareWithGrabber(const std::string& sensorName) {
  test::ScratchDir dir;
  sim::SimulationOptions o;
  o.sensor = loadSensorPreset(sensorName);
  o.scene.kind = "urban";
  o.scene.seed = 13;
  o.frames = 3;
  o.format = "pcap";
  sim::runSimulation(o, dir.path("sim"));
  const std::string log = dir.path("sim/scans/log.pcap");
  LogReader reader(log, {});
  std::vector<Frame> frames;
  Frame f;
  while (reader.next(f)) frames.push_back(std::move(f));
  ASSERT_EQ(frames.size(), 3u);

  std::vector<pcl::PointCloud<pcl::PointXYZI>> sweeps;
  double maxTurnDeg;
  if (sensorName == "vlp16") {
    pcl::VLPGrabber grabber(log);
    sweeps = grab(grabber, 2);
    maxTurnDeg = 15 * 2.304 / 110.592 * 0.4 + 0.011;  // the last laser of a sequence, one 0.4 deg block
  } else {
    pcl::HDLGrabber grabber("", log);
    sweeps = grab(grabber, 2);
    maxTurnDeg = 31 * 1.152 / 46.08 * 0.1667 + 0.011;  // the last laser of a firing, one 0.167 deg block
  }
  // The grabbers fire a sweep when the azimuth wraps, so the last turn never comes out.
  ASSERT_GE(sweeps.size(), 2u) << "the grabber did not replay the capture within 30 s";
  for (std::size_t k = 0; k < 2; ++k) {
    std::size_t compared = 0;
    const double share = matchedShare(sweeps[k], frames[k].cloud, maxTurnDeg, compared);
    std::printf("%s frame %zu: PCL %zu returns, Sieve %zu; %.4f of PCL's found in Sieve's\n",
                sensorName.c_str(), k, compared, frames[k].cloud.size(), share);
    EXPECT_NEAR(double(compared), double(frames[k].cloud.size()), 0.002 * double(frames[k].cloud.size()));
    EXPECT_GE(share, 0.998);
  }
}

TEST(VelodynePclGrabbers, Hdl32eCaptureDecodesLikePclHdlGrabber) {
  compareWithGrabber("hdl32e");
}

TEST(VelodynePclGrabbers, Vlp16CaptureDecodesLikePclVlpGrabber) {
  compareWithGrabber("vlp16");
}

}  // namespace
}  // namespace sieve::velodyne
