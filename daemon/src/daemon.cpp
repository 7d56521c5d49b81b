#include "daemon.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <optional>

#include "jpeg_encoder.hpp"
#include "lasercam/clock.hpp"
#include "lasercam/rig_t.hpp"
#include "lasercam/status_t.hpp"
#include "log.hpp"
#include "publisher.hpp"
#include "sd_notify.hpp"
#include "serial_port.hpp"
#include "socket_camera.hpp"

namespace lasercamd {
namespace {

// Driver timers, sweep planning, status. The tilt unit's polls and moves, which need finer
// timing, wake the loop at their own times (PowerCubeDriver::next_due_us).
constexpr std::int64_t kTickUs = 20'000;

// A serial device that comes and goes: opened when present, reopened with backoff.
class SerialDevice final : public Link {
 public:
  SerialDevice(std::string name, std::string path, int baud, double min_s, double max_s)
      : name_(std::move(name)), path_(std::move(path)), baud_(baud),
        min_us_(static_cast<std::int64_t>(min_s * 1e6)), max_us_(static_cast<std::int64_t>(max_s * 1e6)),
        backoff_us_(min_us_) {}

  // Tries to open when due; true when it just opened.
  bool maybe_open(std::int64_t now_us) {
    if (port_.is_open() || now_us < next_open_us_) return false;
    auto p = SerialPort::open(path_, baud_);
    if (!p) {
      if (p.error().message != last_open_error_) {
        log::warning(name_, ": ", p.error().message, " (retrying)");
        last_open_error_ = p.error().message;
      }
      next_open_us_ = now_us + backoff_us_;
      backoff_us_ = std::min(backoff_us_ * 2, max_us_);
      return false;
    }
    port_ = std::move(*p);
    last_open_error_.clear();
    backoff_us_ = min_us_;
    failed_ = false;
    log::info(name_, ": opened ", path_);
    return true;
  }
  void close_after_error(const std::string& why, std::int64_t now_us) {
    log::warning(name_, ": ", why, "; closing, reopening");
    port_.close();
    ++reconnects_;
    last_error_ = why;
    next_open_us_ = now_us + min_us_;
  }
  void write(std::span<const std::uint8_t> bytes) override {
    if (!port_.is_open() || failed_) return;
    if (auto r = port_.write(bytes); !r) {
      failed_ = true;
      last_error_ = r.error().message;
    }
  }
  void set_baud(int baud) override {
    if (!port_.is_open() || failed_) return;
    if (baud == port_.baud()) return;
    if (auto r = port_.set_baud(baud); !r) {
      failed_ = true;
      last_error_ = r.error().message;
    }
  }
  SerialPort& port() { return port_; }
  [[nodiscard]] bool failed() const { return failed_; }
  [[nodiscard]] std::int64_t reconnects() const { return reconnects_; }
  [[nodiscard]] int open_baud() const { return baud_; }
  [[nodiscard]] const std::string& last_error() const { return last_error_; }

