// Bad input never crashes and never yields garbage: each case is an InputError that names the file.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <random>

#include "core/errors.h"
#include "io/cloud_io.h"
#include "io/lzf.h"
#include "support/test_support.h"

namespace sieve::io {
namespace {

// Expects readCloud to throw InputError whose message starts with the path.
void expectInputError(const std::string& path, const std::string& fragment = "") {
  try {
    readCloud(path);
    FAIL() << "no error for " << path;
  } catch (const InputError& e) {
    std::string message = e.what();
    EXPECT_EQ(message.rfind(path, 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
    if (!fragment.empty()) {
      EXPECT_NE(message.find(fragment), std::string::npos) << message;
    }
  }
}

std::string validFile(const test::ScratchDir& dir, const std::string& ext, std::size_t n = 50) {
  PointCloud cloud = test::makeTestCloud(n, 11, false);
  writeCloud(cloud, dir.path("valid" + ext));
  return test::readBytes(dir.path("valid" + ext));
}

class EveryFormat : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryFormat, MissingFileAndFolder) {
  test::ScratchDir dir;
  expectInputError(dir.path("missing" + GetParam()), "no such file");
  std::filesystem::create_directory(dir.path("folder" + GetParam()));
  expectInputError(dir.path("folder" + GetParam()), "folder");
}

TEST_P(EveryFormat, TruncatedData) {
  test::ScratchDir dir;
  const std::string ext = GetParam();
  std::string bytes = validFile(dir, ext, 200);
  // Cut in the middle of the point data (and, for the header formats, also inside the header).
  for (std::size_t cut : {bytes.size() - 7, bytes.size() / 2, std::size_t(30)}) {
    if (ext == ".bin" && cut % 16 == 0) continue;  // a whole number of points is a valid, shorter .bin
    test::writeBytes(dir.path("cut" + ext), bytes.substr(0, cut));
    if (ext == ".xyz") {
      // Text cut anywhere is still text. A cut through a row's columns is an error naming the line; a cut
      // inside the last number cannot be told from a shorter number, but every row before it is intact.
      try {
        PointCloud shortCloud = readCloud(dir.path("cut" + ext));
        PointCloud whole = readCloud(dir.path("valid" + ext));
        ASSERT_LE(shortCloud.size(), whole.size());
        for (std::size_t i = 0; i + 1 < shortCloud.size(); ++i)
          ASSERT_EQ(shortCloud.points[i].x, whole.points[i].x);
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("line "), std::string::npos) << e.what();
      }
      continue;
    }
    expectInputError(dir.path("cut" + ext));
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, EveryFormat, ::testing::Values(".bin", ".ply", ".pcd", ".las", ".xyz"),
                         [](const auto& param) { return param.param.substr(1); });

TEST(BadInput, EmptyFiles) {
  test::ScratchDir dir;
  for (const char* ext : {".ply", ".pcd", ".las"}) {
    test::writeBytes(dir.path(std::string("e") + ext), "");
    expectInputError(dir.path(std::string("e") + ext));
  }
  // An empty .bin is a valid cloud of zero points; so is an empty text file.
  test::writeBytes(dir.path("e.bin"), "");
  EXPECT_EQ(readCloud(dir.path("e.bin")).size(), 0u);
  test::writeBytes(dir.path("e.xyz"), "");
  EXPECT_EQ(readCloud(dir.path("e.xyz")).size(), 0u);
}

TEST(BadInput, WrongMagic) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("a.ply"), "plx\nformat ascii 1.0\nend_header\n");
  expectInputError(dir.path("a.ply"), "not a PLY");
  test::writeBytes(dir.path("a.las"), "LASX" + std::string(400, '\0'));
  expectInputError(dir.path("a.las"), "not a LAS");
  test::writeBytes(dir.path("a.pcd"), "hello world\n");
  expectInputError(dir.path("a.pcd"), "not a PCD");
  test::writeBytes(dir.path("a.xyz"), "this is\nnot a point file\n");
  expectInputError(dir.path("a.xyz"));
  test::writeBytes(dir.path("a.bin"), "abc");
  expectInputError(dir.path("a.bin"), "whole number");
}

TEST(BadInput, HeaderCountsThatLie) {
  test::ScratchDir dir;
  // PLY claiming a billion vertices must fail before allocating for them.
  test::writeBytes(
      dir.path("lie.ply"),
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n" +
          std::string(24, '\0'));
  expectInputError(dir.path("lie.ply"), "too short");
  test::writeBytes(
      dir.path("lie.pcd"),
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 900000000\nHEIGHT 1\n"
      "POINTS 900000000\nDATA binary\n" +
          std::string(24, '\0'));
  expectInputError(dir.path("lie.pcd"), "only 24 bytes");
  test::writeBytes(dir.path("disagree.pcd"),
                   "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT "
                   "1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");
  expectInputError(dir.path("disagree.pcd"), "disagree");
  // PCD compressed data claiming a huge uncompressed size.
  std::string compressed =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100000000\nHEIGHT 1\n"
      "POINTS 100000000\nDATA binary_compressed\n";
  std::uint32_t sizes[2] = {4, 1200000000u};
  compressed.append(reinterpret_cast<const char*>(sizes), 8);
  compressed += "abcd";
  test::writeBytes(dir.path("bomb.pcd"), compressed);
  expectInputError(dir.path("bomb.pcd"));
  // LAS whose point count exceeds the file.
  std::string las = validFile(dir, ".las", 10);
  std::uint64_t huge = 1ull << 40;
  std::memcpy(&las[247], &huge, 8);
  test::writeBytes(dir.path("lie.las"), las);
  expectInputError(dir.path("lie.las"), "holds only");
}

// The fuzzing findings of issue 23 (the files in ../shared/data/fuzz_findings, rebuilt here so the test
// stands alone), each failing fast instead of looping or allocating from the header alone.
TEST(FuzzFindings, PlyElementWithoutPropertiesFailsFast) {
  test::ScratchDir dir;
  // As the fuzzer left it (no version, no newline before end_header) and in a valid header; 2e10 and ~2^64
  // empty records. Before the fix the first looped for 16 s, the last for ever.
  for (const std::string& header :
       {std::string("ply\nformat binary_little_endian\nelement e 20000000000end_header\n"),
        std::string("ply\nformat binary_little_endian 1.0\nelement e 20000000000\nend_header\n"),
        std::string("ply\nformat binary_little_endian 1.0\nelement e 18446744073709551615\nend_header\n")}) {
    test::writeBytes(dir.path("empty.ply"), header);
    const auto start = std::chrono::steady_clock::now();
    expectInputError(dir.path("empty.ply"));
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0) << header;
  }
  // The same element before a real vertex element is skipped and the vertices read.
  test::writeBytes(dir.path("then.ply"),
                   "ply\nformat binary_little_endian 1.0\nelement e 18446744073709551615\nelement vertex 1\n"
                   "property float x\nproperty float y\nproperty float z\nend_header\n" +
                       std::string(12, '\0'));
  EXPECT_EQ(readCloud(dir.path("then.ply")).size(), 1u);
  // A list claiming 4 G items of 8 bytes in a file of a few dozen.
  std::string list =
      "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uint32 float64 v\nelement vertex "
      "1\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n";
  const std::uint32_t huge = ~0u;
  list.append(reinterpret_cast<const char*>(&huge), 4);
  test::writeBytes(dir.path("list.ply"), list + std::string(12, '\0'));
  expectInputError(dir.path("list.ply"), "longer than the file");
}

