// lasercam: the workstation tool. Commands register themselves (commands.hpp).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>

#include "commands.hpp"

namespace lasercam::app {

std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

Progress::Progress(std::string label, std::size_t total, const GlobalOptions& g)
    : label_(std::move(label)), total_(total), enabled_(!g.quiet && isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() { finish(); }

void Progress::update(std::size_t done) {
  if (!enabled_ || total_ == 0) return;
  const int percent = static_cast<int>(100 * std::min(done, total_) / total_);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  const int width = 30;
  const int filled = percent * width / 100;
  std::fprintf(stderr, "\r%s [%.*s%*s] %3d%%", label_.c_str(), filled,
               "##############################", width - filled, "", percent);
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  if (last_percent_ >= 0) std::fprintf(stderr, "\n");
}

}  // namespace lasercam::app

int main(int argc, char** argv) {
  using namespace lasercam::app;
  CLI::App app{"lasercam: tilting-laser and camera logs to calibrated, coloured 3D maps"};
  app.require_subcommand(1);
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "No progress bars or summaries");
  app.set_version_flag("--version", "lasercam 0.1.0");

  auto& commands = registry();
  std::sort(commands.begin(), commands.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, const Command*>> subs;
  for (const Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    sub->add_flag("-q,--quiet", global.quiet, "No progress bars or summaries");
    c.add_options(*sub);
    subs.emplace_back(sub, &c);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? exit_code::kOk : exit_code::kUsage;
  }

  for (const auto& [sub, cmd] : subs) {
    if (!sub->parsed()) continue;
    try {
      return cmd->run(global);
    } catch (const CommandError& e) {
      std::cerr << "lasercam " << cmd->name << ": " << e.what() << "\n";
      return e.code();
    } catch (const std::exception& e) {
      std::cerr << "lasercam " << cmd->name << ": " << e.what() << "\n";
      return exit_code::kFailure;
    }
  }
  return exit_code::kUsage;
}
