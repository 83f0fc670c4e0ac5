#include "io_parameters.h"

namespace sieve::io {

namespace {

// The decoder's options for .pcap logs (docs/velodyne.md).
void listVelodyneDecoding(ParameterList& list, velodyne::DecodeOptions& v) {
  using AzimuthModel = velodyne::DecodeOptions::AzimuthModel;
  list.addText(
      "calibration", v.calibrationFile,
      "Velodyne laser table for .pcap logs: db.xml or YAML (default: the model's published table; the "
      "HDL-64E needs one)");
  list.add("data-port", v.dataPort, "UDP port of Velodyne data packets", 1, 65535);
  list.add("position-port", v.positionPort, "UDP port of Velodyne position packets", 1, 65535);
  list.add("decode-min-range", v.minRange, "m: closer .pcap returns are dropped", 0.0, 1000.0);
  list.add("decode-max-range", v.maxRange, "m: farther .pcap returns are dropped", 0.0, 1000.0);
  list.add("cut-angle", v.cutAngleDeg,
           "deg: .pcap frames start where the firing azimuth (Velodyne's, clockwise) passes this angle", 0.0,
           360.0);
  list.addChoice(
      "azimuth-model",
      ChoiceAccess{[&v] { return std::string(v.azimuthModel == AzimuthModel::Nebula ? "nebula" : "manual"); },
                   [&v](const std::string& name) {
                     v.azimuthModel = name == "nebula" ? AzimuthModel::Nebula : AzimuthModel::Manual;
                   }},
      "How .pcap returns' azimuths are interpolated: manual (the manuals' firing times) or nebula (as "
      "Tier IV's ROS 2 driver: VLP-16, VLP-32C, VLS-128)",
      {"manual", "nebula"});
  list.addFlag("keep-partial-frames", v.keepPartialFrames,
               "Also return the turns cut short at the start and end of a .pcap log");
}

}  // namespace

ParameterList readParameters(ReadOptions& o) {
  ParameterList list;
  list.addChoice(
      "bin-layout", o.binLayout,
      "Layout of input .bin files: auto (by size, and by the data when both fit), xyzi (KITTI), xyzir "
      "(5th float = ring, nuScenes), xyzie (5th = elongation, Waymo)",
      {"auto", "xyzi", "xyzir", "xyzie"});
  list.addNames("columns", o.xyzColumns,
                "Names of the columns of ASCII inputs in order, e.g. x,y,z,intensity,skip,classification");
  list.addText("frames", o.frames, "Frames of .pcap logs to read: A:B (inclusive, from 0), A:, :B or A");
  listVelodyneDecoding(list, o.velodyne);
  return list;
}

ParameterList writeParameters(WriteOptions& o) {
  ParameterList list;
  list.addChoice("output-bin-layout", o.binLayout, "Layout of output .bin files: xyzi, xyzir or xyzie",
                 {"xyzi", "xyzir", "xyzie"});
  list.addChoice("pcd-encoding", o.pcdEncoding, "PCD output encoding: ascii, binary or binary_compressed",
                 {"ascii", "binary", "binary_compressed"});
  list.addChoice("ply-encoding", o.plyEncoding, "PLY output encoding: binary, binary-big-endian or ascii",
                 {"binary", "binary-big-endian", "ascii"});
  list.addChoice("las-point-format", o.lasPointFormat,
                 "LAS output point format 0-3 or 6-8 (-1: 6, or 7 with RGB, 8 with NIR)",
                 {-1, 0, 1, 2, 3, 6, 7, 8});
  list.addCharacter("xyz-delimiter", o.xyzDelimiter, "Column delimiter of ASCII outputs");
  return list;
}

}  // namespace sieve::io