TEST(FuzzFindings, PcdFieldCountsAreBoundedByTheHeaderAlone) {
  test::ScratchDir dir;
  // 4,000 fields of COUNT 4096 and no points: 16 M attribute slots before the fix (3 GB, 30 s).
  std::string fields = "FIELDS x y z", sizes = "SIZE 4 4 4", types = "TYPE F F F", counts = "COUNT 1 1 1";
  for (int k = 0; k < 4000; ++k) {
    fields += " f" + std::to_string(k);
    sizes += " 4";
    types += " F";
    counts += " 4096";
  }
  test::writeBytes(dir.path("wide.pcd"), "VERSION 0.7\n" + fields + "\n" + sizes + "\n" + types + "\n" +
                                             counts + "\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA binary\n");
  expectInputError(dir.path("wide.pcd"), "values per point");
}

TEST(BadInput, UnknownTypes) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("t.ply"),
                   "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                   "property float z\nproperty quaternion q\nend_header\n1 2 3 4\n");
  expectInputError(dir.path("t.ply"), "unknown property type");
  test::writeBytes(dir.path("t.pcd"),
                   "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                   "POINTS 1\nDATA ascii\n1 2 3\n");
  expectInputError(dir.path("t.pcd"), "unknown PCD field type");
  test::writeBytes(dir.path("enc.pcd"),
                   "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                   "POINTS 1\nDATA zip\n");
  expectInputError(dir.path("enc.pcd"), "unknown PCD DATA encoding");
  std::string las = validFile(dir, ".las", 5);
  las[104] = char(4);  // waveform point format
  test::writeBytes(dir.path("wave.las"), las);
  expectInputError(dir.path("wave.las"), "not supported");
}

TEST(BadInput, LazIsAClearError) {
  test::ScratchDir dir;
  std::string las = validFile(dir, ".las", 5);
  las[104] = char(0x80 | 6);  // how LASzip marks compressed point data
  test::writeBytes(dir.path("c.laz"), las);
  expectInputError(dir.path("c.laz"), "compressed LAZ is not supported");
}

TEST(BadInput, NonFiniteCoordinatesAreKeptAsInvalidPoints) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("nan.xyz"), "1 2 3\nnan 0 1\ninf -inf 2\n4 5 6\n");
  PointCloud c = readCloud(dir.path("nan.xyz"));
  ASSERT_EQ(c.size(), 4u);
  PointCounts counts = countPoints(c);
  EXPECT_EQ(counts.nonFinite, 2u);
  EXPECT_EQ(counts.valid, 2u);
  EXPECT_EQ(c.points[3].x, 4.0f);  // order preserved
  test::writeBytes(dir.path("nan.pcd"),
                   "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                   "POINTS 2\nDATA ascii\nnan nan nan\n1 2 3\n");
  EXPECT_EQ(countPoints(readCloud(dir.path("nan.pcd"))).nonFinite, 1u);
}