 private:
  std::string name_, path_;
  int baud_;
  std::int64_t min_us_, max_us_, backoff_us_;
  std::int64_t next_open_us_ = 0;
  SerialPort port_;
  bool failed_ = false;
  std::int64_t reconnects_ = 0;
  std::string last_open_error_;
  std::string last_error_;
};

// Everything the loop owns, wired together.
class Daemon final : public SickListener, public TiltListener, public SweepSink, public TiltCommand {
 public:
  Daemon(const DaemonConfig& cfg, Publisher& pub)
      : cfg_(cfg), pub_(pub),
        sick_dev_("sick", cfg.sick_device, cfg.sick.baud, cfg.reopen_min_s, cfg.reopen_max_s),
        pc_dev_("powercube", cfg.powercube_device, cfg.powercube_baud, cfg.reopen_min_s, cfg.reopen_max_s),
        sick_(cfg.sick, sick_dev_, *this),
        pc_(cfg.powercube, pc_dev_, *this),
        sweeps_(cfg.sweep, clock_, *this, *this) {
    status_.sick_state.reserve(32);
    image_.data.reserve(512 * 1024);
    const auto m = lasercam::transform_to_row_major(cfg.rig.T_arm_laser);
    std::copy(m.begin(), m.end(), rig_.T_arm_laser);
    for (int i = 0; i < 3; ++i) rig_.tilt_axis[i] = cfg.rig.tilt_axis[i];
    rig_.fov_deg = static_cast<std::int16_t>(cfg.rig.fov_deg);
    rig_.resolution_cdeg = static_cast<std::int16_t>(cfg.rig.resolution_cdeg);
    rig_.measuring_mode = static_cast<std::int8_t>(cfg.rig.measuring_mode);
    rig_.units_mm = cfg.rig.units_mm ? 1 : 0;
    rig_.tilt_min_rad = static_cast<float>(cfg.rig.tilt_min_rad);
    rig_.tilt_max_rad = static_cast<float>(cfg.rig.tilt_max_rad);
    rig_.laser_model = cfg.rig.laser_model;
    rig_.encoder_offset_rad = static_cast<float>(cfg.rig.encoder_offset_rad);
    rig_.backlash_rad = static_cast<float>(cfg.rig.backlash_rad);
    if (!cfg.camera.device.empty()) {
      auto cam = make_camera(cfg.camera);
      if (cam) {
        camera_ = std::move(*cam);
      } else {
        log::error(cam.error().message);
      }
    }
    started_us_ = lasercam::monotonic_us();
  }

  // SickListener
  void on_scan(const lasercam::sick::Scan& scan, const ScanTiming& timing) override {
    sweeps_.on_scan(scan, timing, now_us_);
  }
  // TiltListener
  void on_tilt(const TiltReading& r) override { sweeps_.on_tilt(r, now_us_); }
  void on_tilt_fault() override { sweeps_.on_tilt_fault(now_us_); }
  // SweepSink
  void publish_scan(const lasercam::laser_scan_t& m) override {
    pub_.publish(channel::kLaserScan, m);
    ++scans_in_period_;
  }
  void publish_tilt(const lasercam::tilt_state_t& m) override {
    pub_.publish(channel::kTiltState, m);
    ++tilt_in_period_;
  }
  void publish_sweep(const lasercam::sweep_t& m) override {
    pub_.publish(channel::kSweep, m);
    log::info("sweep ", std::to_string(m.sweep_id), ": ", std::to_string(m.nscans), " scans");
  }
  // TiltCommand
  [[nodiscard]] bool tilt_ready() const override { return pc_.ready(); }
  void tilt_move_to(float target) override { pc_.move_to(target); }

  void tick(std::int64_t now) {
    now_us_ = now;
    if (sick_dev_.maybe_open(now)) sick_.start(now, sick_dev_.open_baud());
    if (pc_dev_.maybe_open(now)) pc_.start(now);
    sick_.tick(now);
    sweeps_.tick(now);
    pc_.tick(now);
    check_failed(now);
    camera_tick(now);
    if (now >= next_status_us_) {
      publish_status(now);
      next_status_us_ = now + static_cast<std::int64_t>(cfg_.status_period_s * 1e6);
    }
  }

