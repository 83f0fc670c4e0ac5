// Scene generation (issue 3): terrain kinds, object kinds and their layout along the drive.
#include "scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "../core/angles.h"
#include "../core/classes.h"

namespace sieve::sim {

namespace {

// SemanticKITTI ids used by the simulator.
enum SemanticId : std::uint16_t {
  kRoad = 40,
  kSidewalk = 48,
  kTerrain = 72,
  kCar = 10,
  kPole = 80,
  kTrunk = 71,
  kVegetation = 70,
  kBuilding = 50,
  kPerson = 30,
  kFence = 51,
  kOtherObject = 99,
  kMovingCar = 252,
  kMovingPerson = 254
};

class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(mixBits(seed ^ 0x5eed5eed5eedULL)) {}
  double uniform() { return uniform01(state_++); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }

 private:
  std::uint64_t state_;
};

// The drive in the plane: position and heading every 1 ms, from the trajectory kind.
struct PlanarPath {
  std::vector<Eigen::Vector2d> position;
  std::vector<double> yaw;
  double step = 0.001;  // s
  // Position, tangent and left normal at time t (clamped to the drive).
  Eigen::Vector2d at(double t) const {
    std::size_t i = std::min(position.size() - 1, std::size_t(std::max(0.0, t / step)));
    return position[i];
  }
  double heading(double t) const {
    std::size_t i = std::min(yaw.size() - 1, std::size_t(std::max(0.0, t / step)));
    return yaw[i];
  }
};

PlanarPath makePath(const SceneOptions& o) {
  PlanarPath path;
  const std::size_t n = std::size_t(std::ceil(o.duration / path.step)) + 2;
  Eigen::Vector2d p(0, 0);
  double yaw = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = double(i) * path.step;
    path.position.push_back(p);
    path.yaw.push_back(yaw);
    double yawRate = 0;
    if (o.trajectory == "turn")
      yawRate = o.speed / 25.0;  // a 25 m radius turn
    else if (o.trajectory == "s-curve")
      yawRate = 0.35 * std::sin(2 * kPi * t / 6.0);
    else if (o.trajectory != "straight")
      throw std::invalid_argument("trajectory must be straight, turn or s-curve");
    yaw += yawRate * path.step;
    p += o.speed * path.step * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  }
  return path;
}

// Path samples every 0.5 m of arc, for distances and for laying objects along the drive.
struct PathSample {
  Eigen::Vector2d position, tangent, left;
  double arc;
};

