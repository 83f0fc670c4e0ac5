#include "memory_limit.h"

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "errors.h"

namespace sieve {

namespace {

std::atomic<std::uint64_t> limitBytes{0};

}  // namespace

std::uint64_t physicalMemory() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGESIZE);
  return pages > 0 && size > 0 ? std::uint64_t(pages) * std::uint64_t(size) : 0;
}

void setMemoryLimit(std::uint64_t bytes) {
  limitBytes = bytes;
}

std::uint64_t memoryLimit() {
  const std::uint64_t set = limitBytes;
  return set ? set : physicalMemory();
}

std::uint64_t residentMemory() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t total = 0, resident = 0;
  if (!(statm >> total >> resident)) return 0;
  return resident * std::uint64_t(sysconf(_SC_PAGESIZE));
}

std::uint64_t freeHeldMemory() {
  const std::uint64_t resident = residentMemory(), held = mallinfo2().fordblks;
  return std::min(resident, held);
}

void reserveMemory(std::uint64_t bytes, const std::string& where, const std::string& what) {
  const std::uint64_t limit = memoryLimit();
  if (limit == 0) return;  // unknown machine memory and no limit set
  // Freed blocks stay resident in the allocator for the next scan's buffers (apps/sieve/main.cpp keeps
  // them): an allocation takes them first, and only the rest makes the process grow.
  const std::uint64_t resident = residentMemory(), held = freeHeldMemory();
  const std::uint64_t growth = bytes > held ? bytes - held : 0;
  if (growth <= limit && resident <= limit - growth) return;
  throw InputError(where,
                   "needs about " + formatBytes(bytes) + " for " + what + " with " + formatBytes(resident) +
                       " in use; the limit is " + formatBytes(limit) +
                       (limitBytes ? " (--max-memory)" : " (the machine's memory; --max-memory sets it)"));
}

std::uint64_t parseByteSize(const std::string& text) {
  const auto bad = [&] {
    return UsageError("--max-memory: '" + text +
                      "' is not a size (512M, 4G, 1.5GB, 0 for the machine's memory)");
  };
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw bad();
  }
  std::string unit = text.substr(used);
  for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
  if (unit.size() == 2 && unit[1] == 'B') unit.pop_back();
  double scale = 1;
  if (unit == "K")
    scale = 1024.0;
  else if (unit == "M")
    scale = 1024.0 * 1024;
  else if (unit == "G")
    scale = 1024.0 * 1024 * 1024;
  else if (unit == "T")
    scale = 1024.0 * 1024 * 1024 * 1024;
  else if (!unit.empty() && unit != "B")
    throw bad();
  if (!std::isfinite(value) || value < 0 || value * scale > 1e18) throw bad();
  return std::uint64_t(std::llround(value * scale));
}

std::string formatBytes(std::uint64_t bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB"};
  double value = double(bytes);
  int unit = 0;
  while (value >= 1024 && unit < 4) value /= 1024, ++unit;
  char text[32];
  std::snprintf(text, sizeof text, unit == 0 ? "%.0f %s" : "%.1f %s", value, units[unit]);
  return text;
}

}  // namespace sieve
