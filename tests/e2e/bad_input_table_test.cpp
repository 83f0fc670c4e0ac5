// Issue 23's bad-input table, end to end through the real binary: every subcommand that reads a scan or a
// map folder, against each kind of bad input. Each must exit 2 with one line on stderr that names the input,
// and leave no output behind (file, folder or .partial). The table it prints is docs/hardening.md's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

namespace fs = std::filesystem;
using test::runSieve;

struct BadInput {
  std::string name;  // the table's row
  std::string path;  // the file or folder given
};

// The bad clouds, written into `dir`.
std::vector<BadInput> badClouds(const test::ScratchDir& dir) {
  std::vector<BadInput> inputs;
  inputs.push_back({"missing file", dir.path("absent.ply")});
  fs::create_directory(dir.path("empty_folder"));
  inputs.push_back({"an empty folder", dir.path("empty_folder")});
  const std::string header = "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n";
  test::writeBytes(dir.path("truncated.ply"), header);
  inputs.push_back({"truncated (PLY cut in its header)", dir.path("truncated.ply")});
  test::writeBytes(dir.path("magic.pcd"), std::string("\x89PNG\r\n\x1a\n", 8) + std::string(200, 'x'));
  inputs.push_back({"wrong magic (a PNG named .pcd)", dir.path("magic.pcd")});
  test::writeBytes(
      dir.path("lies.ply"),
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nproperty "
      "float y\nproperty float z\nend_header\n" +
          std::string(120, '\0'));
  inputs.push_back({"a header that lies about counts (PLY: 10^9 vertices, 120 bytes)", dir.path("lies.ply")});
  // A LAS 1.4 header claiming 10 GB of points (2^28 points of 36 bytes) in a 400-byte file.
  std::string las(375, '\0');
  std::memcpy(&las[0], "LASF", 4);
  las[24] = 1;
  las[25] = 4;
  auto put16 = [&](std::size_t at, std::uint16_t v) { std::memcpy(&las[at], &v, 2); };
  auto put32 = [&](std::size_t at, std::uint32_t v) { std::memcpy(&las[at], &v, 4); };
  auto put64 = [&](std::size_t at, std::uint64_t v) { std::memcpy(&las[at], &v, 8); };
  auto putDouble = [&](std::size_t at, double v) { std::memcpy(&las[at], &v, 8); };
  put16(94, 375);
  put32(96, 375);
  las[104] = 6;
  put16(105, 30);
  put64(247, (std::uint64_t(10) << 30) / 30);  // 10 GiB of 30-byte format-6 records
  for (int a = 0; a < 3; ++a) putDouble(131 + 8 * a, 0.001);
  test::writeBytes(dir.path("huge.las"), las + std::string(25, '\0'));
  inputs.push_back({"a claimed size of 10 GB (LAS point count)", dir.path("huge.las")});
  return inputs;
}

// The bad map folders.
std::vector<BadInput> badMapFolders(const test::ScratchDir& dir) {
  std::vector<BadInput> inputs;
  inputs.push_back({"missing folder", dir.path("absent_map")});
  test::writeBytes(dir.path("a_file"), "not a folder");
  inputs.push_back({"a file, not a folder", dir.path("a_file")});
  fs::create_directory(dir.path("partial_map"));
  test::writeBytes(dir.path("partial_map/poses.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n");
  test::writeBytes(dir.path("partial_map/summary.json"), "{}");
  inputs.push_back({"a partial map folder (no map.ply)", dir.path("partial_map")});
  fs::create_directory(dir.path("cut_map"));
  test::writeBytes(dir.path("cut_map/poses.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n");
  test::writeBytes(dir.path("cut_map/frames.csv"), "frame,name\n0,a\n");
  test::writeBytes(dir.path("cut_map/summary.json"), "{}");
  test::writeBytes(dir.path("cut_map/map.ply"),
                   "ply\nformat binary_little_endian 1.0\nelement vertex 5000\nproperty float x\nproperty "
                   "float y\nproperty float z\nend_header\n" +
                       std::string(100, '\0'));
  inputs.push_back({"a map folder whose map.ply is truncated", dir.path("cut_map")});
  return inputs;
}

struct Command {
  std::string name;     // the table's column
  std::string pattern;  // {IN}: the input, {OUT}: the output
  bool takesMapFolder;
};

const std::vector<Command>& commands() {
  static const std::vector<Command> all = {
      {"info", "info {IN}", false},
      {"convert", "convert {IN} {OUT}.ply", false},
      {"ground", "ground {IN} -o {OUT}.ply", false},
      {"segment", "segment {IN} -o {OUT}.ply", false},
      {"map", "map {IN} -o {OUT}", false},
      {"evaluate ground", "evaluate ground --pred {IN} --truth {IN}", false},
      {"templates build", "templates build --segments {IN} -o {OUT}", true},
      {"classify", "classify {IN} -o {OUT}", true},
      {"export", "export {IN} --to all -o {OUT}", true},
      {"plan", "plan {IN} --goals {GOALS} -o {OUT}", true},
      {"report", "report {IN} -o {OUT}.html", true},
  };
  return all;
}

std::string replaced(std::string text, const std::string& key, const std::string& value) {
  for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size()))
    text.replace(at, key.size(), value);
  return text;
}