  void on_sick_readable(std::int64_t now) {
    drain(sick_dev_, now, true);
    // The rest of a telegram still to come (a pty, a UART's FIFO or a USB adapter delivers a
    // few bytes at a time): do not wake for each; look again shortly before it can be
    // complete, so that its end is still seen on time (the margin covers the kernel's timer
    // slack and our own latency). Bytes that come late only make the next look early.
    sick_hold_until_us_ = hold_until(sick_.tx_time_us(sick_.bytes_missing()));
  }
  // Until when to leave a port unread whose frame needs `rest_us` more to arrive: 0 (read
  // on the next byte) when that is too short to be worth a wake-up saved.
  static std::int64_t hold_until(std::int64_t rest_us) {
    constexpr std::int64_t kMarginUs = 500;
    return rest_us > 2 * kMarginUs ? lasercam::monotonic_us() + rest_us - kMarginUs : 0;
  }
  [[nodiscard]] std::int64_t sick_hold_until_us() const { return sick_hold_until_us_; }
  void on_pc_readable(std::int64_t now) {
    drain(pc_dev_, now, false);
    // The same for a poll's reply, which comes a byte at a time at 9600-38400 baud.
    const int baud = pc_dev_.port().is_open() ? pc_dev_.port().baud() : 0;
    const auto missing = static_cast<std::int64_t>(pc_.poll_reply_bytes_missing());
    pc_hold_until_us_ = baud > 0 ? hold_until(missing * 10'000'000 / baud) : 0;
  }
  [[nodiscard]] std::int64_t pc_hold_until_us() const { return pc_hold_until_us_; }
  [[nodiscard]] std::int64_t pc_due_us() const { return pc_.next_due_us(); }
  void pc_tick(std::int64_t now) {
    now_us_ = now;
    pc_.tick(now);
  }

  void on_camera_readable(std::int64_t now) {
    now_us_ = now;
    auto r = camera_->read();
    if (!r) {
      camera_lost(r.error().message, now);
      return;
    }
    if (!*r) return;
    const CameraFrame& f = **r;
    ++frames_captured_;
    last_frame_us_ = now;
    camera_stalled_ = false;
    if (have_seq_ && f.sequence > last_seq_ + 1) frame_drops_ += f.sequence - last_seq_ - 1;
    have_seq_ = true;
    last_seq_ = f.sequence;
    const auto use = sweeps_.offer_frame(f.exposure_start_mono_us, f.exposure_us);
    if (!use) return;
    std::span<const std::uint8_t> jpeg = f.data;
    if (f.fourcc == fourcc('Y', 'U', 'Y', 'V')) {
      if (!encoder_ || encoder_->width() != f.width || encoder_->height() != f.height) {
        auto e = JpegEncoder::create(f.width, f.height, cfg_.camera.jpeg_quality);
        if (!e) {
          last_error_ = e.error().message;
          return;
        }
        encoder_ = std::move(*e);
      }
      auto enc = encoder_->encode_yuyv(f.data);
      if (!enc) {
        last_error_ = enc.error().message;
        return;
      }
      jpeg = *enc;
    } else if (f.fourcc != fourcc('M', 'J', 'P', 'G')) {
      last_error_ = "camera: unsupported pixel format";
      return;
    }
    image_.utime = clock_.from_monotonic_us(f.exposure_start_mono_us + f.exposure_us / 2);
    image_.seq = images_published_++;
    image_.exposure_us = f.exposure_us;
    image_.width = f.width;
    image_.height = f.height;
    image_.pixelformat = static_cast<std::int32_t>(fourcc('M', 'J', 'P', 'G'));
    image_.sweep_id = use->sweep_id;
    image_.tilt_rad = use->tilt_rad;
    image_.data.assign(jpeg.begin(), jpeg.end());
    image_.size = static_cast<std::int32_t>(image_.data.size());
    pub_.publish(channel::kCameraImage, image_);
    sweeps_.frame_used(image_.utime);
  }

  void shutdown() {
    if (sick_dev_.port().is_open()) sick_.send_stop_stream();
    if (pc_dev_.port().is_open()) pc_.send_halt();
    publish_status(lasercam::monotonic_us());
    log::notice("stopped: ", std::to_string(sweeps_.scans_published()), " scans, ",
                std::to_string(sweeps_.tilt_published()), " tilt readings, ",
                std::to_string(images_published_), " images, ",
                std::to_string(sweeps_.sweeps_closed()), " sweeps published");
  }

