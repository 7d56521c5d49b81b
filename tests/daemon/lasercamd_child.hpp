// The real lasercamd binary as a child of a test: started with a configuration and its stderr
// in a log file, stopped and reaped with a deadline.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

namespace lasercamd_test {

// Forks and runs `bin --config config`, its stderr into `log`; `in_child` runs in the child
// before the exec (to set its environment). Returns the child's pid (< 0 if fork failed).
inline pid_t start_lasercamd(const std::string& bin, const std::filesystem::path& config,
                             const std::filesystem::path& log, const std::function<void()>& in_child = {}) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  if (in_child) in_child();
  std::freopen(log.c_str(), "w", stderr);
  ::execl(bin.c_str(), bin.c_str(), "--config", config.c_str(), static_cast<char*>(nullptr));
  std::_Exit(127);
}

// The exit status (128 + the signal when killed by one), or -1 (after SIGKILL) if the child
// is still running after `seconds`.
inline int wait_exit(pid_t pid, double seconds) {
  using Clock = std::chrono::steady_clock;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return -1;
}

}  // namespace lasercamd_test
