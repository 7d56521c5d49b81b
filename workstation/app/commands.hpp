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

}  // namespace lasercam::app