  int sick_fd() { return sick_dev_.port().is_open() ? sick_dev_.port().fd() : -1; }
  int pc_fd() { return pc_dev_.port().is_open() ? pc_dev_.port().fd() : -1; }
  int camera_fd() { return camera_ ? camera_->fd() : -1; }
  // Changes whenever summary() would (compared every tick without building strings).
  [[nodiscard]] std::uint64_t state_key() const {
    const char* cam = camera_state().data();
    return (static_cast<std::uint64_t>(sick_.state()) << 56) ^
           (reinterpret_cast<std::uintptr_t>(pc_.state_name()) << 8) ^
           reinterpret_cast<std::uintptr_t>(cam);
  }
  [[nodiscard]] std::string summary() const {
    return std::string("sick ") + SickDriver::state_name(sick_.state()) + ", tilt " + pc_.state_name() +
           ", camera " + std::string(camera_state());
  }

 private:
  void drain(SerialDevice& dev, std::int64_t now, bool is_sick) {
    for (int guard = 0; guard < 64 && dev.port().is_open(); ++guard) {
      auto n = dev.port().read(buf_);
      if (!n) {
        lost(dev, n.error().message, now, is_sick);
        return;
      }
      if (*n == 0) return;
      now = lasercam::monotonic_us();  // as close to the read as possible
      now_us_ = now;
      if (is_sick) {
        sick_.on_bytes({buf_.data(), *n}, now);
      } else {
        pc_.on_bytes({buf_.data(), *n}, now);
      }
      if (*n < buf_.size()) return;
    }
  }
  void lost(SerialDevice& dev, const std::string& why, std::int64_t now, bool is_sick) {
    dev.close_after_error(why, now);
    last_error_ = why;
    if (is_sick) {
      sick_.stop();
    } else {
      pc_.stop();
    }
  }
  void check_failed(std::int64_t now) {
    if (sick_dev_.failed() && sick_dev_.port().is_open()) lost(sick_dev_, sick_dev_.last_error(), now, true);
    if (pc_dev_.failed() && pc_dev_.port().is_open()) lost(pc_dev_, pc_dev_.last_error(), now, false);
  }
  void camera_lost(const std::string& why, std::int64_t now) {
    log::warning("camera: ", why, "; reconnecting");
    last_error_ = why;
    camera_->close();
    camera_open_ = false;
    ++camera_reconnects_;
    camera_next_open_us_ = now + static_cast<std::int64_t>(cfg_.reopen_min_s * 1e6);
  }
  void camera_tick(std::int64_t now) {
    if (!camera_) return;
    if (!camera_open_ && now >= camera_next_open_us_) {
      if (auto r = camera_->open(); r) {
        camera_open_ = true;
        last_frame_us_ = now;
        have_seq_ = false;
        log::info("camera: opened ", camera_->describe());
      } else {
        if (r.error().message != camera_open_error_) log::warning(r.error().message, " (retrying)");
        camera_open_error_ = r.error().message;
        camera_next_open_us_ = now + static_cast<std::int64_t>(cfg_.reopen_max_s * 1e6);
      }
    }
    // A camera that stops delivering for a second (ten frames at 10 fps) is stalled.
    if (camera_open_ && !camera_stalled_ && now - last_frame_us_ > 1'000'000) {
      camera_stalled_ = true;
      ++frame_drops_;
      last_error_ = "camera: no frame for 1 s";
    }
  }
  [[nodiscard]] std::string_view camera_state() const {
    if (!camera_) return "none";
    if (!camera_open_) return "absent";
    return camera_stalled_ ? "stalled" : "streaming";
  }
  void publish_status(std::int64_t now) {
    const double period = std::max(1e-3, (now - last_status_us_) / 1e6);
    status_.utime = clock_.from_monotonic_us(now);
    status_.uptime_s = (now - started_us_) / 1'000'000;
    status_.sick_state = SickDriver::state_name(sick_.state());
    status_.tilt_state = pc_.state_name();
    status_.camera_state = std::string(camera_state());
    status_.sick_baud = sick_dev_.port().is_open() ? sick_.baud() : 0;
    status_.scans_published = sweeps_.scans_published();
    const auto& fc = sick_.framer_counters();
    status_.crc_errors = static_cast<std::int64_t>(fc.crc_errors);
    status_.resyncs = static_cast<std::int64_t>(fc.resyncs);
    status_.naks = static_cast<std::int64_t>(sick_.counters().naks);
    status_.sick_reinits = static_cast<std::int64_t>(sick_.counters().reinits);
    status_.sick_reconnects = sick_dev_.reconnects();
    status_.tilt_readings = static_cast<std::int64_t>(pc_.counters().readings);
    status_.tilt_errors = static_cast<std::int64_t>(pc_.counters().errors);
    status_.tilt_recoveries = static_cast<std::int64_t>(pc_.counters().recoveries);
    status_.tilt_reconnects = pc_dev_.reconnects();
    status_.tilt_timeouts = static_cast<std::int64_t>(pc_.counters().timeouts);
    status_.frames_captured = frames_captured_;
    status_.frames_published = images_published_;
    status_.frame_drops = frame_drops_;
    status_.camera_reconnects = camera_reconnects_;
    status_.sweeps = sweeps_.sweeps_closed();
    status_.eeprom_writes = static_cast<std::int64_t>(sick_.counters().eeprom_writes);
    status_.scan_rate_hz = static_cast<float>(scans_in_period_ / period);
    status_.tilt_rate_hz = static_cast<float>(tilt_in_period_ / period);
    status_.telegram_latency_us = sick_.last_latency_us();
    if (!sick_.last_error().empty() && sick_.last_error() != last_sick_error_) {
      last_sick_error_ = sick_.last_error();
      last_error_ = "sick: " + last_sick_error_;
      log::warning(last_error_);
    }
    if (!pc_.last_error().empty() && pc_.last_error() != last_pc_error_) {
      last_pc_error_ = pc_.last_error();
      last_error_ = "tilt: " + last_pc_error_;
      log::warning(last_error_);
    }
    status_.last_error = last_error_;
    pub_.publish(channel::kStatus, status_);
    rig_.utime = status_.utime;
    pub_.publish(channel::kRig, rig_);
    scans_in_period_ = 0;
    tilt_in_period_ = 0;
    last_status_us_ = now;
  }

