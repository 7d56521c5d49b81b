// Runs inside the VM (tests/v4l2/run_vm_test.sh) against Linux's vivid driver: the daemon's
// own V4l2Camera and JpegEncoder, not v4l2-ctl. Prints one line per check,
//   CHECK <name> PASS|FAIL: <detail>
// and a last line the script reads from the serial console:
//   V4L2-VM-TEST <mode> VERDICT: PASS|FAIL (<passed>/<total> checks)
// Modes:
//   capture DEVICE      vivid loaded with node_types=0x1: streaming, timestamps, JPEG round
//                       trip, clean close, an unsupported size, and vivid's fault controls
//                       pressed from a second process mid-stream (each reported, recovered).
//   not-capture DEVICE  vivid loaded with node_types=0x100 (video output only): open() must
//                       refuse it at VIDIOC_QUERYCAP.
#include <dirent.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <string>
#include <vector>

#include "jpeg_encoder.hpp"
#include "lasercam/clock.hpp"
#include "v4l2_camera.hpp"

// Every operator new in this process is counted, so that the hot path can be shown to
// allocate nothing (libjpeg's own per-image pools inside TurboJPEG use malloc, not counted).
namespace {
std::size_t g_news = 0;
}  // namespace
void* operator new(std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

using lasercamd::CameraFrame;
using lasercamd::CameraSettings;
using lasercamd::V4l2Camera;

int g_passed = 0;
int g_total = 0;
std::size_t g_read_news = 0;    // operator new calls inside successful V4l2Camera::read()
std::size_t g_encode_news = 0;  // ... and inside JpegEncoder::encode_yuyv()

bool check(const std::string& name, bool ok, const std::string& detail) {
  ++g_total;
  if (ok) ++g_passed;
  std::printf("CHECK %s %s: %s\n", name.c_str(), ok ? "PASS" : "FAIL", detail.c_str());
  std::fflush(stdout);
  return ok;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

CameraSettings settings_for(const std::string& device, int width, int height) {
  CameraSettings s;
  s.device = device;
  s.width = width;
  s.height = height;
  s.fps = 30;
  s.buffers = 4;
  return s;
}

// Waits up to timeout_ms for a frame (read, and poll while nothing is ready). An error is
// returned as text in `error`; nullopt with an empty error means a timeout. `waited` says
// whether nothing was ready at first, i.e. the frame was dequeued as soon as it arrived.
std::optional<CameraFrame> next_frame(V4l2Camera& cam, int timeout_ms, std::string& error,
                                      bool* waited = nullptr) {
  error.clear();
  if (waited != nullptr) *waited = false;
  const std::int64_t deadline = lasercam::monotonic_us() + std::int64_t{timeout_ms} * 1000;
  for (;;) {
    const std::size_t news = g_news;
    auto r = cam.read();
    if (r) g_read_news += g_news - news;
    if (!r) {
      error = r.error().message;
      return std::nullopt;
    }
    if (*r) return *r;
    if (waited != nullptr) *waited = true;
    const std::int64_t left_us = deadline - lasercam::monotonic_us();
    if (left_us <= 0) return std::nullopt;
    pollfd p{cam.fd(), POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(left_us / 1000) + 1);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      error = std::string("poll: ") + std::strerror(errno);
      return std::nullopt;
    }
    // POLLIN or POLLERR: the next read() takes the frame or reports what the driver says.
  }
}

// Open fds and mappings of video devices this process still holds (leak check).
int video_mappings() {
  std::ifstream maps("/proc/self/maps");
  int n = 0;
  for (std::string line; std::getline(maps, line);) n += contains(line, "/dev/video") ? 1 : 0;
  return n;
}
int video_fds() {
  int n = 0;
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return -1;
  while (dirent* e = ::readdir(dir)) {
    char target[256] = {};
    const std::string link = std::string("/proc/self/fd/") + e->d_name;
    const ssize_t len = ::readlink(link.c_str(), target, sizeof target - 1);
    if (len > 0 && std::strncmp(target, "/dev/video", 10) == 0) ++n;
  }
  ::closedir(dir);
  return n;
}

// v4l2-ctl's name for a control: lower case, runs of other characters as one '_'.
std::string control_key(const char* name) {
  std::string out;
  for (const char* c = name; *c != '\0'; ++c) {
    if (std::isalnum(static_cast<unsigned char>(*c)) != 0) {
      out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(*c))));
    } else if (!out.empty() && out.back() != '_') {
      out.push_back('_');
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

// The id of the control v4l2-ctl lists as `key`, or 0.
std::uint32_t find_control(int fd, const std::string& key) {
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  while (::ioctl(fd, VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    if (q.type != V4L2_CTRL_TYPE_CTRL_CLASS && control_key(q.name) == key) return q.id;
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  }
  return 0;
}

// In a second process: opens the device, presses the button `key` (S_CTRL or S_EXT_CTRLS),
// exits 0 on success. The parent keeps streaming meanwhile.
bool press_from_second_process(const std::string& device, const std::string& key,
                               bool use_ext_ctrls, std::string& detail) {
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid < 0) {
    detail = std::string("fork: ") + std::strerror(errno);
    return false;
  }
  if (pid == 0) {
    const int fd = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) ::_exit(10);
    const std::uint32_t id = find_control(fd, key);
    if (id == 0) ::_exit(11);
    int r = 0;
    if (use_ext_ctrls) {
      v4l2_ext_control c{};
      c.id = id;
      c.value = 1;
      v4l2_ext_controls cs{};
      cs.which = V4L2_CTRL_WHICH_CUR_VAL;
      cs.count = 1;
      cs.controls = &c;
      r = ::ioctl(fd, VIDIOC_S_EXT_CTRLS, &cs);
    } else {
      v4l2_control c{};
      c.id = id;
      c.value = 1;
      r = ::ioctl(fd, VIDIOC_S_CTRL, &c);
    }
    ::close(fd);
    ::_exit(r == 0 ? 0 : 12);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 100;
  static const char* const kWhy[] = {"pressed", "", "", "", "", "", "", "", "", "",
                                     "open failed", "control not found", "ioctl failed"};
  detail = key + " via " + (use_ext_ctrls ? "VIDIOC_S_EXT_CTRLS" : "VIDIOC_S_CTRL") + ": " +
           (code <= 12 ? kWhy[code] : "child crashed");
  return code == 0;
}

// Streams `frames` frames, checking timestamps against the daemon clock, and with `encode`
// encoding each to JPEG and decoding it back. The clock check uses the frames dequeued the
// moment they arrived (nothing was ready before): a frame that waited in the driver's queue
// while the previous one was being encoded says nothing about the clock.
struct StreamStats {
  int frames = 0;
  int increasing = 0;        // strictly later than the previous frame
  int waited = 0;            // dequeued as soon as they arrived
  int on_clock = 0;          // of those: 0 <= dequeue time - exposure start <= a frame period
  int encoded = 0;           // JPEG decoded back at the expected size
  double min_lag_ms = 1e9;   // dequeue time - exposure start on the daemon clock
  double max_lag_ms = -1e9;
  double luma_error = -1.0;  // mean |Y - decoded Y| of the first frame
  std::string error;
};

StreamStats stream(V4l2Camera& cam, int frames, const lasercam::DaemonClock& clock,
                   bool encode = true) {
  StreamStats st;
  const auto& fmt = cam.format();
  auto enc = lasercamd::JpegEncoder::create(fmt.width, fmt.height, 90);
  if (!enc) {
    st.error = enc.error().message;
    return st;
  }
  const double period_us = fmt.fps > 0 ? 1e6 / fmt.fps : 1e6 / 30.0;
  std::int64_t last_us = -1;
  std::vector<std::uint8_t> luma;
  for (int i = 0; i < frames; ++i) {
    bool waited = false;
    auto f = next_frame(cam, 3000, st.error, &waited);
    if (!f) {
      if (st.error.empty()) st.error = "no frame within 3 s";
      return st;
    }
    const lasercam::Utime dequeued = clock.now();
    const lasercam::Utime stamped = clock.from_monotonic_us(f->exposure_start_mono_us);
    ++st.frames;
    if (f->exposure_start_mono_us > last_us) ++st.increasing;
    last_us = f->exposure_start_mono_us;
    if (waited) {
      const double lag_us = static_cast<double>(dequeued - stamped);
      st.min_lag_ms = std::min(st.min_lag_ms, lag_us / 1000.0);
      st.max_lag_ms = std::max(st.max_lag_ms, lag_us / 1000.0);
      ++st.waited;
      if (lag_us >= 0 && lag_us <= period_us) ++st.on_clock;
    }
    if (!encode || f->fourcc != lasercamd::fourcc('Y', 'U', 'Y', 'V')) continue;
    const std::size_t news = g_news;
    auto jpeg = enc->encode_yuyv(f->data, static_cast<int>(fmt.bytes_per_line));
    g_encode_news += g_news - news;
    if (!jpeg) {
      st.error = jpeg.error().message;
      continue;
    }
    auto info = lasercamd::decode_jpeg(*jpeg, &luma);
    if (info && info->width == fmt.width && info->height == fmt.height && info->subsampling_422) {
      ++st.encoded;
    }
    if (i == 0 && info) {
      double sum = 0.0;
      for (int r = 0; r < fmt.height; ++r) {
        for (int c = 0; c < fmt.width; ++c) {
          const int y = f->data[static_cast<std::size_t>(r) * fmt.bytes_per_line + 2 * c];
          sum += std::abs(y - luma[static_cast<std::size_t>(r) * fmt.width + c]);
        }
      }
      st.luma_error = sum / (static_cast<double>(fmt.width) * fmt.height);
    }
  }
  return st;
}

// Opens, retrying with a short backoff (a disconnected vivid device comes back once every
// file handle on it is closed).
lasercam::Result<void> reopen(V4l2Camera& cam, int attempts) {
  lasercam::Result<void> r = lasercam::fail("no attempt");
  for (int i = 0; i < attempts; ++i) {
    cam.close();
    r = cam.open();
    if (r) return r;
    ::usleep(100000);
  }
  return r;
}

void fault(const std::string& device, const std::string& key, bool ext,
           const lasercam::DaemonClock& clock) {
  V4l2Camera cam(settings_for(device, 640, 480));
  auto opened = cam.open();
  if (!check(key + ".open", opened.has_value(), opened ? cam.describe() : opened.error().message))
    return;
  StreamStats before = stream(cam, 3, clock);
  check(key + ".before", before.frames == 3, std::to_string(before.frames) + " frames " +
                                                 before.error);
  std::string detail;
  check(key + ".pressed", press_from_second_process(device, key, ext, detail), detail);
  // The fault must surface as an error from the backend, not a hang or a crash.
  std::string error;
  int frames_after = 0;
  const std::int64_t until = lasercam::monotonic_us() + 3'000'000;
  while (error.empty() && lasercam::monotonic_us() < until) {
    auto f = next_frame(cam, 500, error);
    if (f) ++frames_after;
  }
  check(key + ".reported", !error.empty(),
        error.empty() ? "no error within 3 s (" + std::to_string(frames_after) + " frames)"
                      : error + " (after " + std::to_string(frames_after) + " more frames)");
  auto again = reopen(cam, 30);
  check(key + ".reopened", again.has_value(), again ? cam.describe() : again.error().message);
  if (!again) return;
  StreamStats after = stream(cam, 5, clock);
  check(key + ".streams_again", after.frames == 5 && after.encoded == 5,
        std::to_string(after.frames) + " frames, " + std::to_string(after.encoded) +
            " encoded " + after.error);
  cam.close();
  check(key + ".closed", cam.mapped_buffers() == 0 && video_mappings() == 0 && video_fds() == 0,
        "mapped " + std::to_string(video_mappings()) + ", fds " + std::to_string(video_fds()));
}

void capture_mode(const std::string& device) {
  const lasercam::DaemonClock clock;
  V4l2Camera cam(settings_for(device, 640, 480));
  auto opened = cam.open();
  check("open", opened.has_value(), opened ? cam.describe() : opened.error().message);
  if (!opened) return;
  check("querycap", cam.driver() == "vivid",
        "driver '" + cam.driver() + "', card '" + cam.card() + "'");
  const auto& fmt = cam.format();
  check("mjpeg_falls_back_to_yuyv",
        fmt.fourcc == lasercamd::fourcc('Y', 'U', 'Y', 'V') && contains(cam.notes(), "asked MJPG"),
        lasercamd::fourcc_name(fmt.fourcc) + " " + std::to_string(fmt.width) + "x" +
            std::to_string(fmt.height) + ", notes: " + cam.notes());
  check("size_640x480", fmt.width == 640 && fmt.height == 480,
        std::to_string(fmt.width) + "x" + std::to_string(fmt.height) + " stride " +
            std::to_string(fmt.bytes_per_line));
  check("reqbufs_at_least_4", fmt.buffers >= 4 && cam.mapped_buffers() == fmt.buffers,
        std::to_string(fmt.buffers) + " granted, " + std::to_string(cam.mapped_buffers()) +
            " mapped");
  check("streamon", cam.streaming(), "streaming");
  check("monotonic_timestamps", fmt.monotonic_timestamps,
        fmt.timestamp_start_of_exposure ? "start of exposure" : "end of frame");

  // Pass 1: dequeue and requeue only, so that the loop keeps up with the driver.
  const int kFrames = 40;
  StreamStats st = stream(cam, kFrames, clock, false);
  check("dequeued_requeued", st.frames == kFrames && cam.frames() == kFrames,
        std::to_string(st.frames) + " frames through " + std::to_string(fmt.buffers) +
            " buffers " + st.error);
  check("timestamps_increasing", st.increasing == st.frames && st.frames > 0,
        std::to_string(st.increasing) + "/" + std::to_string(st.frames));
  check("timestamps_on_daemon_clock",
        st.waited >= kFrames / 2 && st.on_clock == st.waited,
        std::to_string(st.on_clock) + "/" + std::to_string(st.waited) +
            " frames dequeued on arrival were 0.." + std::to_string(1000.0 / fmt.fps) +
            " ms (one frame period) after their exposure start on the daemon clock; lag " +
            std::to_string(st.min_lag_ms) + ".." + std::to_string(st.max_lag_ms) + " ms");
  // Pass 2: the same stream, every frame encoded by the daemon's encoder and decoded back.
  const int kEncoded = 30;
  StreamStats enc = stream(cam, kEncoded, clock, true);
  check("jpeg_round_trip",
        enc.frames == kEncoded && enc.encoded == kEncoded && enc.increasing == kEncoded &&
            enc.luma_error >= 0 && enc.luma_error < 4.0,
        std::to_string(enc.encoded) + "/" + std::to_string(enc.frames) +
            " encoded, decoded at 640x480 4:2:2, timestamps increasing " +
            std::to_string(enc.increasing) + "/" + std::to_string(enc.frames) +
            ", mean |dY| of the first frame " + std::to_string(enc.luma_error) + " " + enc.error);

  check("no_allocation_per_frame", g_read_news == 0 && g_encode_news == 0,
        std::to_string(g_read_news) + " operator new calls in " +
            std::to_string(st.frames + enc.frames) + " read()s, " +
            std::to_string(g_encode_news) + " in " + std::to_string(enc.frames) + " encodes");
  cam.close();
  check("streamoff_close", !cam.streaming() && cam.fd() < 0, cam.describe());
  {
    // Nothing leaked: no mapping or fd of the device left, and a new owner may allocate
    // buffers (vb2 refuses with EBUSY while another file handle owns them).
    const int fd = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
    v4l2_requestbuffers req{};
    req.count = 4;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    const bool reqbufs = fd >= 0 && ::ioctl(fd, VIDIOC_REQBUFS, &req) == 0;
    req.count = 0;
    if (fd >= 0) ::ioctl(fd, VIDIOC_REQBUFS, &req);
    if (fd >= 0) ::close(fd);
    check("no_leaked_buffers",
          cam.mapped_buffers() == 0 && video_mappings() == 0 && video_fds() == 0 && reqbufs,
          "mappings " + std::to_string(video_mappings()) + ", fds " +
              std::to_string(video_fds()) + ", fresh REQBUFS " + (reqbufs ? "ok" : "refused"));
  }

  {
    // A size vivid does not offer: it picks one; the backend streams that and says so.
    V4l2Camera odd(settings_for(device, 1000, 700));
    auto r = odd.open();
    const auto& f = odd.format();
    check("unsupported_size_reported",
          r.has_value() && (f.width != 1000 || f.height != 700) &&
              contains(odd.notes(), "asked MJPG 1000x700, driver chose YUYV " +
                                        std::to_string(f.width) + "x" + std::to_string(f.height)),
          r ? odd.describe() : r.error().message);
    if (r) {
      StreamStats s = stream(odd, 3, clock);
      check("unsupported_size_streams", s.frames == 3 && s.encoded == 3,
            std::to_string(s.encoded) + "/3 frames encoded and decoded at " +
                std::to_string(f.width) + "x" + std::to_string(f.height) + " " + s.error);
    }
  }

  {
    V4l2Camera missing(settings_for("/dev/video9", 640, 480));
    auto r = missing.open();
    check("missing_device_reported",
          !r && contains(r.error().message, "/dev/video9: open:") && missing.fd() < 0,
          r ? "opened?" : r.error().message);
  }

  fault(device, "inject_vidioc_qbuf_error", true, clock);
  fault(device, "inject_fatal_streaming_error", true, clock);
  fault(device, "disconnect", false, clock);
}

void not_capture_mode(const std::string& device) {
  V4l2Camera cam(settings_for(device, 640, 480));
  auto r = cam.open();
  check("output_node_refused",
        !r && contains(r.error().message, device + ": VIDIOC_QUERYCAP: not a video capture"),
        r ? "opened: " + cam.describe() : r.error().message);
  check("output_node_nothing_held",
        cam.fd() < 0 && cam.mapped_buffers() == 0 && video_fds() == 0, "fd closed");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s capture|not-capture DEVICE\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  ::alarm(45);  // never hang the VM: SIGALRM kills us, the script sees no verdict
  if (mode == "capture") {
    capture_mode(argv[2]);
  } else if (mode == "not-capture") {
    not_capture_mode(argv[2]);
  } else {
    std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
    return 2;
  }
  const bool pass = g_total > 0 && g_passed == g_total;
  std::printf("V4L2-VM-TEST %s VERDICT: %s (%d/%d checks)\n", mode.c_str(),
              pass ? "PASS" : "FAIL", g_passed, g_total);
  std::fflush(stdout);
  return pass ? 0 : 1;
}
