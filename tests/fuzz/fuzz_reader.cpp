// libFuzzer target of one Sieve reader (issue 23): the input is written to a file with the reader's
// extension and read the way the CLI reads it. Sieve's own errors (InputError, UsageError) are the expected
// answer to bad bytes; anything else that escapes (another exception, a crash, a sanitizer report, a hang,
// memory beyond libFuzzer's -rss_limit_mb) is a finding. SIEVE_FUZZ_TARGET names the reader.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/config.h"
#include "core/errors.h"
#include "core/log.h"
#include "io/cloud_io.h"
#include "io/poses.h"
#include "mapping/map_checkpoint.h"
#include "mapping/map_folder.h"
#include "velodyne/velodyne.h"

namespace {

namespace fs = std::filesystem;

// A private scratch folder per process (two fuzzers run at a time).
const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("sieve-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

void writeFile(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return;
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
}

// The map folder reader: the input split at "\n@@\n" into poses.txt, frames.csv, summary.json and map.ply.
void readMapFolderFrom(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const fs::path folder = scratch() / "map";
  fs::remove_all(folder);
  fs::create_directories(folder);
  const char* names[] = {"poses.txt", "frames.csv", "summary.json", "map.ply"};
  std::size_t at = 0;
  for (int k = 0; k < 4; ++k) {
    std::size_t end = k < 3 ? text.find("\n@@\n", at) : std::string::npos;
    if (end == std::string::npos) end = text.size();
    const std::string part = text.substr(at, end - at);
    writeFile(folder / names[k], reinterpret_cast<const std::uint8_t*>(part.data()), part.size());
    at = std::min(text.size(), end + 4);
  }
  sieve::readMapFolder(folder.string());
}

// A map build's checkpoint record (sieve map --resume): the input as record 0 of a checkpoint whose key
// matches, loaded as a resumed build loads it.
void readCheckpointRecord(const std::uint8_t* data, std::size_t size) {
  const fs::path folder = scratch() / "checkpoint";
  fs::remove_all(folder);
  fs::create_directories(folder);
  const std::string key = "fuzz\n\n";
  writeFile(folder / "run.key", reinterpret_cast<const std::uint8_t*>(key.data()), key.size());
  writeFile(folder / "000000.frame", data, size);
  sieve::MapCheckpoint checkpoint(sieve::MapCheckpointOptions{folder.string(), true, ""}, "fuzz");
  sieve::FrameCheckpoint record;
  checkpoint.load(0, record);
}

void readOne(const std::uint8_t* data, std::size_t size) {
  const std::string target = SIEVE_FUZZ_TARGET;
  if (target == "map_folder") return readMapFolderFrom(data, size);
  if (target == "checkpoint") return readCheckpointRecord(data, size);
  const std::string extension = target == "toml_preset" || target == "toml_config" ? ".toml"
                                : target == "poses"                                 ? ".txt"
                                : target == "label"                                 ? ".label"
                                : target == "pcapng"                                ? ".pcapng"
                                                                                    : "." + target;
  const fs::path file = scratch() / ("input" + extension);
  writeFile(file, data, size);
  if (target == "toml_preset") {
    sieve::loadSensorPreset(file.string());
  } else if (target == "toml_config") {
    sieve::loadConfigFile(file.string());
  } else if (target == "poses") {
    sieve::io::readPoses(file.string());
  } else if (target == "label") {
    sieve::io::readSemanticKittiLabels(file.string());
  } else if (target == "pcap" || target == "pcapng") {
    sieve::velodyne::DecodeOptions options;
    options.model = sieve::velodyne::Model::Vlp16;
    options.keepPartialFrames = true;
    sieve::velodyne::LogReader reader(file.string(), options);
    sieve::velodyne::Frame frame;
    while (reader.next(frame)) {
    }
  } else {
    sieve::io::readCloud(file.string());  // bin (layout auto), pcd, ply, las, ptx, xyz
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  sieve::setVerbosity(sieve::Verbosity::Quiet);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    readOne(data, size);
  } catch (const sieve::InputError&) {
  } catch (const sieve::UsageError&) {
  }
  return 0;
}
