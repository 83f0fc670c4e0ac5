// Runs the real `sieve` binary (SIEVE_BINARY, set by the build) for the end-to-end tests.
#pragma once

#include <sys/wait.h>
#include <cstdio>
#include <filesystem>
#include <string>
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