TEST(BadInput, XyzRowWithWrongColumnCountNamesTheLine) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("rows.xyz"), "1 2 3 4\n5 6 7 8\n9 10 11\n");
  expectInputError(dir.path("rows.xyz"), "line 3");
}

TEST(BadInput, FailedWriteLeavesNoFile) {
  test::ScratchDir dir;
  PointCloud cloud = test::makeTestCloud(10, 1, false);
  // A legacy LAS point format cannot hold coordinates beyond int32 at 1 mm: the write fails midway.
  cloud.points[5].x = 3.0e7f;
  EXPECT_THROW(writeLas(cloud, dir.path("out.las"), 6), UsageError);
  EXPECT_TRUE(dir.entries().empty()) << "left: " << (dir.entries().empty() ? "" : dir.entries()[0]);
}

TEST(Lzf, RoundTripAndCorruption) {
  std::string data;
  for (int i = 0; i < 20000; ++i) data += char((i * 7) % 13 + (i % 1000 < 500 ? 'a' : 'A'));
  std::string packed = lzfCompress(reinterpret_cast<const unsigned char*>(data.data()), data.size());
  EXPECT_LT(packed.size(), data.size() / 3);
  std::string out(data.size(), '\0');
  ASSERT_TRUE(lzfDecompress(reinterpret_cast<const unsigned char*>(packed.data()), packed.size(),
                            reinterpret_cast<unsigned char*>(out.data()), out.size()));
  EXPECT_EQ(out, data);
  // A back reference before the start of the output is rejected, not followed.
  const unsigned char bad[] = {0x20, 0xFF};
  EXPECT_FALSE(lzfDecompress(bad, 2, reinterpret_cast<unsigned char*>(out.data()), 3));
  // Wrong output size is rejected.
  EXPECT_FALSE(lzfDecompress(reinterpret_cast<const unsigned char*>(packed.data()), packed.size(),
                             reinterpret_cast<unsigned char*>(out.data()), out.size() - 1));
}

}  // namespace
}  // namespace sieve::io

