// Shared by the cloud file readers and writers (cloud_io.cpp, cloud_io_pcd.cpp,
// cloud_io_las.cpp): which Cloud attribute a file's field feeds, the header comment that
// carries the grid size, and the check before writing.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "lasercam/result.hpp"
#include "lasercam/ws/cloud.hpp"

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

// Before writing: every present attribute has one entry per point (else an error naming it).
Result<void> check_attribute_sizes(const std::string& path, const Cloud& cloud);

}  // namespace lasercam::ws::detail
