// `lasercam formats`: what the tool reads and writes, for users wiring it into their own
// pipelines.
#include <iostream>

#include "commands.hpp"

namespace lasercam::app {
namespace {

const Registration reg{{
    "formats",
    "List the file formats lasercam reads and writes",
    [](CLI::App&) {},
    [](const GlobalOptions&) {
      std::cout
          << "reads:  lcm-logger logs (lasercam LCM types), PCD (ascii, binary,\n"
             "        binary_compressed), PLY (ascii, binary), LAS (1.0-1.4, point\n"
             "        formats 0-10, uncompressed), calibration YAML\n"
             "writes: PCD (binary), PLY (binary), LAS (1.4, point format 7), calibration\n"
             "        YAML (OpenCV FileStorage), TUM trajectories, PNG images, JSON, HTML\n"
             "\n"
             "Clouds are chosen by extension (.pcd, .ply, .las) or by --format pcd|ply|las\n"
             "(sweeps, colorize, map; fuse and colorize --cloud check it against --out).\n"
             "\n"
             "LAS as written (ASPRS LAS 1.4 R15):\n"
             "  header      LAS 1.4, 375 bytes; point data record format 7 (36 bytes, plus\n"
             "              extra bytes below); legacy point counts 0, the 1.4 counts hold\n"
             "              every point (return 1 of 1); global encoding: WKT bit set, no\n"
             "              CRS record (the cloud's own metric frame), GPS time type 0\n"
             "  X Y Z       int32 counts: scale 0.001 m (millimetres) on every axis, offset\n"
             "              floor(minimum) per axis in metres, so every point is stored to\n"
             "              within 0.5 mm; a cloud wider than 2147 km on an axis is refused\n"
             "  intensity   round(256 x the laser reflectivity) (LMS values 0..3 -> 0, 256,\n"
             "              512, 768), clamped to 0..65535\n"
             "  R G B       257 x the 8-bit colour (0..255 -> 0..65535); 0 where a point got\n"
             "              no colour (its weight is -1)\n"
             "  GPS time    the point's time: seconds since its sweep's first beam (the\n"
             "              sweep's start utime is in sweeps.json), not GPS time; 0 if none\n"
             "  point source ID  the capture (sweep/image) that coloured the point\n"
             "  extra bytes (described in an Extra Bytes VLR, readable by name, e.g. in\n"
             "              laspy) weight float (colour weight 0..1, -1 = no colour; when\n"
             "              coloured), row, col unsigned short (the sweep grid; when present)\n"
             "  VLR 'lasercam' 1  text: 'lasercam grid ROWS COLS', and 'lasercam fields ...'\n"
             "              naming which of intensity, rgb, time, capture the cloud carries\n"
             "LAS as read: scale and offset applied, VLRs skipped (except Extra Bytes and\n"
             "  ours), intensity / 256, colour = round(R / 257); the extra bytes weight, row,\n"
             "  col used when present. Files of other tools: intensity, GPS time and colour\n"
             "  (weight 1) as their point format has them. LAZ (compressed) is refused.\n";
      return exit_code::kOk;
    },
}};

}  // namespace
}  // namespace lasercam::app
