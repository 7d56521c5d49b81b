// Shared by the cloud file readers (cloud_io.cpp, cloud_io_pcd.cpp): which Cloud attribute
// a file's field feeds, and the header comment that carries the grid size.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace lasercam::ws::detail {

enum class FieldRole {
  kIgnored,
  kX,
  kY,
  kZ,
  kIntensity,
  kRgbPacked,  // PCD rgb / rgba
  kRed,        // PLY red / green / blue
  kGreen,
  kBlue,
  kWeight,
  kRow,
  kCol,
  kTime,
  kCapture,
};

// Field name (any case) to role.
FieldRole field_role(std::string_view name);

// "lasercam grid ROWS COLS" inside a header comment (after "#" or "comment"), if present.
std::optional<std::pair<int, int>> parse_grid_comment(std::string_view line);

}  // namespace lasercam::ws::detail
