#include "daemon.hpp"

#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include "camera_device.hpp"
#include "log.hpp"
#include "sd_notify.hpp"
#include "serial_device.hpp"
#include "serial_protocols.hpp"
#include "socket_camera.hpp"
#include "lasercam/unique_fd.hpp"

namespace lasercamd {
namespace {

std::int64_t to_us(double s) { return static_cast<std::int64_t>(s * 1e6); }

timespec to_timespec(std::int64_t us) {
  return {static_cast<time_t>(us / 1'000'000), static_cast<long>((us % 1'000'000) * 1000)};
}

}  // namespace

Daemon::Daemon(const DaemonConfig& cfg, Publisher& pub)
    : cfg_(cfg), pub_(pub), sweeps_(cfg.sweep, clock_, *this, *this) {
  status_.sick_state.reserve(32);
  rig_ = lasercam::rig_message(cfg.rig);
  started_us_ = lasercam::monotonic_us();
}

void Daemon::add_configured_devices() {
  const Backoff backoff(to_us(cfg_.reopen_min_s), to_us(cfg_.reopen_max_s));
  auto sick = std::make_unique<SerialDevice>("sick", cfg_.sick_device, cfg_.sick.baud, backoff);
  sick->set_protocol(std::make_unique<SickProtocol>(cfg_.sick, *sick, sweeps_));
  add(std::move(sick));

  auto pc = std::make_unique<SerialDevice>("powercube", cfg_.powercube_device, cfg_.powercube_baud, backoff);
  auto tilt = std::make_unique<PowerCubeProtocol>(cfg_.powercube, *pc, sweeps_);
  tilt_ = tilt.get();
  pc->set_protocol(std::move(tilt));
  add(std::move(pc));

  std::unique_ptr<CameraSource> source;
  if (!cfg_.camera.device.empty()) {
    if (auto cam = make_camera(cfg_.camera)) {
      source = std::move(*cam);
    } else {
      log::error(cam.error().message);
    }
  }
  add(std::make_unique<CameraDevice>(std::move(source), cfg_.camera.jpeg_quality, backoff, clock_,
                                     sweeps_, pub_));
}

Device& Daemon::add(std::unique_ptr<Device> device) {
  device->set_error_sink(&last_error_);
  devices_.push_back(std::move(device));
  return *devices_.back();
}

void Daemon::publish_scan(const lasercam::laser_scan_t& m) {
  pub_.publish(channel::kLaserScan, m);
  scan_rate_.add(m.utime);
}

void Daemon::publish_tilt(const lasercam::tilt_state_t& m) {
  pub_.publish(channel::kTiltState, m);
  tilt_rate_.add(m.utime);
}

void Daemon::publish_sweep(const lasercam::sweep_t& m) {
  pub_.publish(channel::kSweep, m);
  log::info("sweep ", std::to_string(m.sweep_id), ": ", std::to_string(m.nscans), " scans");
}

void Daemon::run_due(std::int64_t now) {
  // A device's tick can make another due at once (the sweep controller asks the tilt unit for
  // a move, which it then sends): a few passes, never a spin.
  for (int pass = 0; pass < 4; ++pass) {
    for (auto& d : devices_) {
      if (d->next_welcome_us() <= now) d->on_tick(now);
    }
    sweeps_.tick(now);
    if (now >= next_status_us_) {
      publish_status(now);
      next_status_us_ = now + to_us(cfg_.status_period_s);
    }
    const bool again = std::any_of(devices_.begin(), devices_.end(),
                                   [&](const auto& d) { return d->next_deadline_us() <= now; });
    if (!again) break;
  }
}

std::int64_t Daemon::next_deadline_us() const {
  std::int64_t t = std::min(sweeps_.next_due_us(), next_status_us_);
  for (const auto& d : devices_) t = std::min(t, d->next_deadline_us());
  return t;
}

bool Daemon::state_changed() {
  bool changed = last_codes_.size() != devices_.size();
  last_codes_.resize(devices_.size(), 0);
  for (std::size_t i = 0; i < devices_.size(); ++i) {
    const std::uint32_t code = devices_[i]->state().code;
    if (code != last_codes_[i]) changed = true;
    last_codes_[i] = code;
  }
  return changed;
}

std::string Daemon::summary() const {
  std::string s;
  for (const auto& d : devices_) {
    if (!s.empty()) s += ", ";
    s.append(d->role()).append(" ").append(d->state().name);
  }
  return s;
}

void Daemon::publish_status(std::int64_t now) {
  const double period = std::max(1e-3, static_cast<double>(now - last_status_us_) / 1e6);
  status_.utime = clock_.from_monotonic_us(now);
  status_.uptime_s = (now - started_us_) / 1'000'000;
  status_.scans_published = sweeps_.scans_published();
  status_.sweeps = sweeps_.sweeps_closed();
  status_.scan_rate_hz = static_cast<float>(scan_rate_.period(period));
  status_.tilt_rate_hz = static_cast<float>(tilt_rate_.period(period));
  for (auto& d : devices_) d->fill_status(status_);
  status_.last_error = last_error_;
  pub_.publish(channel::kStatus, status_);
  rig_.utime = status_.utime;
  pub_.publish(channel::kRig, rig_);
  last_status_us_ = now;
}

void Daemon::shutdown() {
  for (auto& d : devices_) d->shutdown();
  publish_status(lasercam::monotonic_us());
  log::notice("stopped: ", std::to_string(sweeps_.scans_published()), " scans, ",
              std::to_string(sweeps_.tilt_published()), " tilt readings, ",
              std::to_string(status_.frames_published), " images, ",
              std::to_string(sweeps_.sweeps_closed()), " sweeps published");
}

int Daemon::run(const RunOptions& options) {
  lasercam::UniqueFd sigfd;
  if (options.handle_signals) {
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    if (options.stall_on_sigusr1_us > 0) sigaddset(&mask, SIGUSR1);
    if (::sigprocmask(SIG_BLOCK, &mask, nullptr) != 0) {
      log::error("sigprocmask: ", std::strerror(errno));
      return 1;
    }
    sigfd.reset(::signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC));
    if (!sigfd) {
      log::error("signalfd: ", std::strerror(errno));
      return 1;
    }
  }
  ::signal(SIGPIPE, SIG_IGN);

