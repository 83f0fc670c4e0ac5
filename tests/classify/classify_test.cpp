// Classification stage: template ICP, the overlap test, the three methods on synthetic shapes, leave-one-out,
// and the PNG writer of the report's pictures.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <random>

#include "core/angles.h"
#include "classify/classifier.h"
#include "classify/object_cloud.h"
#include "classify/template_icp.h"
#include "report/png.h"

namespace sieve {
namespace {

// Surface samples of simple street objects, the side a sensor at -y sees (as one scan does), with noise.
struct ShapeMaker {
  std::mt19937 rng;
  explicit ShapeMaker(unsigned seed) : rng(seed) {}
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  double noise() { return std::normal_distribution<double>(0, 0.01)(rng); }
  void add(PointCloud& c, double x, double y, double z) {
    c.points.push_back({float(x + noise()), float(y + noise()), float(z + noise())});
  }
  // A car: its near side and its back (an L seen from a corner), the roof; length l, width w, height h.
  PointCloud car(double l, double w, double h) {
    PointCloud c;
    for (int i = 0; i < 900; ++i) add(c, uniform(-l / 2, l / 2), -w / 2, uniform(0.3, h * 0.75));
    for (int i = 0; i < 300; ++i) add(c, -l / 2, uniform(-w / 2, w / 2), uniform(0.3, h * 0.75));
    for (int i = 0; i < 400; ++i) add(c, uniform(-l / 3, l / 4), uniform(-w / 2, w / 2), h);
    return c;
  }
  PointCloud pole(double h, double r) {
    PointCloud c;
    for (int i = 0; i < 600; ++i) {
      const double a = uniform(-kPi, 0);
      add(c, r * std::cos(a), r * std::sin(a), uniform(0, h));
    }
    return c;
  }
  PointCloud wall(double l, double h) {
    PointCloud c;
    for (int i = 0; i < 2000; ++i) add(c, uniform(-l / 2, l / 2), 0, uniform(0, h));
    return c;
  }
  // A tree: a trunk and a round crown's near half.
  PointCloud tree(double trunk, double crown) {
    PointCloud c;
    for (int i = 0; i < 150; ++i) {
      const double a = uniform(-kPi, 0);
      add(c, 0.15 * std::cos(a), 0.15 * std::sin(a), uniform(0, trunk));
    }
    for (int i = 0; i < 1500; ++i) {
      const double a = uniform(-kPi, 0), e = uniform(-1.2, 1.2), r = crown * uniform(0.8, 1.0);
      add(c, r * std::cos(e) * std::cos(a), r * std::cos(e) * std::sin(a), trunk + crown + r * std::sin(e));
    }
    return c;
  }
};

// Turns a cloud about z by yaw and moves it, as the same object elsewhere in a map.
PointCloud placed(const PointCloud& c, double yaw, double x, double y) {
  PointCloud out = c;
  const double cs = std::cos(yaw), sn = std::sin(yaw);
  for (auto& p : out.points) {
    const double px = p.x, py = p.y;
    p.x = float(cs * px - sn * py + x);
    p.y = float(sn * px + cs * py + y);
  }
  return out;
}

double wrapAngle(double a) {
  return std::atan2(std::sin(a), std::cos(a));
}

TEST(TemplateIcp, RecoversTheYawBetweenTwoViewsOfACar) {
  ShapeMaker shapes(3);
  const ObjectCloudParams params;
  const PointCloud car = shapes.car(4.2, 1.8, 1.5);
  const ObjectCloud tmpl = prepareObject(car, 0.0, params);
  TemplateIcpParams robust;
  robust.robustScale = 0.2;
  for (const double yaw : {0.4, -1.3, 2.6}) {
    const ObjectCloud test = prepareObject(placed(shapes.car(4.2, 1.8, 1.5), yaw, 35.0, -12.0), 0.0, params);
    const TemplateMatch r = matchTemplate(test, tmpl, robust);
    EXPECT_LT(std::abs(wrapAngle(r.yaw + yaw)), 0.05) << "robust, " << yaw;
    const TemplateMatch m = matchTemplate(test, tmpl, TemplateIcpParams{});
    EXPECT_TRUE(m.accepted) << yaw;
    EXPECT_LT(std::abs(wrapAngle(m.yaw + yaw)), 0.05) << "test -> template undoes the turn of " << yaw;
    EXPECT_LT(m.errorMean, 0.08) << yaw;  // two samplings of one car, thinned to 0.1 m
    EXPECT_GT(m.overlap, 0.8) << yaw;
  }
}

TEST(TemplateIcp, ObjectsThatDoNotOverlapAreNotAccepted) {
  ShapeMaker shapes(4);
  const ObjectCloudParams params;
  const ObjectCloud wall = prepareObject(shapes.wall(12, 3), 0.0, params);
  const ObjectCloud pole = prepareObject(shapes.pole(6, 0.1), 0.0, params);
  // A pole's points cover a sliver of a 12 m wall: far less than the overlap asked of the larger cloud.
  const TemplateMatch m = matchTemplate(pole, wall, TemplateIcpParams{});
  EXPECT_FALSE(m.accepted);
  EXPECT_LT(m.overlap, 0.2);
  // Moved 5 m apart across the wall, nothing overlaps; along it, 7 of its 12 m do.
  EXPECT_EQ(overlapFraction(wall, wall, 0.0, Eigen::Vector2d(0, 5), 0.5), 0.0);
  EXPECT_NEAR(overlapFraction(wall, wall, 0.0, Eigen::Vector2d(5, 0), 0.5), 7.0 / 12.0, 0.06);
  EXPECT_GT(overlapFraction(wall, wall, 0.0, Eigen::Vector2d(0, 0), 0.5), 0.9);
}

TEST(TemplateIcp, TheSameInputGivesTheSameMatch) {
  ShapeMaker shapes(5);
  const ObjectCloudParams params;
  const ObjectCloud a = prepareObject(shapes.tree(2, 2), 0.0, params);
  const ObjectCloud b = prepareObject(placed(shapes.tree(2.2, 1.8), 1.0, 3, 3), 0.0, params);
  const TemplateMatch m1 = matchTemplate(a, b, TemplateIcpParams{}),
                      m2 = matchTemplate(a, b, TemplateIcpParams{});
  EXPECT_EQ(m1.yaw, m2.yaw);
  EXPECT_EQ(m1.errorSum, m2.errorSum);
  EXPECT_EQ(m1.overlap, m2.overlap);
}

// Four classes of differently sized shapes, each turned and placed anywhere.
std::vector<ClassObject> syntheticSet(unsigned seed, int perClass, const ClassifyParams& params,
                                      bool withSpin) {
  ShapeMaker shapes(seed);
  std::vector<ClassObject> set;
  for (int i = 0; i < perClass; ++i) {
    const double yaw = shapes.uniform(-kPi, kPi), x = shapes.uniform(-50, 50), y = shapes.uniform(-50, 50);
    const std::string n = std::to_string(seed) + "_" + std::to_string(i);
    set.push_back(makeClassObject(
        "car" + n, "car",
        placed(shapes.car(shapes.uniform(3.8, 4.8), shapes.uniform(1.7, 1.9), shapes.uniform(1.4, 1.7)), yaw,
               x, y),
        0.0, params, withSpin));
    set.push_back(makeClassObject(
        "pole" + n, "pole", placed(shapes.pole(shapes.uniform(5, 8), shapes.uniform(0.08, 0.15)), yaw, x, y),
        0.0, params, withSpin));
    set.push_back(makeClassObject(
        "wall" + n, "wall", placed(shapes.wall(shapes.uniform(8, 15), shapes.uniform(2.5, 4)), yaw, x, y),
        0.0, params, withSpin));
    set.push_back(
        makeClassObject("tree" + n, "tree",
                        placed(shapes.tree(shapes.uniform(1.5, 2.5), shapes.uniform(1.5, 2.5)), yaw, x, y),
                        0.0, params, withSpin));
  }
  return set;
}

double accuracy(const std::vector<ClassObject>& tests, const std::vector<Prediction>& predictions) {
  std::size_t correct = 0;
  for (std::size_t i = 0; i < tests.size(); ++i) correct += predictions[i].predicted == tests[i].label;
  return double(correct) / double(tests.size());
}

TEST(Classifier, EveryMethodTellsSyntheticStreetObjectsApart) {
  ClassifyParams params;
  const auto references = syntheticSet(11, 4, params, true);
  const auto tests = syntheticSet(12, 4, params, true);
  for (const ClassifyMethod method :
       {ClassifyMethod::TemplateIcp, ClassifyMethod::SpinImages, ClassifyMethod::Pca}) {
    const auto predictions = classifyObjects(tests, references, method, params);
    ASSERT_EQ(predictions.size(), tests.size());
    EXPECT_GE(accuracy(tests, predictions), 0.9) << classifyMethodName(method);
  }
}

TEST(Classifier, ThreadsDoNotChangeThePredictions) {
  ClassifyParams params;
  const auto references = syntheticSet(21, 3, params, false);
  const auto tests = syntheticSet(22, 3, params, false);
  params.threads = 1;
  const auto one = classifyObjects(tests, references, ClassifyMethod::TemplateIcp, params);
  params.threads = 3;
  const auto three = classifyObjects(tests, references, ClassifyMethod::TemplateIcp, params);
  for (std::size_t i = 0; i < tests.size(); ++i) {
    EXPECT_EQ(one[i].predicted, three[i].predicted);
    EXPECT_EQ(one[i].reference, three[i].reference);
    EXPECT_EQ(one[i].score, three[i].score);
  }
}

TEST(Classifier, LeaveOneOutScoresEachObjectAgainstTheOthers) {
  ClassifyParams params;
  const auto set = syntheticSet(31, 5, params, false);
  const Evaluation e = leaveOneOut(set, ClassifyMethod::TemplateIcp, params);
  ASSERT_EQ(e.predictions.size(), set.size());
  for (std::size_t i = 0; i < set.size(); ++i) EXPECT_NE(e.predictions[i].reference, int(i)) << "not itself";
  EXPECT_GE(e.accuracy, 0.9);
  std::size_t total = 0;
  for (const auto& row : e.confusion)
    for (const std::size_t n : row) total += n;
  EXPECT_EQ(total, set.size());
  // The same object against an identical copy of itself elsewhere: found at once.
  const std::vector<ClassObject> twins{set[0], set[0]};
  EXPECT_EQ(leaveOneOut(twins, ClassifyMethod::TemplateIcp, params).predictions[0].reference, 1);
}

TEST(Classifier, NoAcceptableTemplateMeansUnknown) {
  ClassifyParams params;
  ShapeMaker shapes(41);
  const std::vector<ClassObject> walls{makeClassObject("w", "wall", shapes.wall(12, 3), 0.0, params, false)};
  const std::vector<ClassObject> tests{makeClassObject("p", "pole", shapes.pole(6, 0.1), 0.0, params, false)};
  EXPECT_EQ(classifyObjects(tests, walls, ClassifyMethod::TemplateIcp, params)[0].predicted, "unknown");
}

// The PNG's chunks carry correct CRCs and its IDAT inflates to the filter-0 rows of the image.
TEST(Png, EncodesRowsThatInflateBackToThePixels) {
  RgbImage image(5, 3, 10, 20, 30);
  image.set(4, 2, 255, 0, 128);
  const std::string png = encodePng(image);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::size_t at = 8;
  std::string idat;
  int chunks = 0;
  while (at + 12 <= png.size()) {
    auto u32 = [&](std::size_t k) {
      return std::uint32_t(std::uint8_t(png[k])) << 24 | std::uint32_t(std::uint8_t(png[k + 1])) << 16 |
             std::uint32_t(std::uint8_t(png[k + 2])) << 8 | std::uint32_t(std::uint8_t(png[k + 3]));
    };
    const std::uint32_t length = u32(at);
    const std::string type = png.substr(at + 4, 4);
    const auto* body = reinterpret_cast<const Bytef*>(png.data() + at + 4);
    EXPECT_EQ(crc32(0, body, uInt(length + 4)), u32(at + 8 + length)) << type;
    if (type == "IDAT") idat += png.substr(at + 8, length);
    at += 12 + length;
    ++chunks;
  }
  EXPECT_EQ(at, png.size());
  EXPECT_EQ(chunks, 3);  // IHDR, IDAT, IEND
  std::vector<Bytef> raw(3 * (1 + 5 * 3));
  uLongf rawSize = uLongf(raw.size());
  ASSERT_EQ(uncompress(raw.data(), &rawSize, reinterpret_cast<const Bytef*>(idat.data()), uLong(idat.size())),
            Z_OK);
  ASSERT_EQ(rawSize, raw.size());
  EXPECT_EQ(raw[0], 0);  // filter type of row 0
  EXPECT_EQ(raw[1], 10);
  EXPECT_EQ(raw[2], 20);
  EXPECT_EQ(raw[3], 30);
  const std::size_t last = 2 * 16 + 1 + 4 * 3;
  EXPECT_EQ(raw[last], 255);
  EXPECT_EQ(raw[last + 1], 0);
  EXPECT_EQ(raw[last + 2], 128);
  EXPECT_EQ(pngDataUri(image).rfind("data:image/png;base64,", 0), 0u);
}

}  // namespace
}  // namespace sieve
