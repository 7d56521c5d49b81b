// HTML text and attribute escaping, for the report's pages.
#pragma once

#include <string>

namespace lasercam::ws::detail {

[[nodiscard]] inline std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace lasercam::ws::detail