  // WATCHDOG=1 only when systemd asked for it (WATCHDOG_USEC): no wake-up otherwise.
  Notifier notifier;
  const std::int64_t wd_us = notifier.watchdog_interval_us();
  std::int64_t next_wd = wd_us > 0 ? 0 : kNever;
  const std::int64_t until = options.run_until_us > 0 ? options.run_until_us : kNever;
  run_due(lasercam::monotonic_us());
  notifier.send("READY=1\nSTATUS=waiting for devices");
  log::notice("lasercamd running (", std::to_string(getpid()), ")");
  fds_.resize(devices_.size() + 1);

  for (;;) {
    std::int64_t now = lasercam::monotonic_us();
    if (now >= until) break;
    if (now >= next_wd) {
      notifier.send("WATCHDOG=1");
      next_wd = now + wd_us;
    }
    if (state_changed()) {
      const std::string s = summary();
      log::info(s);
      if (notifier.enabled()) notifier.send("STATUS=" + s);
    }
    fds_[0] = {sigfd.get(), POLLIN, 0};
    for (std::size_t i = 0; i < devices_.size(); ++i) fds_[i + 1] = {devices_[i]->poll_fd(now), POLLIN, 0};
    const std::int64_t deadline = std::min({next_deadline_us(), next_wd, until});
    const timespec ts = to_timespec(std::max<std::int64_t>(0, deadline - now));
    const int r = ::ppoll(fds_.data(), fds_.size(), deadline == kNever ? nullptr : &ts, nullptr);
    ++wakeups_;
    if (r < 0 && errno != EINTR) {
      log::error("poll: ", std::strerror(errno));
      break;
    }
    if (fds_[0].revents & POLLIN) {
      signalfd_siginfo si{};
      if (::read(sigfd.get(), &si, sizeof si) == sizeof si) {
        if (si.ssi_signo == SIGUSR1 && options.stall_on_sigusr1_us > 0) {
          log::warning("SIGUSR1 (test hook): stalling the main loop for ",
                       std::to_string(options.stall_on_sigusr1_us / 1000), " ms");
          timespec stall = to_timespec(options.stall_on_sigusr1_us);
          while (::nanosleep(&stall, &stall) != 0 && errno == EINTR) {
          }
          continue;
        }
        log::notice("signal ", std::to_string(si.ssi_signo), ": stopping");
        break;
      }
    }
    now = lasercam::monotonic_us();
    for (std::size_t i = 0; i < devices_.size(); ++i) {
      const short ev = fds_[i + 1].revents;
      if (ev & POLLNVAL) {
        devices_[i]->lost("fd no longer valid", now);
      } else if (ev & (POLLIN | POLLHUP | POLLERR)) {
        devices_[i]->on_readable(now);
      }
    }
    run_due(lasercam::monotonic_us());
  }
  notifier.send("STOPPING=1");
  shutdown();
  return 0;
}

int run_daemon(const DaemonConfig& cfg, const RunOptions& options) {
  auto pub = Publisher::create(cfg.lcm_url);
  if (!pub) {
    log::error(pub.error().message);
    return 1;
  }
  auto daemon = std::make_unique<Daemon>(cfg, *pub);
  daemon->add_configured_devices();
  return daemon->run(options);
}

}  // namespace lasercamd
