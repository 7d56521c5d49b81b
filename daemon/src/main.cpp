// lasercamd: the acquisition daemon. Usage:
//   lasercamd [--config FILE] [--log-level LEVEL]   run (default /etc/lasercam/lasercamd.toml)
//   lasercamd --check-config FILE                   validate the configuration and exit
// Exit status: 0 clean stop, 1 failure, 2 usage (also an unknown LEVEL), 78 (EX_CONFIG) bad
// configuration.
// Test hook (docs/daemon.md): LASERCAMD_TEST_STALL_ON_USR1_MS=N makes SIGUSR1 stall the main
// loop for N ms, so that a test can see the watchdog missed; unset, SIGUSR1 is untouched.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <string_view>

#include "daemon.hpp"
#include "log.hpp"

namespace {

constexpr int kExitConfig = 78;

void usage(std::FILE* out) {
  std::fputs(
      "usage: lasercamd [--config FILE] [--log-level LEVEL]\n"
      "       lasercamd --check-config FILE\n"
      "Drives a SICK LMS 2xx and a PowerCube tilt over serial and a camera, and publishes\n"
      "scans, tilt, images, sweeps, rig and status over LCM. Default config:\n"
      "/etc/lasercam/lasercamd.toml\n",
      out);
}

// The levels daemon_config.cpp accepts for [daemon] log_level; anything else is nullopt.
std::optional<lasercamd::log::Level> level_of(std::string_view s) {
  using L = lasercamd::log::Level;
  if (s == "error") return L::kError;
  if (s == "warning") return L::kWarning;
  if (s == "notice") return L::kNotice;
  if (s == "info") return L::kInfo;
  if (s == "debug") return L::kDebug;
  return std::nullopt;
}

// LASERCAMD_TEST_STALL_ON_USR1_MS: a positive integer of milliseconds, else 0 (hook off).
std::int64_t test_stall_us() {
  const char* v = std::getenv("LASERCAMD_TEST_STALL_ON_USR1_MS");
  if (!v || !*v) return 0;
  char* end = nullptr;
  const long long ms = std::strtoll(v, &end, 10);
  if (*end != '\0' || ms <= 0) return 0;
  return static_cast<std::int64_t>(ms) * 1000;
}

int run(int argc, char** argv) {
  std::string config_path = "/etc/lasercam/lasercamd.toml";
  std::string log_level;
  bool check_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else if (a == "--config" || a == "-c") {
      if (!value(config_path)) return usage(stderr), 2;
    } else if (a == "--check-config") {
      if (!value(config_path)) return usage(stderr), 2;
      check_only = true;
    } else if (a == "--log-level") {
      if (!value(log_level)) return usage(stderr), 2;
      if (!level_of(log_level)) {
        std::fprintf(stderr,
                     "lasercamd: unknown log level '%s' (use error, warning, notice, info or "
                     "debug)\n",
                     log_level.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr, "lasercamd: unknown argument '%s'\n", argv[i]);
      usage(stderr);
      return 2;
    }
  }
  auto cfg = lasercamd::load_config(config_path);
  if (!cfg) {
    lasercamd::log::error("invalid configuration: ", cfg.error().to_string());
    return kExitConfig;
  }
  if (check_only) {
    std::printf("%s: configuration OK\n", config_path.c_str());
    return 0;
  }
  // The config's level was checked by load_config, the option's above.
  lasercamd::log::threshold() = *level_of(log_level.empty() ? cfg->log_level : log_level);
  lasercamd::RunOptions options;
  options.stall_on_sigusr1_us = test_stall_us();
  return lasercamd::run_daemon(*cfg, options);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    lasercamd::log::error("fatal: ", e.what());
  } catch (...) {
    lasercamd::log::error("fatal: unknown exception");
  }
  return 1;
}
