// LZF, the compression of PCD "binary_compressed" data (liblzf's format).
#pragma once

#include <cstddef>
#include <string>

namespace sieve::io {

// Returns false when the stream is corrupt or does not decode to exactly outputSize bytes.
bool lzfDecompress(const unsigned char* input, std::size_t inputSize, unsigned char* output,
                   std::size_t outputSize);
std::string lzfCompress(const unsigned char* input, std::size_t size);

}  // namespace sieve::io
