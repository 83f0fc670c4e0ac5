// Runs the real `sieve` binary (SIEVE_BINARY, set by the build) for the end-to-end tests.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#include "support/test_support.h"

namespace sieve::test {

struct RunResult {
  int status = -1;
  std::string out, err;
};

// `args` is appended to the binary's path as a shell command line; stderr is captured separately.
inline RunResult runSieve(const std::string& args) {
  ScratchDir scratch;
  const std::string errFile = scratch.path("stderr.txt");
  RunResult result;
  FILE* pipe = popen((std::string(SIEVE_BINARY) + " " + args + " 2>" + errFile).c_str(), "r");
  if (!pipe) return result;
  char buf[4096];
  std::size_t got;
  while ((got = fread(buf, 1, sizeof buf, pipe)) > 0) result.out.append(buf, got);
  const int status = pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.err = readBytes(errFile);
  return result;
}

// The output folder of a run made once per build of the binary and shared by the test processes (ctest runs
// every test in a process of its own, and mapping the sample under the sanitizers takes a minute): `args`
// names the output folder {OUT}. The folder lives in SIEVE_TEST_CACHE under a name made of the binary's size
// and time and the arguments; a run that fails leaves no entry, two processes racing both run and one
// rename wins. Tests read the folder and copy it before writing into it. Throws on a failed run.
inline std::string sharedRunOutput(const std::string& args) {
  namespace fs = std::filesystem;
  auto fnv = [](const std::string& text) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
    return std::string(hex);
  };
  const fs::path binary(SIEVE_BINARY), cache(SIEVE_TEST_CACHE);
  const std::string build = fnv(std::to_string(fs::file_size(binary)) + ":" +
                                std::to_string(fs::last_write_time(binary).time_since_epoch().count()));
  const fs::path done = cache / (build + "-" + fnv(args));
  if (fs::is_directory(done)) return done.string();
  fs::create_directories(cache);
  std::error_code ignored;
  for (const auto& entry : fs::directory_iterator(cache))  // outputs of earlier builds of the binary
    if (entry.path().filename().string().rfind(build, 0) != 0) fs::remove_all(entry.path(), ignored);
  const fs::path mine = cache / (build + ".run-" + std::to_string(::getpid()));
  fs::remove_all(mine, ignored);
  fs::create_directories(mine);
  std::string command = args;
  const std::string out = (mine / "out").string();
  for (auto at = command.find("{OUT}"); at != std::string::npos; at = command.find("{OUT}", at + out.size()))
    command.replace(at, 5, out);
  const RunResult r = runSieve(command);
  if (r.status != 0) {
    fs::remove_all(mine, ignored);
    throw std::runtime_error("sieve " + command + ": exit " + std::to_string(r.status) + ": " + r.err);
  }
  fs::rename(out, done, ignored);  // fails when another process finished first: its folder serves
  fs::remove_all(mine, ignored);
  return done.string();
}

// The standard output of a shell command (stderr to /dev/null) and its exit status.
inline std::pair<int, std::string> shell(const std::string& command) {
  std::string out;
  FILE* pipe = popen((command + " 2>/dev/null").c_str(), "r");
  if (!pipe) return {-1, out};
  char buf[4096];
  std::size_t got;
  while ((got = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, got);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// An installed Chromium, or empty (the browser tests skip then).
inline std::string findBrowser() {
  for (const char* candidate : {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"})
    if (std::filesystem::exists(candidate)) return candidate;
  return "";
}

// The page's DOM after headless Chromium ran its scripts (a private profile in `profileDir`).
inline std::pair<int, std::string> renderInBrowser(const std::string& browser, const std::string& page,
                                                   const std::string& profileDir) {
  return shell(browser + " --headless --no-sandbox --disable-gpu --user-data-dir=" + profileDir +
               " --virtual-time-budget=10000 --dump-dom file://" + page);
}

// The number after "key": in a JSON text, or -1 when the key is absent.
inline double jsonNumber(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  return at == std::string::npos ? -1 : std::stod(json.substr(at + key.size() + 4));
}

}  // namespace sieve::test
