// lasercamd as systemd runs it, and its command line: the real binary started with
// NOTIFY_SOCKET and WATCHDOG_USEC pointing at a datagram socket of the test's own, no
// devices present (the daemon waits for them), LCM on memq:// (nothing leaves the process).
//  - READY=1 (with STATUS=) arrives, then WATCHDOG=1 more often than WATCHDOG_USEC, then on
//    SIGTERM STOPPING=1 and exit status 0;
//  - with the test hook LASERCAMD_TEST_STALL_ON_USR1_MS (docs/daemon.md), SIGUSR1 stalls
//    the main loop and the watchdog is missed: no WATCHDOG=1 for longer than WATCHDOG_USEC,
//    as systemd would see before killing the service;
//  - --log-level with an unknown level is a usage error (exit 2) naming the level.
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lasercamd_child.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kBin = LASERCAMD_BIN;

struct Datagram {
  double t_s;  // seconds since the daemon was started
  std::string text;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A scratch folder with a config: the simulator's (sim/lasercamd-sim.toml) with its device
// paths moved into the folder (where nothing is) and LCM on memq://.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(LASERCAM_BINARY_DIR) / "tests" / "daemon" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string cfg = slurp(fs::path(LASERCAM_SOURCE_DIR) / "sim" / "lasercamd-sim.toml");
  for (std::size_t at; (at = cfg.find("/run/lasercam-sim")) != std::string::npos;) {
    cfg.replace(at, std::strlen("/run/lasercam-sim"), dir.string());
  }
  const std::string url = "url = \"\"";
  const std::size_t at = cfg.find(url);
  if (at != std::string::npos) cfg.replace(at, url.size(), "url = \"memq://\"");
  std::ofstream(dir / "lasercamd.toml") << cfg;
  return dir;
}

class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    ok_ = fd_ >= 0 && path.string().size() < sizeof a.sun_path &&
          ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) ::close(fd_);
    ::unlink(path_.c_str());
  }
  [[nodiscard]] bool ok() const { return ok_; }
  // Everything that arrives within `seconds`, stamped against `t0`.
  void collect(double seconds, Clock::time_point t0, std::vector<Datagram>& out) const {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < end) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(std::max<long long>(left, 1))) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) continue;
      out.push_back({std::chrono::duration<double>(Clock::now() - t0).count(), std::string(buf, static_cast<std::size_t>(n))});
    }
  }

 private:
  fs::path path_;
  int fd_ = -1;
  bool ok_ = false;
};

// Starts lasercamd with the notify environment; returns its pid.
pid_t start_daemon(const fs::path& dir, const fs::path& sock, long long watchdog_usec, int stall_ms) {
  return lasercamd_test::start_lasercamd(kBin, dir / "lasercamd.toml", dir / "lasercamd.log", [&] {
    ::setenv("NOTIFY_SOCKET", sock.c_str(), 1);
    ::setenv("WATCHDOG_USEC", std::to_string(watchdog_usec).c_str(), 1);
    ::unsetenv("WATCHDOG_PID");
    if (stall_ms > 0) ::setenv("LASERCAMD_TEST_STALL_ON_USR1_MS", std::to_string(stall_ms).c_str(), 1);
  });
}

using lasercamd_test::wait_exit;

std::vector<double> times_of(const std::vector<Datagram>& d, const std::string& what) {
  std::vector<double> t;
  for (const auto& g : d) {
    if (g.text.find(what) != std::string::npos) t.push_back(g.t_s);
  }
  return t;
}

double longest_gap(const std::vector<double>& t) {
  double g = 0;
  for (std::size_t i = 1; i < t.size(); ++i) g = std::max(g, t[i] - t[i - 1]);
  return g;
}

