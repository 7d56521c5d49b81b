// lasercam: the workstation tool. Commands register themselves (commands.hpp).
#include <sys/resource.h>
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

StageClock::StageClock() : since_(std::chrono::steady_clock::now()), cpu_since_(cpu_seconds()) {}

void StageClock::start(const std::string& stage) {
  stop();
  int found = -1;
  for (std::size_t i = 0; i < stages_.size(); ++i)
    if (stages_[i].name == stage) found = static_cast<int>(i);
  if (found < 0) {
    stages_.push_back({stage, 0.0});
    found = static_cast<int>(stages_.size()) - 1;
  }
  current_ = found;
  since_ = std::chrono::steady_clock::now();
  cpu_since_ = cpu_seconds();
}

void StageClock::stop() {
  if (current_ < 0) return;
  const auto now = std::chrono::steady_clock::now();
  const double cpu = cpu_seconds();
  Stage& s = stages_[static_cast<std::size_t>(current_)];
  s.seconds += std::chrono::duration<double>(now - since_).count();
  s.cpu_seconds += cpu - cpu_since_;
  current_ = -1;
  since_ = now;
  cpu_since_ = cpu;
}

double StageClock::total_seconds() const {
  double t = 0.0;
  for (const auto& s : stages_) t += s.seconds;
  return t;
}

double StageClock::total_cpu_seconds() const {
  double t = 0.0;
  for (const auto& s : stages_) t += s.cpu_seconds;
  return t;
}

std::string StageClock::summary() const {
  std::string out;
  char buf[96];
  for (const auto& s : stages_) {
    std::snprintf(buf, sizeof buf, "%s %.1f s, ", s.name.c_str(), s.seconds);
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "total %.1f s (CPU %.1f s)", total_seconds(), total_cpu_seconds());
  return out + buf;
}

double peak_rss_bytes() {
  rusage ru{};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
  return static_cast<double>(ru.ru_maxrss) * 1024.0;  // Linux reports kilobytes
}

double cpu_seconds() {
  rusage ru{};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
  auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return sec(ru.ru_utime) + sec(ru.ru_stime);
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
