// The `--format pcd|ply|las` option of the commands that write clouds (sweeps, colorize,
// fuse, map): the name to a format, or a usage error.
#pragma once

#include <string>

#include "commands.hpp"
#include "lasercam/ws/cloud_io.hpp"

namespace lasercam::app {

inline ws::CloudFormat cloud_format_option(const std::string& name) {
  const auto f = ws::cloud_format_named(name);
  if (!f) throw CommandError(exit_code::kUsage, "--format: " + f.error().message);
  return *f;
}

// For a command whose output file's extension is its format: a --format, when given, must agree.
inline void check_format_of_out(const std::string& format, const std::string& out) {
  if (format.empty()) return;
  const ws::CloudFormat want = cloud_format_option(format);
  const auto have = ws::cloud_format_of(out);
  if (!have || *have != want)
    throw CommandError(exit_code::kUsage, "--format " + format + " but --out " + out + " is not a ." +
                                              ws::cloud_extension(want) + " file");
}

}  // namespace lasercam::app
