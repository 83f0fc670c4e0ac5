// Runs the real `sieve` binary (SIEVE_BINARY, set by the build) for the end-to-end tests.
#pragma once

#include <sys/wait.h>
#include <cstdio>
#include <string>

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

// The number after "key": in a JSON text, or -1 when the key is absent.
inline double jsonNumber(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  return at == std::string::npos ? -1 : std::stod(json.substr(at + key.size() + 4));
}

}  // namespace sieve::test