std::vector<PathSample> samplePath(const PlanarPath& path, double extraBefore, double extraAfter) {
  std::vector<PathSample> samples;
  // Extend the straight ends so the scene continues beyond what the drive covers.
  const Eigen::Vector2d start = path.position.front(), end = path.position.back();
  const Eigen::Vector2d startDir(std::cos(path.yaw.front()), std::sin(path.yaw.front()));
  const Eigen::Vector2d endDir(std::cos(path.yaw.back()), std::sin(path.yaw.back()));
  double arc = -extraBefore;
  for (double d = extraBefore; d > 0; d -= 0.5, arc += 0.5)
    samples.push_back({start - d * startDir, startDir, Eigen::Vector2d(-startDir.y(), startDir.x()), arc});
  arc = 0;
  Eigen::Vector2d last = start;
  for (std::size_t i = 0; i < path.position.size(); ++i) {
    const Eigen::Vector2d& p = path.position[i];
    if (i > 0 && (p - last).norm() < 0.5) continue;
    arc += (p - last).norm();
    last = p;
    Eigen::Vector2d dir(std::cos(path.yaw[i]), std::sin(path.yaw[i]));
    samples.push_back({p, dir, Eigen::Vector2d(-dir.y(), dir.x()), arc});
  }
  for (double d = 0.5; d <= extraAfter; d += 0.5)
    samples.push_back({end + d * endDir, endDir, Eigen::Vector2d(-endDir.y(), endDir.x()), arc + d});
  return samples;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// Terrain height before objects, by kind; `along`/`across` are the path coordinates of the point (arc length
// and signed offset to the left) when it is near the path.
double baseHeight(const std::string& kind, double x, double y, double along, double across, const double* p) {
  if (kind == "urban") {
    // Gentle 1 degree grade with a little undulation.
    return 0.017 * x + 0.05 * std::sin(0.05 * x + p[0]) * std::cos(0.04 * y + p[1]);
  }
  if (kind == "park") {
    double h = 0.6 * std::sin(2 * kPi * x / 60.0 + p[0]) * std::cos(2 * kPi * y / 70.0 + p[1]);
    // A hillside rising 4 m over 26 m beside the path: 13 degrees at its steepest, about 15 with the rolling.
    h += 4.0 * smoothstep((across - 14.0) / 26.0);
    // A ditch parallel to the path.
    h -= 0.5 * std::exp(-std::pow(across + 8.0, 2) / (2 * 0.7 * 0.7));
    // A ramp on the path itself: 1 m up over 8 m (7 degrees).
    h += 1.0 * smoothstep((along - 10.0) / 8.0);
    return h;
  }
  if (kind == "rural") {
    double h = 3.0 * std::sin(2 * kPi * x / 150.0 + p[0]) * std::cos(2 * kPi * y / 130.0 + p[1]);
    h += 0.4 * std::sin(2 * kPi * (x + y) / 37.0 + p[2]);
    // Ditches on both sides of the road.
    h -= 0.5 * std::exp(-std::pow(std::abs(across) - 4.5, 2) / (2 * 0.6 * 0.6));
    return h;
  }
  if (kind == "forest-hills") {
    double h = 10.0 * std::sin(2 * kPi * x / 210.0 + p[0]) * std::cos(2 * kPi * y / 190.0 + p[1]);
    h += 2.0 * std::sin(2 * kPi * x / 47.0 + p[2]) * std::sin(2 * kPi * y / 53.0 + p[3]);
    return h;
  }
  if (kind == "forest") {
    // A stand on a gentle slope (2 degrees) with a little undulation.
    return 0.035 * x + 0.4 * std::sin(2 * kPi * x / 40.0 + p[0]) * std::cos(2 * kPi * y / 35.0 + p[1]);
  }
  throw std::invalid_argument("scene kind must be urban, park, rural, forest-hills or forest");
}

Eigen::Matrix3d yawRotation(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// Rotation whose z axis is the terrain normal and whose x axis follows `yaw` as closely as it can.
Eigen::Matrix3d alignedToTerrain(const Eigen::Vector3d& normal, double yaw) {
  Eigen::Vector3d forward(std::cos(yaw), std::sin(yaw), 0);
  Eigen::Vector3d z = normal.normalized();
  Eigen::Vector3d x = (forward - forward.dot(z) * z).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

class SceneBuilder {
 public:
  SceneBuilder(Scene& scene, Random& random) : scene_(scene), random_(random) {}
  SceneBuilder(const SceneBuilder&) = delete;
  SceneBuilder& operator=(const SceneBuilder&) = delete;

  std::uint32_t newInstance() { return ++scene_.instanceCount; }

  Primitive& add(Shape shape, const Eigen::Vector3d& center, const Eigen::Matrix3d& rotation,
                 const Eigen::Vector3d& half, std::uint16_t semantic, std::uint32_t instance,
                 float reflectivity, float porosity = 0.0f) {
    Primitive p;
    p.shape = shape;
    p.center = center;
    p.rotation = rotation;
    p.halfSize = half;
    p.semanticId = semantic;
    p.instanceId = instance;
    p.asprsClass = asprsFromSemanticKitti(semantic);
    p.reflectivity = reflectivity;
    p.porosity = porosity;
    p.updateBounds();
    std::vector<Primitive>& into = mover_ ? mover_->parts : scene_.primitives;
    into.push_back(p);
    return into.back();
  }

  // Parts added between beginMover and endMover make one object moving at `velocity`.
  void beginMover() {
    mover_ = &moving_;
    moving_ = Mover{};
  }
  void endMover(const Eigen::Vector3d& velocity, std::uint16_t semantic) {
    Mover m = std::move(moving_);
    mover_ = nullptr;
    if (m.parts.empty()) return;
    Eigen::Vector3d lo = m.parts[0].boundsMin, hi = m.parts[0].boundsMax;
    for (Primitive& p : m.parts) {
      p.semanticId = semantic;
      p.asprsClass = asprsFromSemanticKitti(semantic);
      lo = lo.cwiseMin(p.boundsMin);
      hi = hi.cwiseMax(p.boundsMax);
    }
    m.velocity = velocity;
    m.center = 0.5 * (lo + hi);
    m.radius = 0.5 * (hi - lo).norm();
    scene_.movers.push_back(std::move(m));
  }

  double ground(const Eigen::Vector2d& p) const {
    return scene_.terrain.contains(p.x(), p.y()) ? scene_.terrain.height(p.x(), p.y()) : 0.0;
  }
  Eigen::Vector3d normal(const Eigen::Vector2d& p) const {
    return scene_.terrain.contains(p.x(), p.y()) ? scene_.terrain.normal(p.x(), p.y())
                                                 : Eigen::Vector3d::UnitZ();
  }

  void car(const Eigen::Vector2d& at, double yaw) {
    const std::uint32_t id = newInstance();
    const double length = random_.uniform(3.9, 4.9), width = random_.uniform(1.7, 1.95);
    const double wheelGap = random_.uniform(0.28, 0.38), bodyHeight = random_.uniform(0.75, 0.95);
    const float paint = float(random_.uniform(0.2, 0.8));
    // The car sits on its wheels and tilts with the terrain (a car on a slope stays a car).
    const Eigen::Matrix3d r = alignedToTerrain(normal(at), yaw);
    const Eigen::Vector3d base(at.x(), at.y(), ground(at));
    auto local = [&](double x, double y, double z) {
      return Eigen::Vector3d(base + r * Eigen::Vector3d(x, y, z));
    };
    add(Shape::Box, local(0, 0, wheelGap + bodyHeight / 2), r, {length / 2, width / 2, bodyHeight / 2}, kCar,
        id, paint);
    add(Shape::Box, local(-0.1 * length, 0, wheelGap + bodyHeight + 0.27), r,
        {0.27 * length, 0.45 * width, 0.27}, kCar, id, 0.1f);
    const double wheelRadius = 0.32;
    for (int sx : {-1, 1})
      for (int sy : {-1, 1}) {
        Eigen::Matrix3d wheelAxis;  // cylinder axis along the car's y
        wheelAxis.col(0) = r.col(0);
        wheelAxis.col(1) = -r.col(2);
        wheelAxis.col(2) = r.col(1);
        const double wheelWidth = 0.22;
        const double wheelBase =
            sy > 0 ? width / 2 - wheelWidth : -width / 2;  // the cylinder grows along +y from its base
        add(Shape::Cylinder, local(sx * 0.33 * length, wheelBase, wheelRadius), wheelAxis,
            {wheelRadius, wheelRadius, wheelWidth}, kCar, id, 0.05f);
      }
  }

  void pole(const Eigen::Vector2d& at) {
    const std::uint32_t id = newInstance();
    const double radius = random_.uniform(0.05, 0.15), height = random_.uniform(3.0, 8.0);
    add(Shape::Cylinder, Eigen::Vector3d(at.x(), at.y(), ground(at) - 0.3), Eigen::Matrix3d::Identity(),
        {radius, radius, height + 0.3}, kPole, id, 0.5f);
  }

  // Returns the canopy's horizontal radius.
  double tree(const Eigen::Vector2d& at, double scale = 1.0) {
    const std::uint32_t id = newInstance();
    const double canopyBottom = random_.uniform(2.0, 4.0) * scale,
                 canopyRadius = random_.uniform(1.8, 3.2) * scale;
    const double canopyHalfHeight = random_.uniform(1.2, 2.4) * scale,
                 trunkRadius = random_.uniform(0.1, 0.25) * std::sqrt(scale);
    const double z0 = ground(at);
    add(Shape::Cylinder, Eigen::Vector3d(at.x(), at.y(), z0 - 0.3), Eigen::Matrix3d::Identity(),
        {trunkRadius, trunkRadius, canopyBottom + canopyHalfHeight + 0.3}, kTrunk, id, 0.35f);
    add(Shape::Ellipsoid, Eigen::Vector3d(at.x(), at.y(), z0 + canopyBottom + canopyHalfHeight),
        yawRotation(random_.uniform(0, kPi)),
        {canopyRadius, canopyRadius * random_.uniform(0.8, 1.0), canopyHalfHeight}, kVegetation, id, 0.45f,
        0.55f);
    return canopyRadius;
  }

  // A conifer of a managed stand: a straight stem to the top and a narrow crown over its upper half, the
  // crowns of neighbours touching (the trees a terrestrial forest plot must tell apart).
  void conifer(const Eigen::Vector2d& at) {
    const std::uint32_t id = newInstance();
    const double height = random_.uniform(12.0, 20.0), stemRadius = random_.uniform(0.1, 0.22);
    const double crownBase = height * random_.uniform(0.4, 0.6), crownRadius = random_.uniform(1.8, 3.0);
    const double z0 = ground(at), crownHalfHeight = 0.5 * (height - crownBase);
    add(Shape::Cylinder, Eigen::Vector3d(at.x(), at.y(), z0 - 0.3), Eigen::Matrix3d::Identity(),
        {stemRadius, stemRadius, height + 0.3}, kTrunk, id, 0.35f);
    add(Shape::Ellipsoid, Eigen::Vector3d(at.x(), at.y(), z0 + crownBase + crownHalfHeight),
        yawRotation(random_.uniform(0, kPi)),
        {crownRadius, crownRadius * random_.uniform(0.8, 1.0), crownHalfHeight}, kVegetation, id, 0.45f,
        0.6f);
  }

  void bush(const Eigen::Vector2d& at) {
    const std::uint32_t id = newInstance();
    const double r = random_.uniform(0.4, 1.0), h = random_.uniform(0.3, 0.7);
    Primitive& p = add(Shape::Ellipsoid, Eigen::Vector3d(at.x(), at.y(), ground(at) + 0.6 * h),
                       yawRotation(random_.uniform(0, kPi)), {r, r * 0.8, h}, kVegetation, id, 0.4f, 0.3f);
    p.asprsClass = code(PointClass::LowVegetation);
  }

  void pedestrian(const Eigen::Vector2d& at) {
    const std::uint32_t id = newInstance();
    const double height = random_.uniform(1.55, 1.9), z0 = ground(at);
    add(Shape::Cylinder, Eigen::Vector3d(at.x(), at.y(), z0), Eigen::Matrix3d::Identity(),
        {0.2, 0.2, height - 0.25}, kPerson, id, 0.3f);
    add(Shape::Ellipsoid, Eigen::Vector3d(at.x(), at.y(), z0 + height - 0.12), Eigen::Matrix3d::Identity(),
        {0.11, 0.11, 0.13}, kPerson, id, 0.3f);
  }

  // A building: a facade with window gaps and a solid block behind it.
  void building(const Eigen::Vector2d& frontCentre, double yaw, double width, double height, double depth) {
    const std::uint32_t id = newInstance();
    const Eigen::Matrix3d r = yawRotation(yaw);  // x along the facade, y away from the street
    const double z0 = ground(frontCentre) - 0.5;
    const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
    auto at = [&](double u, double v, double w) {
      Eigen::Vector2d p = frontCentre + u * ax + v * ay;
      return Eigen::Vector3d(p.x(), p.y(), z0 + w);
    };
    const double thickness = 0.3, storey = 3.0, windowW = 1.2, windowH = 1.4, pier = 1.8;
    const int storeys = std::max(1, int(height / storey));
    const int bays = std::max(1, int(width / (windowW + pier)));
    const double bayWidth = width / bays;
    // Piers between windows (full height), and sills/lintels between them in each bay. A pier reaches the
    // window openings on both sides (1 cm overlap): the facade is one connected surface, as a real one is.
    const double pierHalfWidth = (bayWidth - windowW) / 2 + 0.01;
    for (int b = 0; b <= bays; ++b) {
      double u = -width / 2 + b * bayWidth;
      add(Shape::Box, at(u, thickness / 2, height / 2), r, {pierHalfWidth, thickness / 2, height / 2},
          kBuilding, id, 0.35f);
    }
    for (int b = 0; b < bays; ++b) {
      double u = -width / 2 + (b + 0.5) * bayWidth;
      for (int s = 0; s < storeys; ++s) {
        double bottom = s * storey, sill = bottom + 0.5 + 0.5, top = bottom + storey;
        double lintel = sill + windowH;
        add(Shape::Box, at(u, thickness / 2, (bottom + sill) / 2 + 0.25), r,
            {windowW / 2 + 0.01, thickness / 2, (sill - bottom) / 2 + 0.25}, kBuilding, id, 0.35f);
        add(Shape::Box, at(u, thickness / 2, (lintel + top) / 2), r,
            {windowW / 2 + 0.01, thickness / 2, (top - lintel) / 2}, kBuilding, id, 0.35f);
      }
    }
    // What a window shows (glass, curtains, the room behind): a surface set back by the wall's thickness,
    // touching the facade's back face and flush with the end piers' outer faces, so facade, sides and
    // building are one object as in a real scan.
    add(Shape::Box, at(0, thickness + depth / 2, height / 2), r,
        {width / 2 + pierHalfWidth, depth / 2, height / 2}, kBuilding, id, 0.3f);
  }

  void wall(const Eigen::Vector2d& centre, double yaw, double length, double height) {
    const std::uint32_t id = newInstance();
    add(Shape::Box, Eigen::Vector3d(centre.x(), centre.y(), ground(centre) + height / 2 - 0.3),
        yawRotation(yaw), {length / 2, 0.125, height / 2 + 0.3}, kBuilding, id, 0.4f);
  }

  // Two posts and a thin rope between them at `height` above the ground.
  void rope(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double height) {
    const std::uint32_t id = newInstance();
    const double za = ground(a) + height, zb = ground(b) + height;
    for (const auto& [p, z] : {std::pair{a, za}, std::pair{b, zb}})
      add(Shape::Cylinder, Eigen::Vector3d(p.x(), p.y(), z - height - 0.3), Eigen::Matrix3d::Identity(),
          {0.06, 0.06, height + 0.4}, kFence, id, 0.4f);
    Eigen::Vector3d pa(a.x(), a.y(), za), pb(b.x(), b.y(), zb);
    Eigen::Vector3d axis = (pb - pa).normalized();
    Eigen::Matrix3d r;
    r.col(2) = axis;
    r.col(0) = axis.cross(Eigen::Vector3d::UnitZ()).normalized();
    r.col(1) = r.col(2).cross(r.col(0));
    add(Shape::Cylinder, pa, r, {0.015, 0.015, (pb - pa).norm()}, kFence, id, 0.6f);
  }

  void bench(const Eigen::Vector2d& at, double yaw) {
    const std::uint32_t id = newInstance();
    add(Shape::Box, Eigen::Vector3d(at.x(), at.y(), ground(at) + 0.45), alignedToTerrain(normal(at), yaw),
        {0.9, 0.25, 0.05}, kOtherObject, id, 0.3f);
    add(Shape::Box, Eigen::Vector3d(at.x(), at.y(), ground(at) + 0.2), alignedToTerrain(normal(at), yaw),
        {0.8, 0.2, 0.2}, kOtherObject, id, 0.3f);
  }

  void fence(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const std::uint32_t id = newInstance();
    const double length = (b - a).norm();
    const Eigen::Vector2d dir = (b - a) / length;
    for (double s = 0; s <= length; s += 3.0) {
      Eigen::Vector2d p = a + s * dir;
      add(Shape::Box, Eigen::Vector3d(p.x(), p.y(), ground(p) + 0.5),
          yawRotation(std::atan2(dir.y(), dir.x())), {0.06, 0.06, 0.8}, kFence, id, 0.35f);
    }
    for (double h : {0.5, 1.1}) {
      for (double s = 0; s + 3.0 <= length + 1e-9; s += 3.0) {
        Eigen::Vector2d p = a + (s + 1.5) * dir;
        add(Shape::Box, Eigen::Vector3d(p.x(), p.y(), ground(p) + h),
            yawRotation(std::atan2(dir.y(), dir.x())), {1.5, 0.03, 0.05}, kFence, id, 0.35f);
      }
    }
  }

  void sidewalkSlab(const PathSample& s, double side, double inner, double width, double curb) {
    Eigen::Vector2d centre = s.position + side * (inner + width / 2) * s.left;
    const double yaw = std::atan2(s.tangent.y(), s.tangent.x());
    const Eigen::Matrix3d r = alignedToTerrain(normal(centre), yaw);
    add(Shape::Box, Eigen::Vector3d(centre.x(), centre.y(), ground(centre) + (curb - 0.2) / 2), r,
        {0.26, width / 2, (curb + 0.2) / 2}, kSidewalk, 0, 0.25f);
  }

 private:
  Scene& scene_;
  Random& random_;
  Mover moving_;
  Mover* mover_ = nullptr;  // the object being built moves
};

// Whether p keeps `clearance` from every sample of the drive.
bool clearOfPath(const std::vector<PathSample>& path, const Eigen::Vector2d& p, double clearance) {
  for (const auto& s : path)
    if ((s.position - p).squaredNorm() < clearance * clearance) return false;
  return true;
}

void layoutUrban(SceneBuilder& b, Random& rnd, const std::vector<PathSample>& path, double startArc,
                 double endArc) {
  const double curb = rnd.uniform(0.10, 0.15);
  for (const auto& s : path) {
    // Sidewalks are slabs every 0.5 m; a gap now and then is a driveway.
    if (std::fmod(s.arc + 1000.0, 40.0) < 4.0) continue;
    for (double side : {-1.0, 1.0}) b.sidewalkSlab(s, side, 4.0, 3.0, curb);
  }
  auto sampleAt = [&](double arc) {
    for (const auto& s : path)
      if (s.arc >= arc) return s;
    return path.back();
  };
  for (double side : {-1.0, 1.0}) {
    for (double arc = startArc + rnd.uniform(0, 8); arc < endArc; arc += rnd.uniform(7, 14)) {
      auto s = sampleAt(arc);
      if (rnd.uniform() < 0.65)
        b.car(s.position + side * 2.7 * s.left,
              std::atan2(s.tangent.y(), s.tangent.x()) + (side < 0 ? kPi : 0));
    }
    // Street trees, then poles in the gaps between their canopies (0.5 m clear): a pole inside a canopy
    // touches it, and touching objects are one object to any geometric segmentation, whatever the truth
    // instances say.
    std::vector<std::pair<Eigen::Vector2d, double>> canopies;
    for (double arc = startArc + rnd.uniform(3, 9); arc < endArc; arc += rnd.uniform(11, 16)) {
      auto s = sampleAt(arc);
      const Eigen::Vector2d at = s.position + side * 5.9 * s.left;
      canopies.emplace_back(at, b.tree(at, 0.9));
    }
    auto clearOfCanopies = [&](const Eigen::Vector2d& p) {
      for (const auto& [centre, radius] : canopies)
        if ((p - centre).norm() < radius + 0.5) return false;
      return true;
    };
    auto poleAt = [&](double arc) {
      const auto s = sampleAt(arc);
      return Eigen::Vector2d(s.position + side * 6.6 * s.left);
    };
    for (double arc = startArc + rnd.uniform(0, 6); arc < endArc; arc += rnd.uniform(13, 19)) {
      // Slide along the street to the next gap, at most 6 m.
      Eigen::Vector2d at = poleAt(arc);
      for (double shift = 0.5; !clearOfCanopies(at) && shift <= 6.0; shift += 0.5) at = poleAt(arc + shift);
      if (clearOfCanopies(at)) b.pole(at);
    }
    for (double arc = startArc + rnd.uniform(0, 10); arc < endArc; arc += rnd.uniform(9, 25)) {
      auto s = sampleAt(arc);
      b.pedestrian(s.position + side * 4.9 * s.left + rnd.uniform(-1, 1) * s.tangent);
    }
    for (double arc = startArc; arc < endArc;) {
      const double width = rnd.uniform(10, 22);
      auto s = sampleAt(arc + width / 2);
      const double yaw =
          std::atan2(s.tangent.y(), s.tangent.x()) + (side < 0 ? kPi : 0.0);  // local y away from the street
      b.building(s.position + side * rnd.uniform(9.0, 10.5) * s.left, yaw, width, rnd.uniform(6, 18),
                 rnd.uniform(8, 15));
      arc += width + rnd.uniform(3, 8);
    }
  }
  // A wire across the street, hung between poles above the traffic.
  auto s = sampleAt(startArc + (endArc - startArc) * rnd.uniform(0.35, 0.6));
  b.rope(s.position - 8.0 * s.left, s.position + 8.0 * s.left, rnd.uniform(4.5, 6.0));
}

void scatter(Random& rnd, const std::vector<PathSample>& path, const Eigen::Vector2d& lo,
             const Eigen::Vector2d& hi, int count, double clearance,
             const std::function<void(const Eigen::Vector2d&)>& place) {
  for (int k = 0, tries = 0; k < count && tries < count * 20; ++tries) {
    Eigen::Vector2d p(rnd.uniform(lo.x(), hi.x()), rnd.uniform(lo.y(), hi.y()));
    if (!clearOfPath(path, p, clearance)) continue;
    place(p);
    ++k;
  }
}

// A conifer stand: stems at least 2.5 m apart (the crowns of neighbours touch or overlap), a few bushes
// between them; areaScale: the area in hectares.
void layoutForest(SceneBuilder& b, Random& rnd, const std::vector<PathSample>& path,
                  const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double areaScale) {
  std::vector<Eigen::Vector2d> stems;
  scatter(rnd, path, lo, hi, int(700 * areaScale), 1.5, [&](const Eigen::Vector2d& p) {
    for (const auto& q : stems)
      if ((q - p).norm() < 2.5) return;
    stems.push_back(p);
    b.conifer(p);
  });
  scatter(rnd, path, lo, hi, int(60 * areaScale), 1.5, [&](const Eigen::Vector2d& p) { b.bush(p); });
}

// Cars driving in the lanes beside the drive's path (right-hand traffic: the right lane with the drive, the
// left against it) and people walking along the sidewalks or the path, each at a constant velocity that
// follows the ground's height along its way. Their own random stream, so a scene without them is unchanged.
void layoutMovers(SceneBuilder& b, const SceneOptions& options, const std::vector<PathSample>& path,
                  double startArc, double endArc) {
  Random rnd(options.seed ^ 0x4D0F1A5EULL);
  const bool road = options.kind == "urban" || options.kind == "rural";
  const double lane = options.kind == "urban" ? 2.0 : options.kind == "rural" ? 1.5 : 0.0;
  const double walkway = options.kind == "urban" ? 5.5 : 0.4;
  auto sampleAt = [&](double arc) -> const PathSample& {
    return *std::find_if(path.begin(), path.end(), [&](const PathSample& q) { return q.arc >= arc; });
  };
  auto launch = [&](const Eigen::Vector2d& at, const Eigen::Vector2d& direction, double speed) {
    const Eigen::Vector2d end = at + speed * options.duration * direction;
    const double rise = b.ground(end) - b.ground(at);
    return Eigen::Vector3d(speed * direction.x(), speed * direction.y(),
                           rise / std::max(options.duration, 1e-6));
  };
  for (int k = 0; k < options.movingCars; ++k) {
    const PathSample& s = sampleAt(rnd.uniform(startArc, endArc));
    const double side = road ? (rnd.uniform() < 0.5 ? -1.0 : 1.0) : 0.0;
    const Eigen::Vector2d direction = side > 0 ? Eigen::Vector2d(-s.tangent) : s.tangent;
    const Eigen::Vector2d at = s.position + side * lane * s.left;
    const double speed = rnd.uniform(4.0, 12.0);
    b.beginMover();
    b.car(at, std::atan2(direction.y(), direction.x()));
    b.endMover(launch(at, direction, speed), kMovingCar);
  }
  for (int k = 0; k < options.movingPeople; ++k) {
    const PathSample& s = sampleAt(rnd.uniform(startArc, endArc));
    const double side = rnd.uniform() < 0.5 ? -1.0 : 1.0;
    const Eigen::Vector2d direction = rnd.uniform() < 0.5 ? Eigen::Vector2d(-s.tangent) : s.tangent;
    const Eigen::Vector2d at = s.position + side * walkway * s.left;
    b.beginMover();
    b.pedestrian(at);
    b.endMover(launch(at, direction, rnd.uniform(1.0, 1.7)), kMovingPerson);
  }
}

}  // namespace

std::uint64_t mixBits(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

double uniform01(std::uint64_t key) {
  return double(mixBits(key) >> 11) * (1.0 / 9007199254740992.0);
}

double gaussian(std::uint64_t key) {
  const double u1 = std::max(uniform01(key), 1e-300), u2 = uniform01(key ^ 0xA5A5A5A5A5A5A5A5ULL);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
}

void Primitive::updateBounds() {
  Eigen::Vector3d extent;
  if (shape == Shape::Cylinder) {
    // Base disc and top disc along the axis.
    const Eigen::Vector3d axis = rotation.col(2) * halfSize.z();
    Eigen::Vector3d radial;
    for (int k = 0; k < 3; ++k)
      radial[k] = halfSize.x() * std::sqrt(std::max(0.0, 1 - rotation(k, 2) * rotation(k, 2)));
    boundsMin = center.cwiseMin(center + axis) - radial;
    boundsMax = center.cwiseMax(center + axis) + radial;
    return;
  }
  for (int k = 0; k < 3; ++k)
    extent[k] = std::abs(rotation(k, 0)) * halfSize.x() + std::abs(rotation(k, 1)) * halfSize.y() +
                std::abs(rotation(k, 2)) * halfSize.z();
  if (shape == Shape::Ellipsoid)
    for (int k = 0; k < 3; ++k)
      extent[k] =
          std::sqrt(std::pow(rotation(k, 0) * halfSize.x(), 2) + std::pow(rotation(k, 1) * halfSize.y(), 2) +
                    std::pow(rotation(k, 2) * halfSize.z(), 2));
  boundsMin = center - extent;
  boundsMax = center + extent;
}

bool HeightField::contains(double x, double y) const {
  const double u = (x - originX) / cell, v = (y - originY) / cell;
  return u >= 0 && v >= 0 && u <= nx - 1 && v <= ny - 1;
}

double HeightField::height(double x, double y) const {
  const double u = (x - originX) / cell, v = (y - originY) / cell;
  const int i = std::min(nx - 2, std::max(0, int(u))), j = std::min(ny - 2, std::max(0, int(v)));
  const double fu = u - i, fv = v - j;
  const float* row0 = &heights[std::size_t(j) * nx + i];
  const float* row1 = row0 + nx;
  return (1 - fv) * ((1 - fu) * row0[0] + fu * row0[1]) + fv * ((1 - fu) * row1[0] + fu * row1[1]);
}

Eigen::Vector3d HeightField::normal(double x, double y) const {
  const double h = 0.5 * cell;
  const double dx =
      (height(std::min(x + h, originX + (nx - 1) * cell), y) - height(std::max(x - h, originX), y)) / (2 * h);
  const double dy =
      (height(x, std::min(y + h, originY + (ny - 1) * cell)) - height(x, std::max(y - h, originY))) / (2 * h);
  return Eigen::Vector3d(-dx, -dy, 1).normalized();
}

std::uint16_t HeightField::classAt(double x, double y) const {
  const int i = std::clamp(int(std::lround((x - originX) / cell)), 0, nx - 1);
  const int j = std::clamp(int(std::lround((y - originY) / cell)), 0, ny - 1);
  return groundClass[std::size_t(j) * nx + i];
}

Eigen::Matrix4d Scene::sensorPose(double t) const {
  const double step = trajectory.size() > 1 ? trajectory[1].time - trajectory[0].time : 1.0;
  const double u = std::clamp(t / step, 0.0, double(trajectory.size() - 1));
  const std::size_t i = std::min(trajectory.size() - 2, std::size_t(u));
  const double f = u - double(i);
  const Eigen::Matrix4d& a = trajectory[i].sensorToWorld;
  const Eigen::Matrix4d& b = trajectory[i + 1].sensorToWorld;
  Eigen::Quaterniond qa(Eigen::Matrix3d(a.topLeftCorner<3, 3>())),
      qb(Eigen::Matrix3d(b.topLeftCorner<3, 3>()));
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = qa.slerp(f, qb).toRotationMatrix();
  m.topRightCorner<3, 1>() = (1 - f) * a.topRightCorner<3, 1>() + f * b.topRightCorner<3, 1>();
  return m;
}

namespace {

// The terrain grid over the drive's bounding box [lo, hi] (the margin included).
void sizeTerrainGrid(HeightField& t, double cell, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  t.cell = cell;
  t.originX = lo.x();
  t.originY = lo.y();
  t.nx = int(std::ceil((hi.x() - lo.x()) / t.cell)) + 1;
  t.ny = int(std::ceil((hi.y() - lo.y()) / t.cell)) + 1;
  if (double(t.nx) * t.ny > 5e7)
    throw std::invalid_argument("scene too large for the terrain grid; use a coarser terrain cell");
  t.heights.assign(std::size_t(t.nx) * t.ny, 0.0f);
  t.groundClass.assign(t.heights.size(), kTerrain);
}

// Path coordinates (arc, signed offset) of the grid nodes within 40 m of the drive; the others keep an offset
// of 1e4 (far).
void pathCoordinatesNearTheDrive(const HeightField& t, const std::vector<PathSample>& path,
                                 std::vector<float>& along, std::vector<float>& across) {
  const double band = 40.0;
  for (const auto& s : path) {
    const int i0 = std::max(0, int((s.position.x() - band - t.originX) / t.cell)),
              i1 = std::min(t.nx - 1, int((s.position.x() + band - t.originX) / t.cell) + 1);
    const int j0 = std::max(0, int((s.position.y() - band - t.originY) / t.cell)),
              j1 = std::min(t.ny - 1, int((s.position.y() + band - t.originY) / t.cell) + 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p(t.originX + i * t.cell, t.originY + j * t.cell);
        const Eigen::Vector2d d = p - s.position;
        const double offset = d.dot(s.left);
        const std::size_t k = std::size_t(j) * t.nx + i;
        if (d.squaredNorm() < double(across[k]) * double(across[k])) {
          across[k] = float(offset);
          along[k] = float(s.arc + d.dot(s.tangent));
        }
      }
  }
}

// Each node's height and ground class from its path coordinates; nodes beyond the band take theirs from a
// coarser search (every 5 m of the path), so the terrain stays continuous where the band ends.
void terrainHeights(HeightField& t, const SceneOptions& options, const std::vector<PathSample>& path,
                    const double phases[4], std::vector<float>& along, std::vector<float>& across) {
  std::vector<const PathSample*> coarse;
  for (std::size_t k = 0; k < path.size(); k += 10) coarse.push_back(&path[k]);
  for (int j = 0; j < t.ny; ++j)
    for (int i = 0; i < t.nx; ++i) {
      const std::size_t k = std::size_t(j) * t.nx + i;
      const double x = t.originX + i * t.cell, y = t.originY + j * t.cell;
      if (across[k] > 1e3f) {
        double bestDistance = 1e300;
        for (const PathSample* q : coarse) {
          const Eigen::Vector2d d = Eigen::Vector2d(x, y) - q->position;
          if (d.squaredNorm() < bestDistance) {
            bestDistance = d.squaredNorm();
            across[k] = float(d.dot(q->left));
            along[k] = float(q->arc + d.dot(q->tangent));
          }
        }
      }
      const double a = along[k], c = across[k];
      t.heights[k] = float(baseHeight(options.kind, x, y, a, c, phases));
      const double offset = std::abs(c);
      if (options.kind == "urban")
        t.groundClass[k] = offset < 4.0 ? kRoad : offset < 7.0 ? kSidewalk : kTerrain;
      else if (options.kind == "rural")
        t.groundClass[k] = offset < 3.0 ? kRoad : kTerrain;
      else if (options.kind == "park")
        t.groundClass[k] = offset < 1.5 ? kSidewalk : kTerrain;
    }
}

// The height range and the slope bound of the bilinear surface: within a cell |dz/dx| is at most the larger
// x-difference of its rows.
void terrainBounds(HeightField& t) {
  t.minZ = *std::min_element(t.heights.begin(), t.heights.end());
  t.maxZ = *std::max_element(t.heights.begin(), t.heights.end());
  double maxSlope = 0;
  for (int j = 0; j + 1 < t.ny; ++j)
    for (int i = 0; i + 1 < t.nx; ++i) {
      const std::size_t k = std::size_t(j) * t.nx + i;
      const double sx = std::max(std::abs(t.heights[k + 1] - t.heights[k]),
                                 std::abs(t.heights[k + t.nx + 1] - t.heights[k + t.nx])) /
                        t.cell;
      const double sy = std::max(std::abs(t.heights[k + t.nx] - t.heights[k]),
                                 std::abs(t.heights[k + t.nx + 1] - t.heights[k + 1])) /
                        t.cell;
      maxSlope = std::max(maxSlope, std::hypot(sx, sy));
    }
  t.maxSlope = maxSlope;
}

void layoutPark(SceneBuilder& b, Random& rnd, const std::vector<PathSample>& path,
                const Eigen::Vector2d& areaLo, const Eigen::Vector2d& areaHi, double areaScale,
                double startArc, double endArc, double driveEndArc) {
  scatter(rnd, path, areaLo, areaHi, int(18 * areaScale), 2.8, [&](const Eigen::Vector2d& p) { b.tree(p); });
  scatter(rnd, path, areaLo, areaHi, int(25 * areaScale), 1.8, [&](const Eigen::Vector2d& p) { b.bush(p); });
  scatter(rnd, path, areaLo, areaHi, int(3 * areaScale), 2.0,
          [&](const Eigen::Vector2d& p) { b.pedestrian(p); });
  scatter(rnd, path, areaLo, areaHi, int(2 * areaScale), 2.5,
          [&](const Eigen::Vector2d& p) { b.bench(p, rnd.uniform(0, kPi)); });
  // Trees right beside the path, their canopies over it; a rope across the path above the robot; a wall.
  for (double arc = startArc + 5; arc < endArc; arc += rnd.uniform(9, 15)) {
    const auto& s =
        *std::find_if(path.begin(), path.end(), [&](const PathSample& q) { return q.arc >= arc; });
    b.tree(s.position + (rnd.uniform() < 0.5 ? -1 : 1) * rnd.uniform(3.0, 4.0) * s.left);
  }
  // The rope hangs across the drive itself (6 m past its middle, so a one-frame scene sees it too), where
  // a planner's overhang test matters.
  const double ropeArc = 0.5 * driveEndArc + 6.0;
  const auto& r =
      *std::find_if(path.begin(), path.end(), [&](const PathSample& q) { return q.arc >= ropeArc; });
  b.rope(r.position - 3.0 * r.left, r.position + 3.0 * r.left, 2.4);
  const auto& w =
      *std::find_if(path.begin(), path.end(), [&](const PathSample& q) { return q.arc >= 0.3 * endArc; });
  b.wall(w.position - 6.0 * w.left, std::atan2(w.tangent.y(), w.tangent.x()), 12.0, 2.0);
}

void layoutRural(SceneBuilder& b, Random& rnd, const std::vector<PathSample>& path,
                 const Eigen::Vector2d& areaLo, const Eigen::Vector2d& areaHi, double areaScale,
                 double startArc, double endArc) {
  scatter(rnd, path, areaLo, areaHi, int(2 * areaScale), 6.0,
          [&](const Eigen::Vector2d& p) { b.tree(p, 1.3); });
  for (double side : {-1.0, 1.0}) {
    const auto& s0 = path.front();
    const auto& s1 = path.back();
    b.fence(s0.position + side * 8.0 * s0.left, s1.position + side * 8.0 * s1.left);
  }
  for (double arc = startArc + rnd.uniform(0, 20); arc < endArc; arc += rnd.uniform(25, 60)) {
    const auto& s =
        *std::find_if(path.begin(), path.end(), [&](const PathSample& q) { return q.arc >= arc; });
    b.car(s.position + 6.0 * s.left, std::atan2(s.tangent.y(), s.tangent.x()));
  }
}

void layoutForestHills(SceneBuilder& b, Random& rnd, const std::vector<PathSample>& path,
                       const Eigen::Vector2d& areaLo, const Eigen::Vector2d& areaHi, double areaScale) {
  scatter(rnd, path, areaLo, areaHi, int(160 * areaScale), 0.0,
          [&](const Eigen::Vector2d& p) { b.tree(p, rnd.uniform(2.0, 4.0)); });
  scatter(rnd, path, areaLo, areaHi, int(120 * areaScale), 0.0, [&](const Eigen::Vector2d& p) { b.bush(p); });
}

// Sensor poses: on the ground under the robot plus the mounting height, tilted with the terrain.
void sensorTrajectory(Scene& scene, SceneBuilder& b, const SceneOptions& options, const PlanarPath& planar) {
  const std::size_t n = planar.position.size();
  for (std::size_t i = 0; i < n; ++i) {
    ScenePose pose;
    pose.time = double(i) * planar.step;
    const Eigen::Vector2d p = planar.position[i];
    Eigen::Matrix3d r = alignedToTerrain(b.normal(p), planar.yaw[i]);
    if (options.kind == "forest-hills") r = yawRotation(planar.yaw[i]);
    pose.sensorToWorld.topLeftCorner<3, 3>() = r;
    pose.sensorToWorld.topRightCorner<3, 1>() =
        Eigen::Vector3d(p.x(), p.y(), b.ground(p)) + r.col(2) * options.mountingHeight;
    scene.trajectory.push_back(pose);
  }
}

}  // namespace

Scene generateScene(const SceneOptions& options) {
  Scene scene;
  scene.options = options;
  Random rnd(options.seed);
  const double phases[4] = {rnd.uniform(0, 2 * kPi), rnd.uniform(0, 2 * kPi), rnd.uniform(0, 2 * kPi),
                            rnd.uniform(0, 2 * kPi)};
  const PlanarPath planar = makePath(options);
  const double margin = options.extent;
  const double leadIn = 40.0, leadOut = 40.0;  // m of scene before and after the drive
  const auto path = samplePath(planar, leadIn, leadOut);
  const double startArc = -leadIn, endArc = path.back().arc, driveEndArc = endArc - leadOut;

  // Terrain grid over the drive's bounding box plus the margin.
  Eigen::Vector2d lo = path.front().position, hi = lo;
  for (const auto& s : path) {
    lo = lo.cwiseMin(s.position);
    hi = hi.cwiseMax(s.position);
  }
  lo.array() -= margin;
  hi.array() += margin;
  HeightField& t = scene.terrain;
  sizeTerrainGrid(t, options.terrainCell, lo, hi);
  std::vector<float> along(t.heights.size(), 0.0f), across(t.heights.size(), 1e4f);
  pathCoordinatesNearTheDrive(t, path, along, across);
  terrainHeights(t, options, path, phases, along, across);
  terrainBounds(t);

  SceneBuilder b(scene, rnd);
  const Eigen::Vector2d areaLo = lo.array() + 10.0, areaHi = hi.array() - 10.0;
  const double areaScale = (areaHi - areaLo).prod() / 1e4;  // hectares
  if (options.kind == "urban")
    layoutUrban(b, rnd, path, startArc, endArc);
  else if (options.kind == "park")
    layoutPark(b, rnd, path, areaLo, areaHi, areaScale, startArc, endArc, driveEndArc);
  else if (options.kind == "rural")
    layoutRural(b, rnd, path, areaLo, areaHi, areaScale, startArc, endArc);
  else if (options.kind == "forest")
    layoutForest(b, rnd, path, areaLo, areaHi, areaScale);
  else if (options.kind == "forest-hills")
    layoutForestHills(b, rnd, path, areaLo, areaHi, areaScale);

  if (options.movingCars > 0 || options.movingPeople > 0) layoutMovers(b, options, path, startArc, endArc);
  sensorTrajectory(scene, b, options, planar);
  return scene;
}

}  // namespace sieve::sim
