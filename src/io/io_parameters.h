// How scans are read and written, as parameter lists (core/parameters.h): the options every command that
// reads or writes scans takes, and a config file's values for them (a preset's [info] bin-layout, say).
#pragma once

#include "../core/parameters.h"
#include "cloud_io.h"

namespace sieve::io {

// Reading: the .bin layout, ASCII columns, and the Velodyne decoder's (.pcap logs) frames, calibration,
// ports, ranges, cut angle, azimuth model and partial turns. Not the model, which follows --sensor.
ParameterList readParameters(ReadOptions& options);
// Writing: the .bin layout, PCD and PLY encodings, LAS point format and the ASCII delimiter.
ParameterList writeParameters(WriteOptions& options);

}  // namespace sieve::io
