#include "lasercam/sim/recorder.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "lasercam/channels.hpp"
#include "lasercam/clock.hpp"
#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/powercube.hpp"
#include "lasercam/rig_message.hpp"
#include "lasercam/sick.hpp"
#include "lasercam/sim/beam_geometry.hpp"
#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/odometry.hpp"
#include "lasercam/sim/sick_emulator.hpp"
#include "lasercam/sim/truth.hpp"
#include "lasercam/sim/world.hpp"
#include "lasercam/status_t.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"
#include "odometry_message.hpp"

namespace lasercam::sim {
namespace {

namespace pc = lasercam::powercube;

// The emulated devices' and the daemon's timing (sim/src/powercube_emulator.cpp,
// sim/lasercamd-sim.toml, daemon/src/sweep_controller.hpp).
constexpr double kModuleReplyDelayS = 0.002;   // the PowerCube acts and answers 2 ms after a request
constexpr double kDaemonTickS = 0.020;         // the daemon plans sweeps on its 20 ms tick
constexpr double kFrameDeliveryS = 0.040;      // a frame reaches the daemon this long after its exposure
constexpr double kArriveToleranceRad = 0.3 * 3.14159265358979323846 / 180.0;
constexpr double kImageGuardS = 0.050;  // an image's stamp is at least this long after the arrival
constexpr double kScanHoldS = 0.25;            // longest a scan waits for the tilt reading after its middle
constexpr double kSweepCloseS = 0.30;          // longest a SWEEP waits for late scans
constexpr double kFirstCommandS = 0.10;        // the positioning move after the start
constexpr double kPollPhaseS = 0.005;          // first poll slot
constexpr std::uint8_t kSickStatusByte = 0x10;
constexpr std::int32_t kMjpg = 0x47504A4D;

std::int64_t us(double t_s) { return static_cast<std::int64_t>(std::llround(t_s * 1e6)); }

double wire_s(std::size_t bytes, int baud) { return static_cast<double>(bytes) * 10.0 / baud; }

struct Event {
  std::int64_t mono_us = 0;  // when lcm-logger receives it (publish time: no network here)
  std::size_t order = 0;     // ties keep the order of creation
  const char* channel = "";
  std::vector<std::uint8_t> data;
};

template <typename Msg>
Result<std::vector<std::uint8_t>> encode(const Msg& m) {
  const int size = m.getEncodedSize();
  if (size < 0) return fail("LCM: cannot size a message");
  std::vector<std::uint8_t> b(static_cast<std::size_t>(size));
  if (m.encode(b.data(), 0, size) != size) return fail("LCM: cannot encode a message");
  return b;
}

struct Reading {
  double sent = 0.0;        // request written (s)
  double arrived = 0.0;     // reply read (s)
  std::int64_t stamp_us = 0;  // the daemon's stamp: request + round trip / 2 (monotonic us)
  std::int32_t rt_us = 0;
  float position = 0.0f;
  std::uint32_t state = 0;
  int sweep = -1;
};

struct Planned {
  double command = 0.0;    // the daemon decides to start the sweep (its sweep id is live)
  int id = 0;
  std::optional<double> exposure;  // start of the frame taken as the sweep's image
};

}  // namespace

Result<RecordSummary> record_offline(const Scene& scene, const RecordOptions& o) {
  if (o.log_path.empty()) return fail("record: --out is required");
  if (o.sweeps < 0) return fail("record: --sweeps must not be negative");
  if (o.tilt_speed_rad_s < 0.0 || o.tilt_speed_rad_s > scene.powercube.max_velocity) {
    return fail("record: --tilt-speed must be in (0, ", std::to_string(rad_to_deg(scene.powercube.max_velocity)),
                "] deg/s (the module's max_velocity)");
  }
  if (o.tilt_accel_rad_s2 < 0.0 || o.tilt_accel_rad_s2 > scene.powercube.max_acceleration) {
    return fail("record: --tilt-accel must be in (0, ", std::to_string(rad_to_deg(scene.powercube.max_acceleration)),
                "] deg/s^2 (the module's max_acceleration)");
  }
  if (!(o.poll_hz > 0.0) || !(o.dwell_s >= 0.0) || !(o.status_period_s > 0.0)) {
    return fail("record: poll_hz, dwell_s and status_period_s must be positive");
  }
  const Rig& rig = scene.rig;
  // The mirror (when beams are swept, where they point) is the simulator's own geometry; the
  // fields of LASER_SCAN are what the daemon fills in from common/'s ScanGeometry, as the
  // daemon does, so that an error there shows against the truth instead of cancelling out.
  auto mirror_geometry = SickSweep::make(rig.fov_deg, rig.resolution_cdeg);
  if (!mirror_geometry) return fail(scene.rig_file, ": ", mirror_geometry.error().message);
  const SickSweep& mirror = *mirror_geometry;
  auto geometry = scan_geometry(rig.fov_deg, rig.resolution_cdeg);
  if (!geometry) return fail(scene.rig_file, ": ", geometry.error().message);
  const ScanGeometry& g = *geometry;
  const RigError& rig_error = scene.rig_error;
  const auto mode = static_cast<std::uint8_t>(rig.measuring_mode);
  const bool mm = rig.units_mm;
  const int nsweeps = o.sweeps > 0 ? o.sweeps : static_cast<int>(scene.poses.size());
  const double v = o.tilt_speed_rad_s > 0.0 ? o.tilt_speed_rad_s : scene.powercube.ramp_velocity;
  const double a = o.tilt_accel_rad_s2 > 0.0 ? o.tilt_accel_rad_s2 : scene.powercube.ramp_acceleration;
  const auto lo = static_cast<double>(static_cast<float>(rig.tilt_min_rad));
  const auto hi = static_cast<double>(static_cast<float>(rig.tilt_max_rad));
  if (lo < scene.powercube.min_position || hi > scene.powercube.max_position) {
    return fail(scene.rig_file, ": the tilt limits lie outside the module's position limits");
  }
  // Simulator time t = 0 is the recording's start; the daemon clock maps it to start_utime.
  const Utime start_utime = o.start_utime > 0 ? o.start_utime : realtime_us();
  const DaemonClock clock(start_utime);
  const auto utime = [&](double t) { return clock.from_monotonic_us(us(t)); };
  const auto module = static_cast<std::uint8_t>(scene.powercube.module_id);

  std::vector<Event> events;
  auto push = [&](double t_s, const char* ch, Result<std::vector<std::uint8_t>> bytes) -> Result<void> {
    if (!bytes) return fail(bytes.error().message);
    events.push_back({us(t_s), events.size(), ch, std::move(*bytes)});
    return ok();
  };

  // ---------------------------------------------------------------------------------------
  // 1. The nod: the daemon's sweep controller against the PowerCube, poll by poll. The
  // module is homed and at rest at 0 when the recording starts; the first FRAMP positions
  // the arm at the lower limit, then each FRAMP from limit to limit is a sweep.
  World world(scene);
  world.tilt().reset(0.0, 0.0);
  world.on_home(0.0);
  const double period = 1.0 / o.poll_hz;
  const double poll_tx = wire_s(pc::encode(pc::get_extended(module, pc::par::kExtendedState)).size,
                                o.powercube_baud);
  const double fps = scene.camera.fps;
  const double exposure_s = scene.camera.exposure_us * 1e-6;
  std::vector<Reading> readings;
  std::vector<Planned> planned;
  double command_at = kFirstCommandS;  // the next FRAMP decided (daemon time)
  double target = lo;
  bool positioning = true;             // the pending / current move is the positioning one
  bool move_pending = true;
  bool moving_phase = false;           // positioning or sweeping: waiting for the arrival
  int sweep_live = -1;                 // sweep id the daemon has open (tilt messages carry it)
  bool ramp_done_bit = false;          // a FRAMP was the last motion (ramp end reported)
  double t_end = std::numeric_limits<double>::infinity();
  for (std::int64_t n = 0;; ++n) {
    const double ts = kPollPhaseS + static_cast<double>(n) * period;
    if (ts > t_end) break;
    if (move_pending && ts >= command_at) {
      // "A FRAMP to target (sent before the next poll)": it takes this slot.
      const double tx = wire_s(pc::encode(pc::set_motion_framp(module, static_cast<float>(target))).size,
                               o.powercube_baud);
      const double t_move = ts + tx + kModuleReplyDelayS;
      const double end = world.tilt().ramp_to(t_move, target, v, a);
      world.on_ramp(t_move, end, target);
      ramp_done_bit = true;
      move_pending = false;
      moving_phase = true;
      continue;
    }
    Reading r;
    r.sent = ts;
    const double sample = ts + poll_tx + kModuleReplyDelayS;
    // The module reports its encoder; its state bits follow the command.
    const double pos = world.encoder_tilt(sample);
    const bool moving = world.tilt().moving(sample);
    std::uint32_t bits = pc::state::kHomeOk;  // what the daemon keeps of the module's state
    std::uint8_t short_bits = 0;
    if (moving) {
      bits |= pc::state::kMotion;
      short_bits |= pc::short_state::kMotion;
    } else if (ramp_done_bit) {
      bits |= pc::state::kRampEnd;
      short_bits |= pc::short_state::kRampEnd;
    }
    r.position = static_cast<float>(pos);
    r.state = bits;
    const double reply_tx = wire_s(pc::encode(pc::extended_state_reply(module, r.position, short_bits, 0)).size,
                                   o.powercube_baud);
    r.arrived = sample + reply_tx;
    r.rt_us = static_cast<std::int32_t>(us(r.arrived) - us(r.sent));
    r.stamp_us = us(r.sent) + r.rt_us / 2;
    r.sweep = sweep_live >= 0 && r.arrived >= planned.back().command ? sweep_live : -1;
    readings.push_back(r);
    if (moving_phase && !moving && std::abs(r.position - target) < kArriveToleranceRad) {
      // Arrived: the sweep (if this move was one) is over; dwell, take the next image.
      moving_phase = false;
      const double at_limit = static_cast<double>(r.stamp_us) * 1e-6;
      const int next = positioning ? 0 : sweep_live + 1;
      positioning = false;
      sweep_live = -1;
      if (next >= nsweeps) {
        t_end = r.arrived + o.dwell_s + 0.5;  // time for the last SWEEP to be closed
        continue;
      }
      Planned p;
      p.id = next;
      double ready = at_limit + o.dwell_s;
      if (o.images) {
        // The first frame whose exposure starts image_guard_s after the arrival (frames every
        // 1/fps from 0) by its stamp, which is camera_latency_s late: te is the true start.
        const double te =
            std::ceil((at_limit + kImageGuardS - rig_error.camera_latency_s) * fps - 1e-9) / fps;
        p.exposure = te;
        ready = std::max(ready, te + exposure_s + kFrameDeliveryS);
      }
      p.command = std::ceil(std::max(ready, r.arrived) / kDaemonTickS - 1e-9) * kDaemonTickS;
      planned.push_back(p);
      sweep_live = next;
      target = std::abs(target - lo) < std::abs(target - hi) ? hi : lo;
      command_at = p.command;
      move_pending = true;
    }
  }
  // Sweep labels on readings are only live from the command on; fix those read before it
  // (the loop labels a reading by the newest plan).
  for (auto& r : readings) {
    if (r.sweep < 0) continue;
    const Planned& p = planned[static_cast<std::size_t>(r.sweep)];
    if (r.arrived < p.command) r.sweep = -1;
  }
  const auto& sweeps = world.sweeps();
  if (static_cast<int>(sweeps.size()) != nsweeps) {
    return fail("record: planned ", std::to_string(nsweeps), " sweeps but the nod made ",
                std::to_string(sweeps.size()));
  }

  TruthWriter truth;
  if (!o.truth_dir.empty()) {
    if (auto r = truth.open(o.truth_dir, scene, clock); !r) return fail(r.error().message);
  }

  // TILT_STATE: what the daemon publishes of each reading.
  {
    std::int64_t seq = 0;
    const Reading* last = nullptr;
    for (const Reading& r : readings) {
      lasercam::tilt_state_t m{};
      m.utime = clock.from_monotonic_us(r.stamp_us);
      m.seq = seq++;
      m.position_rad = r.position;
      if (last && r.stamp_us > last->stamp_us) {
        m.velocity_rad_s = static_cast<float>((r.position - last->position) * 1e6 /
                                              static_cast<double>(r.stamp_us - last->stamp_us));
      }
      m.state = static_cast<std::int32_t>(r.state);
      m.round_trip_us = r.rt_us;
      m.sweep_id = r.sweep;
      if (auto e = push(r.arrived, channel::kTiltState, encode(m)); !e) return fail(e.error().message);
      last = &r;
    }
  }

  // ---------------------------------------------------------------------------------------
  // 2. Scans: the mirror's every scan (the line at 500000 baud is faster than the mirror),
  // cast, encoded as the B0 telegram, decoded by the SICK codec as the daemon decodes it.
  std::mt19937_64 rng(scene.seed);
  sick::Framer framer(sick::Framer::Accept::kScanner);
  sick::Scan decoded;
  struct ScanOut {
    std::int64_t mid_us = 0;
    double published = 0.0;
    int sweep = -1;
    std::int64_t seq = 0;
  };
  std::vector<ScanOut> scans_out;
  std::size_t next_reading = 0;
  std::int32_t last_latency_us = 0;
  for (std::int64_t i = 0;; ++i) {
    const double t0 = static_cast<double>(i) * mirror.period_s();
    const double last_beam = t0 + mirror.duration_s();
    ScanTruth st;
    const auto values = cast_scan(world, mirror, mode, mm, t0, rng, st);
    const sick::Telegram tg = sick::scan_reply(values, mm, kSickStatusByte, false, 0,
                                               static_cast<std::uint16_t>(i & 0xFFFF));
    const double arrival = last_beam + wire_s(tg.bytes().size(), o.sick_baud);
    if (arrival > t_end) break;
    bool got = false;
    std::optional<sick::ScanError> err;
    framer.feed(tg.bytes(), [&](const sick::Event& ev) {
      if (ev.kind == sick::Event::kFrame) {
        err = sick::decode_scan(ev.frame, mode, decoded);
        got = true;
      }
    });
    if (!got || err) return fail("record: scan ", std::to_string(i), " did not survive the SICK codec");
    truth.scan(st);
    lasercam::laser_scan_t m{};
    const std::int64_t first_us = us(t0);
    m.utime = clock.from_monotonic_us(first_us);
    m.start_angle_rad = static_cast<float>(g.start_angle_rad);
    m.angle_step_rad = static_cast<float>(g.step_rad);
    m.beam_dt_s = static_cast<float>(g.beam_dt_s);
    m.interlace = static_cast<std::int8_t>(g.interlace);
    m.revolution_s = static_cast<float>(g.revolution_s);
    m.measuring_mode = static_cast<std::int8_t>(mode);
    m.units_mm = decoded.units_mm ? 1 : 0;
    m.telegram_latency_us = static_cast<std::int32_t>(us(arrival) - us(last_beam));
    last_latency_us = m.telegram_latency_us;
    m.nbeams = static_cast<std::int16_t>(decoded.count);
    const auto nb = static_cast<std::size_t>(decoded.count);
    m.range_m.assign(decoded.range_m.begin(), decoded.range_m.begin() + static_cast<std::ptrdiff_t>(nb));
    m.reflectivity.resize(nb);
    m.code.resize(nb);
    for (std::size_t j = 0; j < nb; ++j) {
      m.reflectivity[j] = static_cast<std::int8_t>(decoded.flags[j]);
      m.code[j] = static_cast<std::int8_t>(decoded.code[j]);
    }
    ScanOut so;
    so.mid_us = first_us + us(g.mid_time_s());
    // What the daemon's tilt model converges to: the encoder's reading at mid-scan.
    m.tilt_mid_rad = static_cast<float>(world.encoder_tilt(static_cast<double>(so.mid_us) * 1e-6));
    // The daemon labels a scan while the sweep is open: from its decision to start the sweep
    // (before the FRAMP has even gone out) to the move's end.
    m.sweep_id = -1;
    for (const SweepRecord& s : sweeps) {
      const Planned& p = planned[static_cast<std::size_t>(s.index)];
      if (so.mid_us >= us(p.command) && so.mid_us <= us(s.end)) m.sweep_id = s.index;
    }
    // Published once the tilt reading after its middle has arrived (or after the hold).
    while (next_reading < readings.size() && readings[next_reading].stamp_us < so.mid_us) ++next_reading;
    double published = arrival + kScanHoldS;
    if (next_reading < readings.size()) {
      published = std::min(published, std::max(arrival, readings[next_reading].arrived));
    }
    so.published = published;
    so.sweep = m.sweep_id;
    so.seq = i;
    m.seq = i;
    scans_out.push_back(so);
    if (auto e = push(published, channel::kLaserScan, encode(m)); !e) return fail(e.error().message);
  }

  // ---------------------------------------------------------------------------------------
  // 3. Images at each sweep's start (rendered from the pose and true tilt of the exposure's
  // true middle, that pose's lighting; stamped camera_latency_s late, with the encoder's tilt
  // at the stamped middle, as the daemon pairs them), and the SWEEP messages.
  std::vector<std::int64_t> image_utime(static_cast<std::size_t>(nsweeps), 0);
  std::vector<double> image_published;
  if (o.images) {
    const CameraRenderer renderer(scene, world.caster(), 1, 2);
    std::int64_t seq = 0;
    for (const Planned& p : planned) {
      const double te = *p.exposure;
      const double mid = te + 0.5 * exposure_s;
      const auto frame_no = static_cast<std::uint64_t>(std::llround(te * fps));
      const RgbImage img = renderer.render(world.T_world_camera(mid),
                                           scene.pose(world.pose_index(mid)).light,
                                           scene.seed * 1000003u + frame_no);
      auto jpeg = encode_jpeg(img, scene.camera.jpeg_quality);
      if (!jpeg) return fail("record: ", jpeg.error().message);
      lasercam::image_t m{};
      const std::int64_t stamped_mid_us =
          us(te + rig_error.camera_latency_s) + scene.camera.exposure_us / 2;
      m.utime = clock.from_monotonic_us(stamped_mid_us);
      m.seq = seq++;
      m.exposure_us = scene.camera.exposure_us;
      m.width = img.width;
      m.height = img.height;
      m.pixelformat = kMjpg;
      m.sweep_id = p.id;
      m.tilt_rad =
          static_cast<float>(world.encoder_tilt(static_cast<double>(stamped_mid_us) * 1e-6));
      m.data = std::move(*jpeg);
      m.size = static_cast<std::int32_t>(m.data.size());
      image_utime[static_cast<std::size_t>(p.id)] = m.utime;
      const double published = te + exposure_s + kFrameDeliveryS;
      image_published.push_back(published);
      if (auto e = push(published, channel::kCameraImage, encode(m)); !e) return fail(e.error().message);
    }
  }
  std::vector<double> sweep_published;
  for (const SweepRecord& s : sweeps) {
    lasercam::sweep_t m{};
    m.sweep_id = s.index;
    m.start_utime = utime(s.start);
    m.end_utime = utime(s.end);
    m.start_tilt_rad = static_cast<float>(s.start_tilt);
    m.end_tilt_rad = static_cast<float>(s.end_tilt);
    m.first_scan_seq = -1;
    double last_own = s.end;
    double closed = s.end + kSweepCloseS;
    for (const ScanOut& so : scans_out) {
      if (so.sweep == s.index) {
        if (m.first_scan_seq < 0) m.first_scan_seq = so.seq;
        ++m.nscans;
        last_own = std::max(last_own, so.published);
      } else if (so.mid_us > us(s.end)) {
        closed = std::min(closed, so.published);
        break;
      }
    }
    m.image_utime = image_utime[static_cast<std::size_t>(s.index)];
    const double published = std::max(closed, last_own);
    sweep_published.push_back(published);
    if (auto e = push(published, channel::kSweep, encode(m)); !e) return fail(e.error().message);
  }
  truth.sweeps(world, t_end);

  // ---------------------------------------------------------------------------------------
  // 4. Odometry at its rate from the pose in force, status and rig once a second.
  if (scene.odometry) {
    OdometrySimulator odo(scene, *scene.odometry);
    for (std::int64_t k = 0;; ++k) {
      const double t = static_cast<double>(k) / scene.odometry->rate_hz;
      if (t > t_end) break;
      const OdometryPose p = odo.sample(world.pose_index(t));
      truth.odometry(t, p.T_odom_base);
      if (auto e = push(t, channel::kOdometry, encode(odometry_message(p, utime(t), k, scene.odometry->frame))); !e) {
        return fail(e.error().message);
      }
    }
  }
  lasercam::rig_t rig_msg = lasercam::rig_message(rig);
  auto count_by = [](const auto& times, double from, double to) {
    return static_cast<std::int64_t>(std::count_if(times.begin(), times.end(), [&](double x) {
      return x > from && x <= to;
    }));
  };
  std::vector<double> scan_times, tilt_times;
  for (const auto& so : scans_out) scan_times.push_back(so.published);
  for (const auto& r : readings) tilt_times.push_back(r.arrived);
  const double inf = std::numeric_limits<double>::infinity();
  for (std::int64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * o.status_period_s;
    if (t > t_end) break;
    lasercam::status_t st{};
    st.utime = utime(t);
    st.uptime_s = static_cast<std::int64_t>(t);
    st.sick_state = "streaming";
    st.tilt_state = "nodding";
    st.camera_state = o.images ? "streaming" : "none";
    st.sick_baud = o.sick_baud;
    st.scans_published = count_by(scan_times, -inf, t);
    st.tilt_readings = count_by(tilt_times, -inf, t);
    if (o.images) {
      // Every frame the camera delivered (10 fps), of which the sweeps' images were published.
      st.frames_captured = t >= exposure_s + kFrameDeliveryS
                               ? static_cast<std::int64_t>(std::floor((t - exposure_s - kFrameDeliveryS) * fps)) + 1
                               : 0;
      st.frames_published = count_by(image_published, -inf, t);
    }
    st.sweeps = count_by(sweep_published, -inf, t);
    const double span = k == 0 ? 1.0 : o.status_period_s;
    st.scan_rate_hz = static_cast<float>(static_cast<double>(count_by(scan_times, t - span, t)) / span);
    st.tilt_rate_hz = static_cast<float>(static_cast<double>(count_by(tilt_times, t - span, t)) / span);
    st.telegram_latency_us = last_latency_us;
    st.last_error = "";
    if (auto e = push(t, channel::kStatus, encode(st)); !e) return fail(e.error().message);
    rig_msg.utime = st.utime;
    if (auto e = push(t, channel::kRig, encode(rig_msg)); !e) return fail(e.error().message);
  }

  // ---------------------------------------------------------------------------------------
  // 5. The log, in the order lcm-logger would have received the messages.
  std::sort(events.begin(), events.end(), [](const Event& x, const Event& y) {
    return x.mono_us != y.mono_us ? x.mono_us < y.mono_us : x.order < y.order;
  });
  {
    std::error_code ec;
    const auto parent = std::filesystem::path(o.log_path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    lcm::LogFile log(o.log_path, "w");
    if (!log.good()) return fail(o.log_path, ": cannot write the log");
    std::int64_t number = 0;
    for (Event& e : events) {
      lcm::LogEvent le{};
      le.eventnum = number++;
      le.timestamp = clock.from_monotonic_us(e.mono_us);
      le.channel = e.channel;
      le.datalen = static_cast<std::int32_t>(e.data.size());
      le.data = e.data.data();
      if (log.writeEvent(&le) != 0) return fail(o.log_path, ": write failed (disk full?)");
    }
  }
  truth.flush();

  RecordSummary sum;
  for (const Event& e : events) ++sum.messages[e.channel];
  sum.sweeps = nsweeps;
  sum.duration_s = t_end;
  std::error_code ec;
  sum.log_bytes = static_cast<std::int64_t>(std::filesystem::file_size(o.log_path, ec));
  return sum;
}

}  // namespace lasercam::sim
