// CSV fields as Sieve's tables write and read them (RFC 4180 quoting): shared by the map folder's frames.csv,
// the segment sets' labels.csv and the classification reports. Internal: not installed.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace sieve {

// A field, quoted when it holds a comma, a quote or a line break (quotes doubled).
std::string csvField(const std::string& text);

// The fields of the record starting at pos; pos moves past the record's line end. A quoted field may hold
// commas, doubled quotes and line breaks; a carriage return outside quotes is dropped (CRLF files).
std::vector<std::string> readCsvRecord(const std::string& text, std::size_t& pos);

}  // namespace sieve