  const DaemonConfig& cfg_;
  Publisher& pub_;
  lasercam::DaemonClock clock_;
  SerialDevice sick_dev_;
  SerialDevice pc_dev_;
  SickDriver sick_;
  PowerCubeDriver pc_;
  SweepController sweeps_;
  std::unique_ptr<CameraSource> camera_;
  std::optional<JpegEncoder> encoder_;
  bool camera_open_ = false;
  bool camera_stalled_ = false;
  std::int64_t camera_next_open_us_ = 0;
  std::string camera_open_error_;
  std::int64_t last_frame_us_ = 0;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
  std::int64_t frames_captured_ = 0;
  std::int64_t images_published_ = 0;
  std::int64_t frame_drops_ = 0;
  std::int64_t camera_reconnects_ = 0;
  std::array<std::uint8_t, 4096> buf_{};
  std::int64_t now_us_ = 0;
  std::int64_t sick_hold_until_us_ = 0;
  std::int64_t pc_hold_until_us_ = 0;
  std::int64_t started_us_ = 0;
  std::int64_t next_status_us_ = 0;
  std::int64_t last_status_us_ = 0;
  std::int64_t scans_in_period_ = 0;
  std::int64_t tilt_in_period_ = 0;
  std::string last_error_;
  std::string last_sick_error_;
  std::string last_pc_error_;
  lasercam::status_t status_;
  lasercam::rig_t rig_;
  lasercam::image_t image_;
};

}  // namespace

int run_daemon(const DaemonConfig& cfg, const RunOptions& options) {
  auto pub = Publisher::create(cfg.lcm_url);
  if (!pub) {
    log::error(pub.error().message);
    return 1;
  }
  UniqueFd sigfd;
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
  UniqueFd timer(::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC));
  if (!timer) {
    log::error("timerfd_create: ", std::strerror(errno));
    return 1;
  }
  itimerspec its{};
  its.it_interval.tv_nsec = kTickUs * 1000;
  its.it_value.tv_nsec = kTickUs * 1000;
  ::timerfd_settime(timer.get(), 0, &its, nullptr);