TEST(LasercamdNotify, ReadyStatusWatchdogStoppingAndAStallMissesTheWatchdog) {
  if (!fs::exists(kBin)) GTEST_SKIP() << "lasercamd not built: " << kBin;
  const fs::path dir = scratch("notify");
  const NotifySocket sock(dir / "notify.sock");
  ASSERT_TRUE(sock.ok()) << "cannot bind " << (dir / "notify.sock");
  // WATCHDOG_USEC = 400 ms: the daemon owes a WATCHDOG=1 every 200 ms (half, as
  // systemd/lasercamd.service's WatchdogSec=5 gives 2.5 s); a stall of 1.5 s misses it.
  constexpr long long kWatchdogUs = 400'000;
  constexpr int kStallMs = 1500;
  const auto t0 = Clock::now();
  const pid_t pid = start_daemon(dir, dir / "notify.sock", kWatchdogUs, kStallMs);
  ASSERT_GT(pid, 0);
  std::vector<Datagram> got;
  sock.collect(2.0, t0, got);  // running normally
  const double stall_at = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_EQ(::kill(pid, SIGUSR1), 0);
  sock.collect(3.0, t0, got);  // the stall, then running again
  const double term_at = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  sock.collect(0.5, t0, got);
  const int status = wait_exit(pid, 2.0);
  sock.collect(0.1, t0, got);
  for (const auto& g : got) std::printf("%7.3f s  %s\n", g.t_s, g.text.c_str());
  std::printf("SIGUSR1 at %.3f s, SIGTERM at %.3f s; log:\n%s", stall_at, term_at,
              slurp(dir / "lasercamd.log").c_str());
  EXPECT_EQ(status, 0) << "clean stop";

  ASSERT_FALSE(got.empty()) << "no notification at all";
  // READY=1 first, with a STATUS= line.
  EXPECT_NE(got.front().text.find("READY=1"), std::string::npos) << got.front().text;
  EXPECT_NE(got.front().text.find("STATUS="), std::string::npos) << got.front().text;
  EXPECT_EQ(times_of(got, "READY=1").size(), 1u);
  // WATCHDOG=1 before the stall: never a gap of WATCHDOG_USEC (systemd's limit).
  std::vector<double> wd_before, wd_after;
  for (double t : times_of(got, "WATCHDOG=1")) {
    if (t < stall_at) wd_before.push_back(t);
    else if (t > stall_at + kStallMs / 1000.0 + 0.1 && t < term_at) wd_after.push_back(t);
  }
  ASSERT_GE(wd_before.size(), 5u) << "WATCHDOG=1 every 200 ms expected over 2 s";
  EXPECT_LT(longest_gap(wd_before), kWatchdogUs / 1e6);
  EXPECT_LT(wd_before.front(), kWatchdogUs / 1e6);
  // The stall: no WATCHDOG=1 from just before SIGUSR1 until at least 1.5 s later, longer
  // than WATCHDOG_USEC (the watchdog is missed), then they come again.
  std::vector<double> wd_all = times_of(got, "WATCHDOG=1");
  double gap_over_stall = 0;
  for (std::size_t i = 1; i < wd_all.size(); ++i) {
    if (wd_all[i - 1] <= stall_at + 0.05 && wd_all[i] > stall_at) gap_over_stall = wd_all[i] - wd_all[i - 1];
  }
  std::printf("longest WATCHDOG=1 gap before the stall %.3f s, over the stall %.3f s\n",
              longest_gap(wd_before), gap_over_stall);
  EXPECT_GT(gap_over_stall, kWatchdogUs / 1e6);
  EXPECT_GE(gap_over_stall, kStallMs / 1000.0 - 0.05);
  ASSERT_GE(wd_after.size(), 3u) << "WATCHDOG=1 did not resume after the stall";
  EXPECT_LT(longest_gap(wd_after), kWatchdogUs / 1e6);
  // STOPPING=1 after SIGTERM, and nothing after it but nothing missing before it.
  const auto stopping = times_of(got, "STOPPING=1");
  ASSERT_EQ(stopping.size(), 1u);
  EXPECT_GT(stopping.front(), term_at);
  EXPECT_EQ(got.back().text.find("STOPPING=1"), 0u) << "STOPPING=1 is the last message";
}

TEST(LasercamdNotify, WithoutTheHookSigusr1IsNotHandled) {
  // The stall hook is for tests only: without its variable the daemon does not take
  // SIGUSR1 (its default action, termination, applies as before the hook existed).
  if (!fs::exists(kBin)) GTEST_SKIP() << "lasercamd not built: " << kBin;
  const fs::path dir = scratch("nohook");
  const NotifySocket sock(dir / "notify.sock");
  ASSERT_TRUE(sock.ok());
  const auto t0 = Clock::now();
  const pid_t pid = start_daemon(dir, dir / "notify.sock", 400'000, 0);
  std::vector<Datagram> got;
  sock.collect(0.5, t0, got);
  ASSERT_FALSE(times_of(got, "READY=1").empty());
  ::kill(pid, SIGUSR1);
  EXPECT_EQ(wait_exit(pid, 2.0), 128 + SIGUSR1);
}

int run(const std::string& args, const fs::path& err) {
  const std::string cmd = kBin + " " + args + " >/dev/null 2>" + err.string();
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(LasercamdCommandLine, UnknownLogLevelIsAUsageError) {
  if (!fs::exists(kBin)) GTEST_SKIP() << "lasercamd not built: " << kBin;
  const fs::path dir = scratch("cli");
  const fs::path err = dir / "stderr.txt";
  const std::string cfg = (dir / "lasercamd.toml").string();
  // Unknown level: exit 2 before anything else happens, and the message names it and the
  // accepted levels.
  EXPECT_EQ(run("--log-level verbose --config " + cfg, err), 2);
  const std::string msg = slurp(err);
  EXPECT_NE(msg.find("unknown log level 'verbose'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("error, warning, notice, info or debug"), std::string::npos) << msg;
  EXPECT_EQ(run("--check-config " + cfg + " --log-level INFO", err), 2) << "levels are lower case";
  EXPECT_EQ(run("--log-level", err), 2) << "a missing level";
  // Every documented level is accepted.
  for (const char* level : {"error", "warning", "notice", "info", "debug"}) {
    EXPECT_EQ(run("--log-level " + std::string(level) + " --check-config " + cfg, err), 0) << level;
  }
}

}  // namespace
