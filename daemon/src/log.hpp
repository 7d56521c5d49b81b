// Log lines on stderr with sd-daemon priority prefixes ("<3>" error ... "<7>" debug), which
// journald turns into priorities. One line per call; never throws.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <string_view>

namespace lasercamd::log {

enum class Level : int { kError = 3, kWarning = 4, kNotice = 5, kInfo = 6, kDebug = 7 };

inline Level& threshold() {
  static Level level = Level::kInfo;
  return level;
}

template <typename... Parts>
void write(Level level, const Parts&... parts) {
  if (static_cast<int>(level) > static_cast<int>(threshold())) return;
  std::string line = "<" + std::to_string(static_cast<int>(level)) + ">";
  // LASERCAMD_LOG_TIME=1 (tests, benchmarks): prefix CLOCK_MONOTONIC seconds.
  static const bool with_time = std::getenv("LASERCAMD_LOG_TIME") != nullptr;
  if (with_time) {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    char buf[32];
    std::snprintf(buf, sizeof buf, "[%ld.%03ld] ", static_cast<long>(ts.tv_sec), ts.tv_nsec / 1'000'000);
    line += buf;
  }
  (line.append(std::string_view(parts)), ...);
  line.push_back('\n');
  std::fwrite(line.data(), 1, line.size(), stderr);
}

template <typename... P> void error(const P&... p) { write(Level::kError, p...); }
template <typename... P> void warning(const P&... p) { write(Level::kWarning, p...); }
template <typename... P> void notice(const P&... p) { write(Level::kNotice, p...); }
template <typename... P> void info(const P&... p) { write(Level::kInfo, p...); }
template <typename... P> void debug(const P&... p) { write(Level::kDebug, p...); }

}  // namespace lasercamd::log
