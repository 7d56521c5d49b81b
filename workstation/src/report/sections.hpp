// Pieces of the report shared by its translation units (report.cpp, rig_section.cpp).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "lasercam/result.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/image_io.hpp"
#include "lasercam/ws/report.hpp"
#include "report/html.hpp"

namespace lasercam::ws::detail {

[[nodiscard]] inline std::string fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

[[nodiscard]] inline std::string figure(const std::string& src, const std::string& caption) {
  return "<figure><img src=\"" + html_escape(src) + "\" alt=\"" + html_escape(caption) +
         "\"><figcaption>" + html_escape(caption) + "</figcaption></figure>\n";
}

// A camera calibration against the simulator's truth (rig.yaml).
[[nodiscard]] CalibErrors calib_errors(const Calibration& est, const Calibration& truth);

// The rig section's HTML (empty when the inputs have no rig calibration); its figures into f,
// the image it shows into files.
[[nodiscard]] std::string rig_section(const ReportInputs& in, ReportFigures& f, OutputFiles& files);

// A file's bytes as they are (an image the report copies); the error says why.
[[nodiscard]] inline Result<std::string> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path.string(), ": cannot open: ", std::strerror(errno));
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) return fail(path.string(), ": cannot read");
  return bytes.str();
}

}  // namespace lasercam::ws::detail