namespace sieve::io {
namespace {

// A cheap mutation fuzz: corrupted copies of valid files either read or fail with InputError, never crash or
// hang (the sanitizer build runs this too). The hardening issue adds coverage-guided fuzzing.
TEST(BadInput, CorruptedFilesNeverCrash) {
  test::ScratchDir dir;
  std::mt19937 rng(99);
  for (const char* ext : {".ply", ".pcd", ".las", ".xyz", ".bin"}) {
    for (const char* variant : {"a", "b"}) {
      PointCloud cloud = test::makeTestCloud(40, 5);
      WriteOptions options;
      if (std::string(variant) == "b") {
        options.pcdEncoding = "binary_compressed";
        options.plyEncoding = "ascii";
        options.lasPointFormat = 3;
      }
      const std::string valid = dir.path(std::string("valid") + variant + ext);
      writeCloud(cloud, valid, options);
      const std::string bytes = test::readBytes(valid);
      std::size_t accepted = 0, rejected = 0;
      for (int trial = 0; trial < 150; ++trial) {
        std::string mutated = bytes;
        const int edits = 1 + int(rng() % 8);
        for (int e = 0; e < edits; ++e) {
          const std::size_t at = rng() % mutated.size();
          switch (rng() % 4) {
            case 0:
              mutated[at] = char(rng());
              break;
            case 1:
              mutated[at] = char(0xFF);
              break;
            case 2:
              mutated.resize(at);
              break;
            default:
              mutated.insert(at, 1, char(rng()));
              break;
          }
          if (mutated.empty()) mutated = "x";
        }
        const std::string path = dir.path(std::string("m") + ext);
        test::writeBytes(path, mutated);
        try {
          PointCloud c = readCloud(path);
          c.checkConsistent();
          // A header that lies must not conjure points the bytes cannot hold (at least 1 byte per point even
          // in text, since every text row needs a separator).
          ASSERT_LE(c.size(), mutated.size()) << ext << variant << " trial " << trial;
          ++accepted;
        } catch (const InputError& e) {
          const std::string message = e.what();
          ASSERT_EQ(message.rfind(path, 0), 0u) << message;             // names the file
          ASSERT_EQ(message.find('\n'), std::string::npos) << message;  // one line
          ++rejected;
        }
      }
      // The damage is noticed, not swallowed: truncations and broken headers are refused.
      EXPECT_GT(rejected, 20u) << ext << variant << " accepted " << accepted;
    }
  }
}

TEST(Las, HeaderBoundsAndCountsByReturn) {
  test::ScratchDir dir;
  PointCloud cloud;
  cloud.points = {{1.0f, 2.0f, 3.0f}, {-4.0f, 5.5f, 0.25f}, {2.0f, -1.0f, 9.0f}};
  cloud.returnNumber = {1, 2, 1};
  cloud.classification = {2, 64, 5};
  writeCloud(cloud, dir.path("h.las"));
  const std::string bytes = test::readBytes(dir.path("h.las"));
  auto f64 = [&](std::size_t at) {
    double v;
    std::memcpy(&v, bytes.data() + at, 8);
    return v;
  };
  auto u64 = [&](std::size_t at) {
    std::uint64_t v;
    std::memcpy(&v, bytes.data() + at, 8);
    return v;
  };
  EXPECT_EQ(bytes[24], 1);
  EXPECT_EQ(bytes[25], 4);           // LAS 1.4
  EXPECT_EQ(bytes[104], 6);          // point format 6 for labelled output
  EXPECT_DOUBLE_EQ(f64(179), 2.0);   // max x
  EXPECT_DOUBLE_EQ(f64(187), -4.0);  // min x
  EXPECT_DOUBLE_EQ(f64(195), 5.5);   // max y
  EXPECT_DOUBLE_EQ(f64(219), 0.25);  // min z
  EXPECT_EQ(u64(247), 3u);           // number of points
  EXPECT_EQ(u64(255), 2u);           // first returns
  EXPECT_EQ(u64(263), 1u);           // second returns
  EXPECT_EQ(readCloud(dir.path("h.las")).classification, (std::vector<std::uint8_t>{2, 64, 5}));
  // Legacy format 1: class codes >= 32 become 1 (docs/classes.md), and the header is LAS 1.2.
  writeLas(cloud, dir.path("l.las"), 1);
  const std::string legacy = test::readBytes(dir.path("l.las"));
  EXPECT_EQ(legacy[25], 2);
  EXPECT_EQ(readCloud(dir.path("l.las")).classification, (std::vector<std::uint8_t>{2, 1, 5}));
}

}  // namespace
}  // namespace sieve::io
