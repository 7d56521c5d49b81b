// Commands of the `lasercam` tool. Each command lives in its own app/cmd_*.cpp and registers
// itself with a static Registration, so adding a command touches no other file:
//
//   namespace { struct Opts { std::string log; } opts;
//   const Registration reg{{"inspect", "Summarise an LCM log",
//       [](CLI::App& c) { c.add_option("LOG", opts.log, "lcm-logger file")->required(); },
//       [](const GlobalOptions& g) { ...; return exit_code::kOk; }}}; }
//
// A command returns an exit code; it may throw CommandError (message + code), which main
// prints as one line. Exit codes are documented in the README.
#pragma once

#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace lasercam::app {

namespace exit_code {
inline constexpr int kOk = 0;
inline constexpr int kFailure = 1;        // the work could not be done (see the message)
inline constexpr int kUsage = 2;          // bad command line
inline constexpr int kBadInput = 3;       // an input file is missing, unreadable or malformed
inline constexpr int kPartial = 4;        // input damaged: what was valid was processed
inline constexpr int kCalibration = 5;    // calibration impossible: too few or degenerate targets
inline constexpr int kUncertain = 6;      // map written, but some poses are flagged (map.json)
}  // namespace exit_code

struct GlobalOptions {
  bool quiet = false;  // no progress bars, no summaries
};

class CommandError : public std::runtime_error {
 public:
  CommandError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  [[nodiscard]] int code() const { return code_; }

 private:
  int code_;
};

struct Command {
  std::string name;
  std::string help;
  std::function<void(CLI::App&)> add_options;
  std::function<int(const GlobalOptions&)> run;
};

std::vector<Command>& registry();

struct Registration {
  explicit Registration(Command c) { registry().push_back(std::move(c)); }
};

// A progress bar on stderr when it is a terminal and not --quiet; silent otherwise.
class Progress {
 public:
  Progress(std::string label, std::size_t total, const GlobalOptions& g);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void update(std::size_t done);
  void finish();

 private:
  std::string label_;
  std::size_t total_;
  bool enabled_;
  int last_percent_ = -1;
  bool finished_ = false;
};

// Wall-clock and CPU time (the process's user + system, every thread) per stage of a
// command, measured by the command (the stages themselves keep no clock): start("colour")
// ends the stage before it; stop() ends the last. A stage started twice adds up. For the
// command's JSON and its summary line; CPU over wall is how many cores a stage kept busy,
// and on a loaded machine the CPU time is the steadier figure.
class StageClock {
 public:
  StageClock();
  void start(const std::string& stage);
  void stop();
  struct Stage {
    std::string name;
    double seconds = 0.0;
    double cpu_seconds = 0.0;
  };
  [[nodiscard]] const std::vector<Stage>& stages() const { return stages_; }
  [[nodiscard]] double total_seconds() const;
  [[nodiscard]] double total_cpu_seconds() const;
  // "read 1.2 s, assembly 3.4 s, ..., total 9.9 s (CPU 15.2 s)"
  [[nodiscard]] std::string summary() const;

 private:
  std::vector<Stage> stages_;
  int current_ = -1;
  std::chrono::steady_clock::time_point since_;
  double cpu_since_ = 0.0;
};

// The process's peak resident set so far, in bytes, and its CPU time so far (user +
// system, every thread), in seconds (getrusage).
[[nodiscard]] double peak_rss_bytes();
[[nodiscard]] double cpu_seconds();

}  // namespace lasercam::app
