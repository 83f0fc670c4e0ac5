#include "lzf.h"

#include <cstdint>
#include <cstring>
#include <vector>

namespace sieve::io {

// Stream: a control byte c < 32 starts a run of c+1 literal bytes; otherwise a back reference of length
// (c >> 5) + 2 (7 = an extension byte follows) at distance ((c & 31) << 8 | next byte) + 1.
bool lzfDecompress(const unsigned char* in, std::size_t inSize, unsigned char* out, std::size_t outSize) {
  std::size_t ip = 0, op = 0;
  while (ip < inSize) {
    unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      std::size_t len = ctrl + 1;
      if (ip + len > inSize || op + len > outSize) return false;
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= inSize) return false;
        len += in[ip++];
      }
      if (ip >= inSize) return false;
      std::size_t distance = ((std::size_t(ctrl) & 0x1f) << 8) + in[ip++] + 1;
      len += 2;
      if (distance > op || op + len > outSize) return false;
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - distance];  // may overlap
    }
  }
  return op == outSize;
}

std::string lzfCompress(const unsigned char* in, std::size_t size) {
  constexpr std::size_t kHashBits = 16;
  constexpr std::size_t kMaxDistance = 1 << 13;
  constexpr std::size_t kMaxLiteral = 32;
  constexpr std::size_t kMaxMatch = 264;  // 7 + 255 + 2
  std::vector<std::int64_t> table(std::size_t(1) << kHashBits, -1);
  std::string out;
  out.reserve(size + size / 16 + 16);
  std::size_t literalStart = 0, ip = 0;
  auto flushLiterals = [&](std::size_t end) {
    while (literalStart < end) {
      std::size_t len = std::min(kMaxLiteral, end - literalStart);
      out.push_back(char(len - 1));
      out.append(reinterpret_cast<const char*>(in + literalStart), len);
      literalStart += len;
    }
  };
  while (ip + 2 < size) {
    std::uint32_t key = (std::uint32_t(in[ip]) << 16) | (std::uint32_t(in[ip + 1]) << 8) | in[ip + 2];
    std::size_t h = (key * 2654435761u) >> (32 - kHashBits);
    std::int64_t ref = table[h];
    table[h] = std::int64_t(ip);
    if (ref >= 0 && ip - std::size_t(ref) <= kMaxDistance && std::memcmp(in + ref, in + ip, 3) == 0) {
      std::size_t len = 3;
      std::size_t maxLen = std::min(kMaxMatch, size - ip);
      while (len < maxLen && in[ref + len] == in[ip + len]) ++len;
      flushLiterals(ip);
      std::size_t distance = ip - std::size_t(ref) - 1;
      std::size_t code = len - 2;
      if (code < 7) {
        out.push_back(char((code << 5) | (distance >> 8)));
      } else {
        out.push_back(char((7 << 5) | (distance >> 8)));
        out.push_back(char(code - 7));
      }
      out.push_back(char(distance & 0xff));
      ip += len;
      literalStart = ip;
    } else {
      ++ip;
    }
  }
  flushLiterals(size);
  return out;
}

}  // namespace sieve::io
