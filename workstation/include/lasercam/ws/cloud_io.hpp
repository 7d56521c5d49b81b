// Point cloud files: PCD (read: ascii, binary, binary_compressed; write: binary), PLY
// (read: ascii, binary little/big endian; write: binary little endian) and LAS (read: 1.0-1.4,
// point formats 0-10 uncompressed; write: 1.4, point format 7; see "LAS" below).
//
// Fields are matched by name, so clouds from other tools load:
//   x y z                       position (float or double); points with a non-finite
//                               coordinate are dropped (organised PCDs keep their grid)
//   intensity | scalar_intensity | reflectivity | reflectance   -> Cloud::intensity
//   rgb | rgba (PCD: packed in a float or uint32, as PCL writes them)
//   red green blue (PLY, any integer type)                         -> Cloud::rgb
//   weight                      the colour weight (Cloud::kNoColour where uncoloured)
//   row col                     the sweep grid (scan index, beam index)
//   time                        seconds since the sweep's first beam
//   capture                     which capture coloured the point
// Any other field is ignored. An organised PCD (HEIGHT > 1) without row/col fields gets its
// grid from the point's place in the organisation.
//
// Written files carry x y z, then whichever optional attributes the cloud has:
//   PCD: intensity F4, rgb F4 (0x00RRGGBB packed in a float, as PCL's PointXYZRGB),
//        weight F4, row U2, col U2, time F8, capture U2
//   PLY: red green blue uchar, intensity float, weight float, row ushort, col ushort,
//        time double, capture ushort
// The grid size (Cloud::grid_rows/grid_cols) travels in a header comment
// ("lasercam grid ROWS COLS"), which other readers skip.
//
// LAS (cloud_io_las.cpp; the ASPRS LAS 1.4 R15 specification):
//   written: version 1.4, 375-byte header, point data record format 7 (36 bytes), scale
//     0.001 m on every axis and offset floor(min) per axis (metres), so every point is stored
//     to the nearest millimetre (error <= 0.5 mm); a cloud whose extent exceeds the int32 range
//     at that scale (2147 km) is refused. Legacy point counts are 0 (format 7), the 1.4
//     counts hold the points (all "return 1 of 1"); global encoding has the WKT bit (required
//     for formats 6-10; no CRS record is written: the frame is the cloud's own) and GPS time
//     type 0 (week time), since the time is not GPS time at all (below).
//   fields: intensity = round(256 x Cloud::intensity), clamped to 0..65535 (the LMS values
//     0..3 become 0, 256, 512, 768); R G B = 257 x the 8-bit colour (0 where uncoloured);
//     GPS time = Cloud::time_s, seconds since the sweep's first beam (0 without times);
//     point source ID = Cloud::capture; classification 0, scan angle 0, user data 0.
//     Extra bytes (an Extra Bytes VLR, LASF_Spec record 4, describes them, so readers such as
//     laspy get them by name): weight float (present when the cloud is coloured; kNoColour,
//     -1, where a point got no colour), row and col unsigned short (when it has a grid).
//     A VLR of user ID "lasercam", record 1, holds text lines "lasercam grid ROWS COLS" and
//     "lasercam fields ..." (which of intensity, rgb, time, capture the cloud carries).
//   read: LAS 1.0-1.4, point formats 0-10 (waveform packets ignored), any record length
//     (extra bytes named weight, row, col in an Extra Bytes VLR are used), VLRs and EVLRs
//     skipped, scale and offset applied; intensity / 256, colour = round(R/257) (16-bit colour
//     as the specification says; a file holding 8-bit values in these fields reads dark).
//     Our own files (the "lasercam" VLR) keep just the fields it lists; for other files,
//     intensity is always read, time when the format has it, colour when the format has it
//     (with weight 1 unless a weight extra byte says otherwise). LAZ (compressed) is refused.
//
// Errors name the file, and the field or line at fault. A value the cloud cannot hold is an
// error, never converted silently: a finite x/y/z/intensity/weight beyond float range, a
// row/col/capture outside 0..65535. Sizes in a header are checked against the file before
// anything is allocated.
#pragma once

#include <string>

#include "lasercam/result.hpp"
#include "lasercam/ws/cloud.hpp"

namespace lasercam::ws {

enum class CloudFormat { kPcd, kPly, kLas };

// From the file name's extension (.pcd, .ply or .las, any case).
Result<CloudFormat> cloud_format_of(const std::string& path);
// From a format's name ("pcd", "ply", "las", any case), as a --format option gives it.
Result<CloudFormat> cloud_format_named(const std::string& name);
// The extension (without the dot) of a format: "pcd", "ply", "las".
[[nodiscard]] const char* cloud_extension(CloudFormat format);

Result<Cloud> read_pcd(const std::string& path);
Result<Cloud> read_ply(const std::string& path);
// A PLY file's bytes already in memory (read_ply is this after reading the file): no file,
// nothing but the bytes; `source` stands for the path in messages.
Result<Cloud> parse_ply(const std::string& bytes, const std::string& source);
Result<Cloud> read_las(const std::string& path);
// By extension.
Result<Cloud> read_cloud(const std::string& path);

Result<void> write_pcd(const std::string& path, const Cloud& cloud);
Result<void> write_ply(const std::string& path, const Cloud& cloud);
Result<void> write_las(const std::string& path, const Cloud& cloud);
// By extension.
Result<void> write_cloud(const std::string& path, const Cloud& cloud);

// The packing PCL uses for rgb: 0x00RRGGBB (the float field holds these bits).
[[nodiscard]] inline std::uint32_t pack_rgb(Rgb c) {
  return (std::uint32_t{c.r} << 16) | (std::uint32_t{c.g} << 8) | std::uint32_t{c.b};
}
[[nodiscard]] inline Rgb unpack_rgb(std::uint32_t v) {
  return Rgb{static_cast<std::uint8_t>((v >> 16) & 0xFF), static_cast<std::uint8_t>((v >> 8) & 0xFF),
             static_cast<std::uint8_t>(v & 0xFF)};
}

}  // namespace lasercam::ws