TEST(BadInputTable, EverySubcommandRefusesEveryBadInputWithOneLineAndNothingLeft) {
  test::ScratchDir dir;
  const auto clouds = badClouds(dir);
  const auto maps = badMapFolders(dir);
  test::writeBytes(dir.path("goals.csv"), "1,1\n");
  std::map<std::string, std::map<std::string, std::string>> table;  // row -> column -> cell
  int run = 0;
  for (const Command& command : commands()) {
    for (const BadInput& input : command.takesMapFolder ? maps : clouds) {
      const std::string out = dir.path("out" + std::to_string(++run));
      std::string args = replaced(replaced(replaced(command.pattern, "{IN}", input.path), "{OUT}", out),
                                  "{GOALS}", dir.path("goals.csv"));
      const auto r = runSieve(args);
      const bool oneLine = std::count(r.err.begin(), r.err.end(), '\n') == 1;
      const bool named = r.err.find(input.path) != std::string::npos;
      bool left = false;
      for (const auto& entry : fs::directory_iterator(dir.root()))
        left = left || entry.path().filename().string().rfind("out" + std::to_string(run), 0) == 0;
      EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
      EXPECT_TRUE(oneLine) << args << "\n" << r.err;
      EXPECT_TRUE(named) << args << "\n" << r.err;
      EXPECT_FALSE(left) << args;
      table[input.name][command.name] =
          r.status == 2 && oneLine && named && !left ? "2, named" : "exit " + std::to_string(r.status) + "!";
    }
  }
  // Options: an unknown config key and a negative resolution, for the commands that take them.
  test::writeBytes(dir.path("typo.toml"), "[segment]\nresolutoin = 0.2\n");
  const std::string scan = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl32e_urban/scans/000001.bin";
  for (const auto& [row, args, named] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"an unknown config key",
            "--config " + dir.path("typo.toml") + " segment " + scan + " -o " + dir.path("typo_out.ply"),
            "resolutoin"},
           {"a negative resolution", "segment " + scan + " --res -0.2 -o " + dir.path("neg_out.ply"),
            "--res"}}) {
    const auto r = runSieve(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(named), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.path("typo_out.ply")) || fs::exists(dir.path("neg_out.ply")));
    table[row]["segment"] = r.status == 2 ? "2, named" : "exit " + std::to_string(r.status) + "!";
  }
  std::printf("| input |");
  for (const Command& c : commands()) std::printf(" %s |", c.name.c_str());
  std::printf("\n|---|");
  for (std::size_t k = 0; k < commands().size(); ++k) std::printf("---|");
  std::printf("\n");
  for (const auto& [row, cells] : table) {
    std::printf("| %s |", row.c_str());
    for (const Command& c : commands()) {
      auto it = cells.find(c.name);
      std::printf(" %s |", it == cells.end() ? "" : it->second.c_str());
    }
    std::printf("\n");
  }
}

}  // namespace
}  // namespace sieve
