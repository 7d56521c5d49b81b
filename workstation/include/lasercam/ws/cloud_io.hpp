// Point cloud files: PCD (read: ascii, binary, binary_compressed; write: binary) and PLY
// (read: ascii, binary little/big endian; write: binary little endian).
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
// Errors name the file, and the field or line at fault. A value the cloud cannot hold is an
// error, never converted silently: a finite x/y/z/intensity/weight beyond float range, a
// row/col/capture outside 0..65535. Sizes in a header are checked against the file before
// anything is allocated.
#pragma once

#include <string>

#include "lasercam/result.hpp"
#include "lasercam/ws/cloud.hpp"

namespace lasercam::ws {

enum class CloudFormat { kPcd, kPly };

// From the file name's extension (.pcd or .ply, any case).
Result<CloudFormat> cloud_format_of(const std::string& path);

Result<Cloud> read_pcd(const std::string& path);
Result<Cloud> read_ply(const std::string& path);
// By extension.
Result<Cloud> read_cloud(const std::string& path);

Result<void> write_pcd(const std::string& path, const Cloud& cloud);
Result<void> write_ply(const std::string& path, const Cloud& cloud);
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
