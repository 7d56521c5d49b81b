// Drives lasercam-sim's emulators through their ptys the way a client does (issue 3):
// probe the baud, switch to 38400 then 500000, set the variant, installation mode, measuring
// mode 0x03 in mm, stream; home and nod the tilt unit. Checks decoded ranges against the
// ground-truth ray cast, stream rates against the line and mirror limits, and the tilt's
// trapezoidal profile.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <thread>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include "lasercam/camera_socket.hpp"
#include "lasercam/clock.hpp"
#include "lasercam/powercube.hpp"
#include "lasercam/sick.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/sim/simulator.hpp"
#include "serial_client.hpp"

namespace sick = lasercam::sick;
namespace pc = lasercam::powercube;
using simtest::mono;
using simtest::SerialClient;

namespace {

const std::string kScene = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/calibration-room.toml";

class SimRunner {
 public:
  explicit SimRunner(const std::string& tag, const std::vector<std::string>& faults = {}) {
    dir_ = std::filesystem::temp_directory_path() / ("lasercam-simtest-" + tag + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    auto s = lasercam::sim::load_scene(kScene);
    if (!s) {
      error_ = s.error().message;
      return;
    }
    scene_ = std::make_unique<lasercam::sim::Scene>(*s);
    lasercam::sim::SimOptions o;
    o.sick_path = (dir_ / "sick").string();
    o.powercube_path = (dir_ / "powercube").string();
    o.camera_path = (dir_ / "camera.sock").string();
    o.truth_dir = (dir_ / "truth").string();
    o.quiet = true;
    o.sick_boot_s = 0.5;
    for (const auto& f : faults) {
      auto parsed = lasercam::sim::parse_fault(f);
      if (parsed) o.faults.push_back(*parsed);
    }
    started_ = mono();
    sim_ = std::make_unique<lasercam::sim::Simulator>(*scene_, o);
    sim_->on_scan = [this](const lasercam::sim::ScanTruth& t) {
      std::lock_guard<std::mutex> lk(mu);
      truth.push_back(t);
    };
    sim_->on_ready = [this] { ready_ = true; };
    thread_ = std::thread([this] {
      auto r = sim_->run(&stop_);
      if (!r) error_ = r.error().message;
      done_ = true;
    });
    const double end = mono() + 5;
    while (!ready_ && !done_ && mono() < end) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ~SimRunner() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    std::filesystem::remove_all(dir_);
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] bool ready() const { return ready_; }
  [[nodiscard]] double since_start() const { return mono() - started_; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::filesystem::path path(const std::string& n) const { return dir_ / n; }
  const lasercam::sim::Scene& scene() const { return *scene_; }

  std::mutex mu;
  std::vector<lasercam::sim::ScanTruth> truth;

 private:
  std::filesystem::path dir_;
  std::unique_ptr<lasercam::sim::Scene> scene_;
  std::unique_ptr<lasercam::sim::Simulator> sim_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, ready_{false}, done_{false};
  std::string error_;
  double started_ = 0;
};

// The host side of the SICK: one framer over the whole session.
struct SickLink {
  explicit SickLink(const std::string& path) : port(path) {}
  SerialClient port;
  sick::Framer framer{sick::Framer::Accept::kScanner};
  std::uint8_t mode = 0x00;
  std::vector<sick::Scan> scans;
  std::vector<double> arrivals;
  int acks = 0, naks = 0;

  void baud(int b) {
    port.set_baud(b);
    port.flush_input();
    framer.reset();
  }
  // Feeds bytes; `on_reply` sees non-scan frames and returns true when it has what it wants.
  bool feed(double t, std::span<const std::uint8_t> bytes,
            const std::function<bool(const sick::Frame&)>& on_reply) {
    bool done = false;
    framer.feed(bytes, [&](const sick::Event& ev) {
      if (ev.kind == sick::Event::kAck) ++acks;
      if (ev.kind == sick::Event::kNak) ++naks;
      if (ev.kind != sick::Event::kFrame) return;
      if (ev.frame.command == sick::cmd::kScan) {
        sick::Scan s;
        if (!sick::decode_scan(ev.frame, mode, s)) {
          scans.push_back(s);
          arrivals.push_back(t);
        }
        return;
      }
      if (on_reply && on_reply(ev.frame)) done = true;
    });
    return done;
  }
  // Sends a request and waits for a reply with `reply_cmd`.
  bool request(const sick::Telegram& tg, std::uint8_t reply_cmd, double timeout,
               const std::function<void(const sick::Frame&)>& use = {}) {
    const int acks_before = acks;
    port.write(tg.bytes());
    bool got = false;
    const double end = mono() + timeout;
    while (!got && mono() < end) {
      // Every byte goes through the framer, also those after the reply in the same wait:
      // dropping them would cut a scan telegram in half and lose it.
      port.stream(0.005, [&](double t, std::span<const std::uint8_t> b) {
        const bool now = feed(t, b, [&](const sick::Frame& f) {
          if (got || f.command != reply_cmd) return false;
          if (use) use(f);
          return true;
        });
        got = got || now;
      });
    }
    return got && acks > acks_before;
  }
  void pump(double seconds) {
    port.stream(seconds, [&](double t, std::span<const std::uint8_t> b) { feed(t, b, {}); });
  }
};

// The host side of the PowerCube.
struct CubeLink {
  explicit CubeLink(const std::string& path) : port(path) { port.set_baud(38400); }
  SerialClient port;
  pc::Decoder dec;
  std::optional<pc::Reply> ask(const pc::Message& m, double timeout = 0.2) {
    const pc::Wire w = pc::encode(m);
    port.write(w.bytes());
    std::optional<pc::Reply> out;
    const double end = mono() + timeout;
    while (!out && mono() < end) {
      port.stream(0.002, [&](double, std::span<const std::uint8_t> b) {
        dec.feed(b, [&](const pc::DecodeEvent& ev) {
          if (ev.kind == pc::DecodeEvent::kMessage && !out) out = pc::decode_reply(ev.message);
        });
      });
    }
    return out;
  }
  std::uint32_t state() {
    auto r = ask(pc::get_extended(11, pc::par::kState));
    return r && r->as_u32() ? *r->as_u32() : 0xFFFFFFFFu;
  }
  float f32(std::uint8_t par) {
    auto r = ask(pc::get_extended(11, par));
    return r && r->as_f32() ? *r->as_f32() : NAN;
  }
};

}  // namespace

TEST(SimDevices, ClientSessionAgainstTheEmulators) {
  SimRunner sim("session");
  if (!sim.ready() && sim.error().find("posix_openpt") != std::string::npos) {
    GTEST_SKIP() << "no pseudo-terminals here: " << sim.error();
  }
  ASSERT_TRUE(sim.ready()) << sim.error();
  const auto& scene = sim.scene();
  SickLink lms(sim.path("sick").string());
  ASSERT_TRUE(lms.port.ok());

  // --- The tilt unit, on its own thread, as a second client would.
  struct TiltSample {
    double t, pos, vel;
    std::uint32_t state;
    double spread;  // host time between the velocity request and the position reply
    double target;
  };
  std::vector<TiltSample> tilt;
  std::vector<double> framp_sent;
  std::string cube_failure;
  double home_took = 0;
  std::thread cube_thread([&] {
    CubeLink cube(sim.path("powercube").string());
    auto fail = [&](const std::string& s) {
      if (cube_failure.empty()) cube_failure = s;
    };
    if (cube.ask(pc::get_extended(10, pc::par::kVersion), 0.15)) fail("module 10 answered");
    auto v = cube.ask(pc::get_extended(11, pc::par::kVersion));
    if (!v || v->as_u16() != std::optional<std::uint16_t>(0x3518)) fail("no version from module 11");
    if (cube.state() & pc::state::kHomeOk) fail("homed at power-up");
    cube.ask(pc::set_motion_framp(11, 0.1f));  // before homing: refused
    if (!(cube.state() & pc::state::kError)) fail("FRAMP before homing did not raise the error bit");
    cube.ask(pc::reset(11));
    if (cube.state() & pc::state::kError) fail("reset did not clear the error bit");
    const double h0 = mono();
    if (!cube.ask(pc::home(11))) fail("no echo to home");
    while (!(cube.state() & pc::state::kHomeOk) && mono() - h0 < 5) {
    }
    home_took = mono() - h0;
    cube.ask(pc::set_extended_f32(11, pc::par::kRampVelocity, 0.5f));
    cube.ask(pc::set_extended_f32(11, pc::par::kRampAcceleration, 1.5f));
    if (std::abs(cube.f32(pc::par::kRampVelocity) - 0.5f) > 1e-6) fail("ramp velocity not kept");
    cube.ask(pc::set_motion_framp(11, 1.0f));  // beyond max_position 0.45: refused
    if (!(cube.state() & pc::state::kError)) fail("out-of-limit FRAMP did not raise the error bit");
    cube.ask(pc::reset(11));
    // Nod: positioning move, then two sweeps.
    for (float target : {-0.25f, 0.25f, -0.25f}) {
      framp_sent.push_back(mono());
      if (!cube.ask(pc::set_motion_framp(11, target))) fail("no reply to FRAMP");
      const double t0 = mono();
      for (;;) {
        const double sent = mono();
        const float vv = cube.f32(pc::par::kActualVelocity);
        const float p = cube.f32(pc::par::kActualPosition);
        const double got = mono();
        const std::uint32_t st = cube.state();
        tilt.push_back({0.5 * (sent + got), p, vv, st, got - sent, target});
        if ((st & pc::state::kRampEnd) && !(st & pc::state::kMotion)) break;
        if (mono() - t0 > 4) {
          fail("ramp did not end");
          break;
        }
      }
    }
    auto ack = cube.ask(pc::set_motion_fstep(11, -0.2f, 300, true));
    if (!ack || !ack->has_motion_state) fail("FSTEP with ack: no position/state in the reply");
    cube.ask(pc::halt(11));
    if (!(cube.state() & pc::state::kHalted)) fail("halt did not set the halted bit");
  });

  // --- Probe the baud rate: only the power-up rate answers.
  int found = 0;
  for (int b : {500000, 38400, 19200, 9600}) {
    lms.baud(b);
    if (lms.request(sick::request_status(), 0xB1, 0.3)) {
      found = b;
      break;
    }
  }
  EXPECT_EQ(found, 9600);
  bool type_ok = false;
  EXPECT_TRUE(lms.request(sick::request_type(), 0xBA, 0.5, [&](const sick::Frame& f) {
    auto t = sick::decode_type_reply(f);
    type_ok = t && t->view().starts_with("LMS200");
  }));
  EXPECT_TRUE(type_ok);

  // --- 38400: the reply comes at the old rate, then the host follows.
  bool mode_ok = false;
  ASSERT_TRUE(lms.request(sick::request_baud(38400), 0xA0, 1.0, [&](const sick::Frame& f) {
    auto r = sick::decode_mode_reply(f);
    mode_ok = r && r->ok();
  }));
  EXPECT_TRUE(mode_ok);
  lms.pump(0.3);
  lms.baud(38400);
  std::optional<sick::StatusReply> st;
  ASSERT_TRUE(lms.request(sick::request_status(), 0xB1, 1.0, [&](const sick::Frame& f) {
    st = sick::decode_status_reply(f);
  }));
  ASSERT_TRUE(st);
  EXPECT_EQ(sick::baud_from_status_field(st->baud_field), std::optional<int>(38400));

  // --- Variant, installation mode, measuring mode 0x03 in mm.
  std::optional<sick::VariantReply> var;
  ASSERT_TRUE(lms.request(sick::request_variant(180, 50), 0xBB, 1.0,
                          [&](const sick::Frame& f) { var = sick::decode_variant_reply(f); }));
  ASSERT_TRUE(var);
  EXPECT_TRUE(var->accepted);
  std::optional<sick::ModeReply> inst;
  ASSERT_TRUE(lms.request(sick::request_installation_mode("WRONG_PW"), 0xA0, 1.0,
                          [&](const sick::Frame& f) { inst = sick::decode_mode_reply(f); }));
  ASSERT_TRUE(inst);
  EXPECT_EQ(inst->result, 0x01);
  ASSERT_TRUE(lms.request(sick::request_installation_mode(), 0xA0, 1.0,
                          [&](const sick::Frame& f) { inst = sick::decode_mode_reply(f); }));
  EXPECT_TRUE(inst->ok());
  std::optional<sick::Config> cfg;
  ASSERT_TRUE(lms.request(sick::request_read_config(), 0xF4, 1.0,
                          [&](const sick::Frame& f) { cfg = sick::decode_config_reply(f); }));
  ASSERT_TRUE(cfg);
  cfg->set_measuring_mode(0x03);
  cfg->set_units_mm(true);
  std::optional<sick::WriteConfigReply> wr;
  ASSERT_TRUE(lms.request(sick::request_write_config(*cfg), 0xF7, 5.0,
                          [&](const sick::Frame& f) { wr = sick::decode_write_config_reply(f); }));
  ASSERT_TRUE(wr);
  EXPECT_TRUE(wr->accepted);
  lms.mode = 0x03;
  ASSERT_TRUE(lms.request(sick::request_status(), 0xB1, 1.0,
                          [&](const sick::Frame& f) { st = sick::decode_status_reply(f); }));
  EXPECT_EQ(st->measuring_mode, 0x03);
  EXPECT_TRUE(st->units_mm);

  // --- Stream at 38400: line-limited.
  std::size_t truth_mark = 0;
  {
    std::lock_guard<std::mutex> lk(sim.mu);
    truth_mark = sim.truth.size();
  }
  ASSERT_EQ(lms.scans.size(), 0u);
  ASSERT_TRUE(lms.request(sick::request_stream_continuous(), 0xA0, 1.0));
  lms.pump(2.2);
  const std::size_t n38 = lms.scans.size();
  ASSERT_TRUE(lms.request(sick::request_stop_stream(), 0xA0, 2.0));
  lms.pump(0.3);
  // Rate over the scans after the first (arrival to arrival).
  auto rate = [&](std::size_t a, std::size_t b) {
    return static_cast<double>(b - 1 - a) / (lms.arrivals[b - 1] - lms.arrivals[a]);
  };
  ASSERT_GE(n38, 8u);
  const double telegram_bytes = 732 + 0;  // B0 at 180 deg / 0.5 deg
  const double line_rate = 38400.0 / (10.0 * telegram_bytes);
  const double r38 = rate(1, n38);
  EXPECT_NEAR(r38, line_rate, 0.15 * line_rate) << "38400 baud: line-limited (host clock)";

  // --- 500000: mirror-limited (interlaced 0.5 degree scans: 37.5 Hz).
  ASSERT_TRUE(lms.request(sick::request_baud(500000), 0xA0, 1.0));
  lms.pump(0.3);
  lms.baud(500000);
  ASSERT_TRUE(lms.request(sick::request_status(), 0xB1, 1.0));
  const std::size_t first500 = lms.scans.size();
  ASSERT_TRUE(lms.request(sick::request_stream_continuous(), 0xA0, 1.0));
  lms.pump(2.0);
  const std::size_t n500 = lms.scans.size();
  ASSERT_TRUE(lms.request(sick::request_stop_stream(), 0xA0, 1.0));
  lms.pump(0.2);
  ASSERT_GE(n500 - first500, 20u);
  const double r500 = rate(first500 + 1, n500);
  EXPECT_NEAR(r500, 37.5, 0.15 * 37.5) << "500000 baud: mirror-limited (host clock)";

  cube_thread.join();
  EXPECT_EQ(cube_failure, "");
  sim.stop();

  // --- Every decoded range against the truth of the same scan, in order.
  std::vector<lasercam::sim::ScanTruth> truth;
  {
    std::lock_guard<std::mutex> lk(sim.mu);
    truth.assign(sim.truth.begin() + static_cast<std::ptrdiff_t>(truth_mark), sim.truth.end());
  }
  // Every scan the emulator sent was decoded: none is lost at a reply, a stop or a baud switch.
  ASSERT_EQ(truth.size(), lms.scans.size());
  // The scanner's own schedule (immune to the host's scheduling): at 38400 a telegram every
  // 7320/38400 s (the newest complete scan each time the line frees); at 500000 every scan
  // the mirror completes, 2 revolutions apart.
  {
    const double tx38 = 10.0 * telegram_bytes / 38400.0;
    const double mean38 = (truth[n38 - 1].first_beam_time - truth[1].first_beam_time) / static_cast<double>(n38 - 2);
    EXPECT_NEAR(mean38, tx38, 2.0 / 75.0) << "38400: scans picked as the line frees";
    for (std::size_t k = first500 + 1; k < n500; ++k) {
      EXPECT_NEAR(truth[k].first_beam_time - truth[k - 1].first_beam_time, 2.0 / 75.0, 1e-6)
          << "500000: every scan of the mirror, scan " << k;
    }
  }
  const double sigma = scene.laser.range_noise_m;
  std::size_t valid = 0, within = 0, mixed = 0, reflective = 0, flag_mismatch = 0;
  double worst = 0;
  for (std::size_t k = 0; k < lms.scans.size(); ++k) {
    const sick::Scan& s = lms.scans[k];
    const auto& t = truth[k];
    ASSERT_EQ(s.count, t.nbeams);
    EXPECT_TRUE(s.units_mm);
    for (int j = 0; j < s.count; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      if (s.flags[jj] != t.reflect[jj]) ++flag_mismatch;
      if (s.flags[jj] > 0) ++reflective;
      if (t.mixed[jj]) {
        ++mixed;
        continue;
      }
      if (s.code[jj] != sick::BeamCode::kValid || t.true_range_m[jj] <= 0) continue;
      ++valid;
      const double err = std::abs(s.range_m[jj] - t.true_range_m[jj]);
      worst = std::max(worst, err);
      if (err <= 5 * sigma + 0.0006) ++within;
    }
  }
  std::printf("scans %zu (38400: %zu at %.2f Hz host-side, expected %.2f; 500000: %zu at %.2f Hz, expected 37.5)\n"
              "valid beams %zu, within 5 sigma %zu, worst |error| %.4f m, mixed %zu, reflective %zu\n",
              lms.scans.size(), n38, r38, line_rate, n500 - first500, r500, valid, within, worst, mixed,
              reflective);
  EXPECT_GT(valid, 20000u);
  EXPECT_EQ(within, valid) << "worst error " << worst << " m";
  EXPECT_GT(mixed, 0u) << "mixed pixels are on by default";
  EXPECT_GT(reflective, 10u) << "reflectors seen";
  EXPECT_EQ(flag_mismatch, 0u);

  // --- The tilt: homing took time; the nod is a trapezoid within the ramp limits.
  EXPECT_GT(home_took, 0.1);
  ASSERT_GE(tilt.size(), 50u);
  double vmax = 0;
  for (const auto& s : tilt) {
    vmax = std::max(vmax, std::abs(s.vel));
    EXPECT_LE(std::abs(s.pos), 0.25 + 1e-4);
  }
  EXPECT_LE(vmax, 0.5 + 1e-4);
  EXPECT_GT(vmax, 0.5 - 1e-3) << "0.5 rad in 1.33 s reaches the cruise speed";
  // The trapezoid, checked without host timestamps (the host's clock jitters under load):
  // within a ramp at acceleration a, v^2 <= 2 a d where d is the distance from the start or
  // to the end of the move (whichever is smaller); positions and velocities are the
  // module's own. Distance tolerance: what the arm covers between the two replies.
  double ratio_max = 0;
  double prev_target = 0.0;  // the positioning move starts at home
  for (std::size_t i = 0; i < tilt.size(); ++i) {
    const auto& s = tilt[i];
    if (i > 0 && tilt[i - 1].target != s.target) prev_target = tilt[i - 1].target;
    const double d = std::min(std::abs(s.pos - prev_target), std::abs(s.target - s.pos));
    const double slack = std::abs(s.vel) * s.spread + 1e-3;
    EXPECT_LE(s.vel * s.vel, 2 * 1.5 * (d + slack) * 1.001) << "sample " << i;
    if (d > 0.02) ratio_max = std::max(ratio_max, s.vel * s.vel / (2 * 1.5 * (d + slack)));
  }
  EXPECT_GT(ratio_max, 0.6) << "the ramps do use the ramp acceleration";

  // --- Truth files: two sweeps (the first FRAMP after homing positions the arm).
  std::ifstream sw(sim.path("truth/sweeps.csv"));
  std::string line;
  int rows = 0;
  std::getline(sw, line);
  while (std::getline(sw, line)) {
    ++rows;
    long long idx = 0, t0 = 0, t1 = 0;
    double p0 = 0, p1 = 0;
    int pose = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lld,%lld,%lld,%lf,%lf,%d", &idx, &t0, &t1, &p0, &p1, &pose), 6);
    // 0.5 rad at 0.5 rad/s and 1.5 rad/s^2: 1/3 s accelerating, 2/3 cruising, 1/3 braking.
    EXPECT_NEAR(static_cast<double>(t1 - t0) * 1e-6, 4.0 / 3.0, 2e-6);
    EXPECT_NEAR(std::abs(p1 - p0), 0.5, 1e-4);
    EXPECT_EQ(pose, idx);
  }
  EXPECT_EQ(rows, 2);
  EXPECT_TRUE(std::filesystem::exists(sim.path("truth/rig.yaml")));
  EXPECT_FALSE(std::filesystem::exists(sim.path("sick"))) << "links are removed on exit";
}

TEST(SimDevices, CameraFramesStallAndVanishingSick) {
  SimRunner sim("faults", {"camera-stall:0.6:1.0", "vanish:sick:1.0:1.0"});
  if (!sim.ready() && sim.error().find("posix_openpt") != std::string::npos) {
    GTEST_SKIP() << "no pseudo-terminals here: " << sim.error();
  }
  ASSERT_TRUE(sim.ready()) << sim.error();
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  const std::string cam = sim.path("camera.sock").string();
  std::memcpy(a.sun_path, cam.c_str(), cam.size());
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  lasercam::camsock::FrameReader reader;
  std::vector<lasercam::camsock::FrameHeader> frames;
  bool jpeg_ok = true;
  bool link_gone = false, link_back = false;
  std::vector<std::uint8_t> power_on;
  while (sim.since_start() < 3.0) {
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, 5);
    if (p.revents & POLLIN) {
      std::uint8_t buf[65536];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      ASSERT_GT(n, 0);
      reader.feed(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
      for (;;) {
        auto f = reader.next();
        ASSERT_TRUE(f) << f.error().message;
        if (!*f) break;
        const auto& pl = (*f)->payload;
        jpeg_ok = jpeg_ok && pl.size() > 4 && pl[0] == 0xFF && pl[1] == 0xD8 &&
                  pl[pl.size() - 2] == 0xFF && pl.back() == 0xD9;
        frames.push_back((*f)->header);
      }
    }
    const bool exists = std::filesystem::exists(std::filesystem::symlink_status(sim.path("sick")));
    const double t = sim.since_start();
    if (t > 1.2 && t < 1.8 && !exists) link_gone = true;
    if (t > 2.3 && exists && !link_back) {
      link_back = true;
      SerialClient c(sim.path("sick").string());
      c.read_for(0.3, power_on, [](const std::vector<std::uint8_t>& b) { return b.size() >= 5; });
    }
  }
  ::close(fd);
  EXPECT_TRUE(jpeg_ok);
  ASSERT_GE(frames.size(), 10u);
  const std::int64_t now = lasercam::monotonic_us();
  double max_gap = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].width, 640u);
    EXPECT_EQ(frames[k].height, 480u);
    EXPECT_EQ(frames[k].fourcc, lasercam::camsock::kFourccMjpg);
    EXPECT_EQ(frames[k].exposure_us, 8000);
    EXPECT_LT(now - frames[k].exposure_start_mono_us, 4000000);
    if (k > 0) {
      EXPECT_GT(frames[k].sequence, frames[k - 1].sequence);
      const double gap = static_cast<double>(frames[k].exposure_start_mono_us - frames[k - 1].exposure_start_mono_us) * 1e-6;
      // Exposures start on the 10 fps grid.
      EXPECT_NEAR(std::fmod(gap + 0.05, 0.1) - 0.05, 0.0, 1e-5);
      max_gap = std::max(max_gap, gap);
    }
  }
  EXPECT_GE(max_gap, 0.9) << "the stall leaves a gap";
  EXPECT_TRUE(link_gone) << "the SICK's link is removed while it is gone";
  EXPECT_TRUE(link_back) << "and linked again";
  ASSERT_GE(power_on.size(), 5u);
  EXPECT_EQ(power_on[0], 0x02);
  EXPECT_EQ(power_on[4], 0x90) << "the power-on telegram after the device came back";
}
