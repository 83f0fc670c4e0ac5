// The memory a run may use (--max-memory): before a large allocation a stage estimates what it needs and asks
// here, so that a file too large for the machine fails with one line naming it instead of being killed by the
// kernel (or swapping for hours). Process-wide, like the log level: a limit belongs to the process.
#pragma once

#include <cstdint>
#include <string>

namespace sieve {

// bytes = 0: the machine's physical memory (the default).
void setMemoryLimit(std::uint64_t bytes);
std::uint64_t memoryLimit();
std::uint64_t physicalMemory();
std::uint64_t residentMemory();  // bytes the process holds now (/proc/self/statm)
std::uint64_t freeHeldMemory();  // of them, free blocks the allocator keeps for reuse

// Throws InputError(where, "needs about N for WHAT with M in use; the limit is L (--max-memory)") when the
// resident memory plus what `bytes` adds to it (beyond the free blocks held for reuse) passes the limit.
void reserveMemory(std::uint64_t bytes, const std::string& where, const std::string& what);

// "512M", "4G", "1.5GB", "2048" (bytes), "0" (the machine's memory): binary units (K = 1024); throws
// UsageError for anything else.
std::uint64_t parseByteSize(const std::string& text);
std::string formatBytes(std::uint64_t bytes);  // "3.2 GB", "512 MB", "900 kB" (binary units)

}  // namespace sieve
