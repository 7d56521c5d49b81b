#include "lasercam/sim/simulator.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "lasercam/camera_socket.hpp"
#include "lasercam/channels.hpp"
#include "lasercam/clock.hpp"
#include "lasercam/sim/odometry.hpp"
#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/powercube_emulator.hpp"
#include "lasercam/sim/pty.hpp"
#include "lasercam/sim/truth.hpp"
#include "lasercam/sim/world.hpp"
#include "lasercam/unique_fd.hpp"
#include "odometry_message.hpp"

namespace lasercam::sim {

Result<Fault> parse_fault(const std::string& spec) {
  std::vector<std::string> p;
  std::stringstream ss(spec);
  for (std::string item; std::getline(ss, item, ':');) p.push_back(item);
  auto bad = [&](const std::string& why) { return fail("--fault '", spec, "': ", why); };
  if (p.empty()) return bad("empty");
  auto num = [&](std::size_t i, double* out) {
    if (i >= p.size()) return false;
    char* end = nullptr;
    *out = std::strtod(p[i].c_str(), &end);
    return end && *end == '\0' && std::isfinite(*out) && *out >= 0;
  };
  auto dev = [&](Fault& f) {
    if (p.size() < 2) return false;
    if (p[1] == "sick") f.device = 0;
    else if (p[1] == "powercube") f.device = 1;
    else return false;
    return true;
  };
  Fault f;
  const std::string& k = p[0];
  if (k == "corrupt" || k == "drop") {
    f.kind = k == "corrupt" ? Fault::Kind::Corrupt : Fault::Kind::Drop;
    if (p.size() != 3 || !dev(f)) return bad("expected " + k + ":sick|powercube:RATE");
    if (!num(2, &f.rate) || f.rate > 1) return bad("RATE must be in 0..1");
  } else if (k == "garbage") {
    f.kind = Fault::Kind::Garbage;
    double n = 0;
    if (p.size() != 4 || !dev(f)) return bad("expected garbage:sick|powercube:EVERY_S:BYTES");
    if (!num(2, &f.every_s) || f.every_s <= 0) return bad("EVERY_S must be positive");
    if (!num(3, &n) || n < 1 || n > 65536) return bad("BYTES must be in 1..65536");
    f.bytes = static_cast<int>(n);
  } else if (k == "vanish") {
    f.kind = Fault::Kind::Vanish;
    if (p.size() != 4 || !dev(f)) return bad("expected vanish:sick|powercube:AT_S:FOR_S");
    if (!num(2, &f.at_s) || !num(3, &f.for_s) || f.for_s <= 0) return bad("AT_S and FOR_S must be seconds");
  } else if (k == "powercube-error") {
    f.kind = Fault::Kind::PowerCubeError;
    if (p.size() != 2 || !num(1, &f.at_s)) return bad("expected powercube-error:AT_S");
  } else if (k == "camera-stall") {
    f.kind = Fault::Kind::CameraStall;
    if (p.size() != 3 || !num(1, &f.at_s) || !num(2, &f.for_s) || f.for_s <= 0) {
      return bad("expected camera-stall:AT_S:FOR_S");
    }
  } else {
    return bad("unknown fault (corrupt, drop, garbage, vanish, powercube-error, camera-stall)");
  }
  return f;
}

namespace {

double now_s() { return static_cast<double>(monotonic_us()) * 1e-6; }

struct RenderJob {
  std::uint32_t seq = 0;
  std::int64_t exposure_start_us = 0;
  std::int32_t exposure_us = 0;
  Isometry T_world_camera = Isometry::Identity();
  SweepLight light;
  bool moving = false;  // the arm moves during the exposure
};

class RenderWorker {
 public:
  RenderWorker(const Scene& scene, const RayCaster& caster, std::string save_dir)
      : renderer_(scene, caster, 1, 2), scene_(scene), save_dir_(std::move(save_dir)) {
    efd_.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
    thread_ = std::thread([this] { loop(); });
  }
  ~RenderWorker() {
    {
      std::lock_guard<std::mutex> lk(mu_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  int fd() const { return efd_.get(); }
  bool busy() {
    std::lock_guard<std::mutex> lk(mu_);
    return job_.has_value() || working_;
  }
  void submit(const RenderJob& j) {
    {
      std::lock_guard<std::mutex> lk(mu_);
      job_ = j;
    }
    cv_.notify_all();
  }
  std::deque<std::vector<std::uint8_t>> take() {
    std::uint64_t v = 0;
    (void)!::read(efd_.get(), &v, sizeof v);
    std::lock_guard<std::mutex> lk(mu_);
    std::deque<std::vector<std::uint8_t>> out;
    out.swap(done_);
    return out;
  }

 private:
  void loop() {
    for (;;) {
      RenderJob j;
      {
        std::unique_lock<std::mutex> lk(mu_);
        cv_.wait(lk, [&] { return quit_ || job_.has_value(); });
        if (quit_) return;
        j = *job_;
        job_.reset();
        working_ = true;
      }
      // The arm at rest (waiting at a limit, between sweeps) sees the same scene: trace once.
      // While it moves, frames are traced at half resolution (blurred, as a real camera's).
      if (!cached_ || !cached_T_.isApprox(j.T_world_camera, 1e-12) || (cached_coarse_ && !j.moving)) {
        traced_ = renderer_.trace(j.T_world_camera, j.moving ? 2 : 1);
        cached_T_ = j.T_world_camera;
        cached_ = true;
        cached_coarse_ = j.moving;
      }
      const RgbImage img = renderer_.finish(traced_, j.light, scene_.seed * 1000003u + j.seq);
      auto jpeg = encode_jpeg(img, scene_.camera.jpeg_quality);
      std::vector<std::uint8_t> frame;
      if (jpeg) {
        camsock::FrameHeader h;
        h.sequence = j.seq;
        h.width = static_cast<std::uint32_t>(img.width);
        h.height = static_cast<std::uint32_t>(img.height);
        h.exposure_start_mono_us = j.exposure_start_us;
        h.exposure_us = j.exposure_us;
        frame = camsock::encode_frame(h, *jpeg);
        if (!save_dir_.empty()) {
          char name[64];
          std::snprintf(name, sizeof name, "/frame_%06u.jpg", j.seq);
          (void)save_bytes(save_dir_ + name, *jpeg);
        }
      }
      {
        std::lock_guard<std::mutex> lk(mu_);
        working_ = false;
        if (!frame.empty()) done_.push_back(std::move(frame));
      }
      const std::uint64_t one = 1;
      (void)!::write(efd_.get(), &one, sizeof one);
    }
  }

  CameraRenderer renderer_;
  std::vector<float> traced_;
  Isometry cached_T_ = Isometry::Identity();
  bool cached_ = false;
  bool cached_coarse_ = false;
  const Scene& scene_;
  std::string save_dir_;
  UniqueFd efd_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<RenderJob> job_;
  bool working_ = false;
  bool quit_ = false;
  std::deque<std::vector<std::uint8_t>> done_;
  std::thread thread_;
};

struct Client {
  UniqueFd fd;
  std::vector<std::uint8_t> pending;
  std::size_t off = 0;
};

}  // namespace

struct Simulator::Impl {
  Impl(const Scene& s, SimOptions o)
      : scene(s),
        opt(std::move(o)),
        world(s),
        sick(world, [&] {
          SickOptions so;
          so.strict_baud = opt.strict_baud;
          so.boot_s = opt.sick_boot_s;
          so.seed = s.seed;
          return so;
        }()),
        pc(world, [&] {
          PowerCubeOptions po;
          po.baud = opt.powercube_baud;
          po.module_ids = opt.powercube_ids;
          po.strict_baud = opt.strict_baud;
          return po;
        }()),
        rng(s.seed ^ 0xFA17u) {}

  const Scene& scene;
  SimOptions opt;
  World world;
  SickEmulator sick;
  PowerCubeEmulator pc;
  PtyPort ports[2];
  bool vanished[2] = {false, false};
  UniqueFd listen_fd;
  std::vector<Client> clients;
  std::unique_ptr<RenderWorker> worker;
  TruthWriter truth;
  DaemonClock clock;
  std::mt19937_64 rng;
  double t0 = 0;
  double next_exposure = 0;
  std::uint32_t seq = 0;
  // ODOMETRY: the drift model and the LCM instance it is published on (scene with [odometry]).
  std::optional<OdometrySimulator> odometry;
  std::unique_ptr<lcm::LCM> lcm;
  std::vector<std::uint8_t> lcm_buffer;
  double next_odometry = 0;
  std::int64_t odometry_seq = 0;
  std::vector<double> next_garbage;  // per fault
  std::vector<int> fault_done;       // vanish: 0 pending, 1 gone, 2 back; error: 1 fired

  ~Impl() {
    if (listen_fd) ::unlink(opt.camera_path.c_str());
  }

  Result<void> open_camera() {
    struct stat st {};
    if (::lstat(opt.camera_path.c_str(), &st) == 0) {
      if (!S_ISSOCK(st.st_mode)) return fail(opt.camera_path, ": exists and is not a socket");
      ::unlink(opt.camera_path.c_str());
    }
    listen_fd.reset(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!listen_fd) return fail("socket: ", std::strerror(errno));
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    if (opt.camera_path.size() >= sizeof a.sun_path) return fail(opt.camera_path, ": path too long");
    std::memcpy(a.sun_path, opt.camera_path.c_str(), opt.camera_path.size());
    if (::bind(listen_fd.get(), reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::listen(listen_fd.get(), 8) != 0) {
      return fail(opt.camera_path, ": ", std::strerror(errno));
    }
    return ok();
  }

  void write_line(int dev, double t) {
    PacedLine& line = dev == 0 ? sick.line() : pc.line();
    auto segs = line.take_due(t);
    if (!ports[dev].is_open()) return;
    const int host = ports[dev].host_baud();
    for (auto& s : segs) {
      if (opt.strict_baud && host > 0 && host != s.baud) {
        for (auto& b : s.bytes) b = static_cast<std::uint8_t>(rng());  // the host hears noise
      }
      std::vector<std::uint8_t> out;
      out.reserve(s.bytes.size());
      for (std::uint8_t b : s.bytes) {
        bool keep = true;
        for (const Fault& f : opt.faults) {
          if (f.device != dev) continue;
          std::uniform_real_distribution<double> u(0, 1);
          if (f.kind == Fault::Kind::Drop && u(rng) < f.rate) keep = false;
          if (f.kind == Fault::Kind::Corrupt && u(rng) < f.rate) b ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        }
        if (keep) out.push_back(b);
      }
      ports[dev].write(out);
    }
  }

  void read_port(int dev, double t) {
    std::uint8_t buf[4096];
    for (;;) {
      const std::size_t n = ports[dev].read(buf);
      if (n == 0) break;
      const int host = ports[dev].host_baud();
      if (dev == 0) {
        sick.receive(t, std::span(buf, n), host);
      } else {
        pc.receive(t, std::span(buf, n), host);
      }
    }
  }

  void faults_at(double t) {
    const double rel = t - t0;
    for (std::size_t i = 0; i < opt.faults.size(); ++i) {
      const Fault& f = opt.faults[i];
      if (f.kind == Fault::Kind::Garbage && t >= next_garbage[i]) {
        next_garbage[i] = t + f.every_s;
        std::vector<std::uint8_t> g(static_cast<std::size_t>(f.bytes));
        for (auto& b : g) b = static_cast<std::uint8_t>(rng());
        PacedLine& line = f.device == 0 ? sick.line() : pc.line();
        line.send(g, f.device == 0 ? sick.baud() : pc.baud(), t);
      } else if (f.kind == Fault::Kind::Vanish) {
        if (fault_done[i] == 0 && rel >= f.at_s) {
          fault_done[i] = 1;
          ports[f.device].close();
          vanished[f.device] = true;
          if (f.device == 0) sick.line().clear(t); else pc.line().clear(t);
          if (f.device == 1) pc.power_up(t);  // power lost: motion stops
          log("vanish: " + std::string(f.device == 0 ? "sick" : "powercube") + " gone");
        } else if (fault_done[i] == 1 && rel >= f.at_s + f.for_s) {
          fault_done[i] = 2;
          const std::string& path = f.device == 0 ? opt.sick_path : opt.powercube_path;
          if (auto r = ports[f.device].open(path); !r) {
            log("vanish: cannot reopen " + path + ": " + r.error().message);
          }
          vanished[f.device] = false;
          if (f.device == 0) sick.power_up(t, true); else pc.power_up(t);
          log("vanish: " + std::string(f.device == 0 ? "sick" : "powercube") + " back");
        }
      } else if (f.kind == Fault::Kind::PowerCubeError && fault_done[i] == 0 && rel >= f.at_s) {
        fault_done[i] = 1;
        pc.raise_error(t);
      }
    }
  }

  // Publishes every odometry message due by t (on the same daemon clock as the truth).
  void odometry_at(double t) {
    if (!odometry) return;
    const OdometryModel& om = odometry->model();
    while (t >= next_odometry) {
      const double at = next_odometry;
      next_odometry = t0 + static_cast<double>(odometry_seq + 1) / om.rate_hz;
      const OdometryPose p = odometry->sample(world.pose_index(at));
      const Utime u = clock.from_monotonic_us(static_cast<std::int64_t>(std::llround(at * 1e6)));
      const lasercam::odometry_t m = odometry_message(p, u, odometry_seq++, om.frame);
      truth.odometry(at, p.T_odom_base);
      const int size = m.getEncodedSize();
      if (size <= 0) continue;
      lcm_buffer.resize(static_cast<std::size_t>(size));
      if (m.encode(lcm_buffer.data(), 0, size) != size) continue;
      if (lcm->publish(channel::kOdometry, lcm_buffer.data(), static_cast<unsigned int>(size)) != 0) {
        log("ODOMETRY: publish failed");
      }
    }
  }

  bool camera_stalled(double t) const {
    const double rel = t - t0;
    for (const Fault& f : opt.faults) {
      if (f.kind == Fault::Kind::CameraStall && rel >= f.at_s && rel < f.at_s + f.for_s) return true;
    }
    return false;
  }

  void camera_at(double t) {
    const double period = 1.0 / scene.camera.fps;
    const double exp = scene.camera.exposure_us * 1e-6;
    while (t >= next_exposure + exp) {
      const double start = next_exposure;
      next_exposure += period;
      const std::uint32_t s = seq++;
      if (camera_stalled(start) || worker->busy()) continue;  // a dropped frame
      const double mid = start + 0.5 * exp;
      RenderJob j;
      j.seq = s;
      // Rendered at the true exposure, stamped camera_latency_s late (RigError).
      j.exposure_start_us =
          static_cast<std::int64_t>(std::llround((start + scene.rig_error.camera_latency_s) * 1e6));
      j.exposure_us = scene.camera.exposure_us;
      j.T_world_camera = world.T_world_camera(mid);
      j.light = scene.pose(world.pose_index(mid)).light;
      j.moving = world.arm_moving(start) || world.arm_moving(start + exp);
      worker->submit(j);
    }
  }

  void broadcast(const std::vector<std::uint8_t>& frame) {
    for (auto& c : clients) {
      if (c.off < c.pending.size()) continue;  // still sending the previous one: drop
      c.pending = frame;
      c.off = 0;
      flush_client(c);
    }
  }

  static void flush_client(Client& c) {
    while (c.off < c.pending.size()) {
      const ssize_t n = ::send(c.fd.get(), c.pending.data() + c.off, c.pending.size() - c.off,
                               MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n <= 0) break;
      c.off += static_cast<std::size_t>(n);
    }
  }

  void log(const std::string& s) const {
    if (!opt.quiet) std::fprintf(stderr, "lasercam-sim: %s\n", s.c_str());
  }
};

Simulator::Simulator(const Scene& scene, SimOptions options)
    : impl_(std::make_unique<Impl>(scene, std::move(options))) {}

Simulator::~Simulator() = default;

Result<void> Simulator::run(const std::atomic<bool>* stop) {
  Impl& m = *impl_;
  m.t0 = now_s();
  if (!m.opt.truth_dir.empty()) {
    if (auto r = m.truth.open(m.opt.truth_dir, m.scene, m.clock); !r) return r;
  }
  if (!m.opt.save_frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(m.opt.save_frames_dir, ec);
    if (ec) return fail(m.opt.save_frames_dir, ": ", ec.message());
  }
  if (m.scene.odometry) {
    m.lcm = std::make_unique<lcm::LCM>(m.opt.lcm_url);
    if (!m.lcm->good()) {
      return fail("LCM: cannot open '", m.opt.lcm_url.empty() ? "(default)" : m.opt.lcm_url,
                  "' for ODOMETRY (for udpm, is there a multicast route?)");
    }
    m.odometry.emplace(m.scene, *m.scene.odometry);
    m.next_odometry = m.t0;
  }
  if (auto r = m.ports[0].open(m.opt.sick_path); !r) return r;
  if (auto r = m.ports[1].open(m.opt.powercube_path); !r) return r;
  if (auto r = m.open_camera(); !r) return r;
  m.worker = std::make_unique<RenderWorker>(m.scene, m.world.caster(), m.opt.save_frames_dir);
  m.sick.on_scan = [&](const ScanTruth& s) {
    m.truth.scan(s);
    if (on_scan) on_scan(s);
  };
  m.sick.power_up(m.t0, false);
  m.pc.power_up(m.t0);
  m.next_exposure = std::ceil(m.t0 * m.scene.camera.fps) / m.scene.camera.fps;
  m.next_garbage.assign(m.opt.faults.size(), 0.0);
  m.fault_done.assign(m.opt.faults.size(), 0);
  for (std::size_t i = 0; i < m.opt.faults.size(); ++i) {
    m.next_garbage[i] = m.t0 + m.opt.faults[i].every_s;
  }
  std::printf("lasercam-sim ready: sick=%s (%s) powercube=%s (%s) camera=%s\n",
              m.opt.sick_path.c_str(), m.ports[0].slave_name().c_str(),
              m.opt.powercube_path.c_str(), m.ports[1].slave_name().c_str(),
              m.opt.camera_path.c_str());
  std::fflush(stdout);
  if (on_ready) on_ready();

  double last_flush = m.t0;
  while (!(stop && stop->load())) {
    double t = now_s();
    if (m.opt.duration_s > 0 && t - m.t0 >= m.opt.duration_s) break;
    m.faults_at(t);
    if (!m.vanished[0]) m.sick.tick(t);
    m.pc.tick(t);
    m.write_line(0, t);
    m.write_line(1, t);
    m.camera_at(t);
    m.odometry_at(t);
    m.truth.sweeps(m.world, t);
    if (t - last_flush > 0.5) {
      m.truth.flush();
      last_flush = t;
    }

    // Wait for the next thing to do.
    double next = t + 0.005;
    next = std::min(next, m.sick.line().next_due());
    next = std::min(next, m.pc.line().next_due());
    next = std::min(next, m.sick.next_event(t));
    next = std::min(next, m.next_exposure + m.scene.camera.exposure_us * 1e-6);
    if (m.odometry) next = std::min(next, m.next_odometry);
    std::vector<pollfd> fds;
    fds.push_back({m.ports[0].fd(), POLLIN, 0});
    fds.push_back({m.ports[1].fd(), POLLIN, 0});
    fds.push_back({m.listen_fd.get(), POLLIN, 0});
    fds.push_back({m.worker->fd(), POLLIN, 0});
    fds.push_back({m.opt.signal_fd, POLLIN, 0});
    const std::size_t first_client = fds.size();
    for (const auto& c : m.clients) {
      fds.push_back({c.fd.get(), static_cast<short>(POLLIN | (c.off < c.pending.size() ? POLLOUT : 0)), 0});
    }
    const double wait = std::max(0.0, next - now_s());
    timespec ts{static_cast<time_t>(wait), static_cast<long>((wait - std::floor(wait)) * 1e9)};
    const int n = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
    if (n < 0 && errno != EINTR) return fail("ppoll: ", std::strerror(errno));
    t = now_s();
    if (fds[4].revents & POLLIN) {
      signalfd_siginfo si{};
      (void)!::read(m.opt.signal_fd, &si, sizeof si);
      m.log("signal " + std::to_string(si.ssi_signo) + ": exiting");
      break;
    }
    for (int dev = 0; dev < 2; ++dev) {
      if (fds[static_cast<std::size_t>(dev)].revents & POLLIN) m.read_port(dev, t);
    }
    if (fds[2].revents & POLLIN) {
      for (;;) {
        UniqueFd c(::accept4(m.listen_fd.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
        if (!c) break;
        m.clients.push_back({std::move(c), {}, 0});
      }
    }
    if (fds[3].revents & POLLIN) {
      for (auto& f : m.worker->take()) m.broadcast(f);
    }
    for (std::size_t i = first_client; i < fds.size(); ++i) {
      Client& c = m.clients[i - first_client];
      if (fds[i].revents & POLLOUT) Impl::flush_client(c);
      if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) {
        std::uint8_t junk[256];
        const ssize_t r = ::recv(c.fd.get(), junk, sizeof junk, MSG_DONTWAIT);
        if (r == 0 || (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
          c.fd.reset();
        }
      }
    }
    std::erase_if(m.clients, [](const Client& c) { return !c.fd; });
  }
  m.truth.sweeps(m.world, now_s());
  m.truth.flush();
  m.ports[0].close();
  m.ports[1].close();
  m.worker.reset();
  return ok();
}

}  // namespace lasercam::sim