  auto daemon = std::make_unique<Daemon>(cfg, *pub);
  Notifier notifier;
  const std::int64_t wd_us = notifier.watchdog_interval_us();
  std::int64_t next_wd = 0;
  daemon->tick(lasercam::monotonic_us());
  notifier.send("READY=1\nSTATUS=waiting for devices");
  log::notice("lasercamd running (", std::to_string(getpid()), ")");
  std::uint64_t last_key = ~0ull;

  for (;;) {
    if (options.stop_flag && options.stop_flag->load()) break;
    std::array<pollfd, 5> fds{};
    const std::int64_t before = lasercam::monotonic_us();
    const std::int64_t sick_hold = daemon->sick_hold_until_us(), pc_hold = daemon->pc_hold_until_us();
    const bool sick_held = sick_hold > before, pc_held = pc_hold > before;
    fds[0] = {sigfd.get(), POLLIN, 0};
    fds[1] = {timer.get(), POLLIN, 0};
    fds[2] = {sick_held ? -1 : daemon->sick_fd(), POLLIN, 0};
    fds[3] = {pc_held ? -1 : daemon->pc_fd(), POLLIN, 0};
    fds[4] = {daemon->camera_fd(), POLLIN, 0};
    std::int64_t wait_us = 100'000;
    if (sick_held) wait_us = std::min(wait_us, sick_hold - before);
    if (pc_held) wait_us = std::min(wait_us, pc_hold - before);
    const std::int64_t pc_due = daemon->pc_due_us();
    wait_us = std::clamp<std::int64_t>(pc_due - before, 0, wait_us);
    const timespec ts{static_cast<time_t>(wait_us / 1'000'000), static_cast<long>((wait_us % 1'000'000) * 1000)};
    const int r = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
    if (r < 0 && errno != EINTR) {
      log::error("poll: ", std::strerror(errno));
      break;
    }
    if (fds[0].revents & POLLIN) {
      signalfd_siginfo si{};
      if (::read(sigfd.get(), &si, sizeof si) == sizeof si) {
        if (si.ssi_signo == SIGUSR1 && options.stall_on_sigusr1_us > 0) {
          log::warning("SIGUSR1 (test hook): stalling the main loop for ",
                       std::to_string(options.stall_on_sigusr1_us / 1000), " ms");
          const std::int64_t us = options.stall_on_sigusr1_us;
          timespec stall{static_cast<time_t>(us / 1'000'000), static_cast<long>((us % 1'000'000) * 1000)};
          while (::nanosleep(&stall, &stall) != 0 && errno == EINTR) {
          }
          continue;
        }
        log::notice("signal ", std::to_string(si.ssi_signo), ": stopping");
        break;
      }
    }
    const std::int64_t now = lasercam::monotonic_us();
    // (A held port is polled again on the next turn: the ppoll timeout ends at its hold.)
    if (fds[2].revents & (POLLIN | POLLHUP | POLLERR)) daemon->on_sick_readable(now);
    if (fds[3].revents & (POLLIN | POLLHUP | POLLERR)) daemon->on_pc_readable(now);
    if (fds[4].revents & (POLLIN | POLLHUP | POLLERR)) daemon->on_camera_readable(now);
    if (const std::int64_t t = lasercam::monotonic_us(); t >= daemon->pc_due_us()) daemon->pc_tick(t);
    if (fds[1].revents & POLLIN) {
      std::uint64_t expirations = 0;
      (void)!::read(timer.get(), &expirations, sizeof expirations);
      daemon->tick(lasercam::monotonic_us());
      if (wd_us > 0 && now >= next_wd) {
        notifier.send("WATCHDOG=1");
        next_wd = now + wd_us;
      }
      if (const std::uint64_t key = daemon->state_key(); key != last_key) {
        const std::string summary = daemon->summary();
        log::info(summary);
        if (notifier.enabled()) notifier.send("STATUS=" + summary);
        last_key = key;
      }
    }
  }
  notifier.send("STOPPING=1");
  daemon->shutdown();
  return 0;
}

}  // namespace lasercamd
