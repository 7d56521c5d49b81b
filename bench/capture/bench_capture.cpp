// The capture path's cost: YUYV 640x480 -> JPEG with the daemon's JpegEncoder, against a
// baseline in the same run (a raw copy of each frame buffer, what passing a frame on costs
// at least).
//   lasercam_bench_capture [--frames N] [--quality Q]
//       synthetic YUYV frames on the host (no camera needed)
//   lasercam_bench_capture --device /dev/video0 [--frames N] [--quality Q]
//       frames from a V4L2 device through V4l2Camera (in the VM: vivid), two passes over the
//       same device: copy each frame (baseline), then encode each frame
// Prints lines starting with "BENCH" (the VM script passes them through): the frame rate,
// CPU time per frame (process CPU: dequeue, requeue, poll and the work on the frame) and
// the ratio of encoding to the baseline.
#include <poll.h>
#include <time.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "jpeg_encoder.hpp"
#include "lasercam/clock.hpp"
#include "v4l2_camera.hpp"

namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
volatile unsigned g_sink = 0;

std::int64_t cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

struct Pass {
  const char* name = "";
  int frames = 0;
  std::int64_t cpu_us = 0;
  std::int64_t wall_us = 0;
  std::size_t bytes_out = 0;  // bytes produced per frame (copy: frame size; encode: JPEG size)
  [[nodiscard]] double cpu_per_frame_us() const {
    return frames > 0 ? static_cast<double>(cpu_us) / frames : 0.0;
  }
  [[nodiscard]] double fps() const {
    return wall_us > 0 ? 1e6 * frames / static_cast<double>(wall_us) : 0.0;
  }
};

void report(const char* source, const Pass& base, const Pass& enc, double device_fps) {
  std::printf("BENCH capture source=%s size=%dx%d frames=%d\n", source, kWidth, kHeight,
              enc.frames);
  for (const Pass* p : {&base, &enc}) {
    std::printf("BENCH   %-22s %9.1f us CPU/frame  %8.1f frames/s  %8zu bytes/frame\n", p->name,
                p->cpu_per_frame_us(), p->fps(), p->bytes_out / static_cast<std::size_t>(
                                                                   p->frames > 0 ? p->frames : 1));
  }
  if (device_fps > 0) std::printf("BENCH   device frame rate (timestamps) %.2f frames/s\n", device_fps);
  const double ratio = base.cpu_per_frame_us() > 0 ? enc.cpu_per_frame_us() / base.cpu_per_frame_us() : 0;
  std::printf("BENCH   ratio encode/copy CPU per frame: %.1f\n", ratio);
  if (device_fps > 0) {
    std::printf("BENCH   share of one core at the device rate: copy %.2f%%, encode %.2f%%\n",
                100.0 * base.cpu_per_frame_us() * device_fps / 1e6,
                100.0 * enc.cpu_per_frame_us() * device_fps / 1e6);
  }
  std::fflush(stdout);
}

// Synthetic frames: a few different moving patterns with sensor-like noise, so the encoder
// sees natural-looking data rather than one cached frame.
std::vector<std::vector<std::uint8_t>> synthetic_frames(int count) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 3.0);
  std::vector<std::vector<std::uint8_t>> frames;
  for (int k = 0; k < count; ++k) {
    std::vector<std::uint8_t> f(static_cast<std::size_t>(2 * kWidth) * kHeight);
    for (int r = 0; r < kHeight; ++r) {
      for (int c = 0; c < kWidth; c += 2) {
        std::uint8_t* px = f.data() + static_cast<std::size_t>(r) * 2 * kWidth + 2 * c;
        auto y = [&](int x) {
          const bool check = (((x + 8 * k) / 40) + (r / 40)) % 2 == 0;
          const double v = 60 + 0.2 * x + (check ? 60 : 0) + noise(rng);
          return static_cast<std::uint8_t>(v < 16 ? 16 : (v > 235 ? 235 : v));
        };
        px[0] = y(c);
        px[1] = static_cast<std::uint8_t>(100 + (r * 56) / kHeight);
        px[2] = y(c + 1);
        px[3] = static_cast<std::uint8_t>(150 - (c * 40) / kWidth);
      }
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

int run_synthetic(int frames, int quality) {
  const auto inputs = synthetic_frames(8);
  std::vector<std::uint8_t> copy(inputs[0].size());
  auto enc = lasercamd::JpegEncoder::create(kWidth, kHeight, quality);
  if (!enc) {
    std::fprintf(stderr, "%s\n", enc.error().message.c_str());
    return 1;
  }
  Pass base{"copy (baseline)"};
  Pass jpeg{"YUYV->JPEG"};
  // Warm-up: first-touch page faults and SIMD dispatch are not the steady state.
  for (const auto& f : inputs) (void)enc->encode_yuyv(f);
  std::int64_t c0 = cpu_us();
  std::int64_t w0 = lasercam::monotonic_us();
  for (int i = 0; i < frames; ++i) {
    const auto& f = inputs[static_cast<std::size_t>(i) % inputs.size()];
    std::memcpy(copy.data(), f.data(), f.size());
    g_sink = g_sink + copy[static_cast<std::size_t>(i) % copy.size()];  // keeps the copy
    base.bytes_out += copy.size();
  }
  base.cpu_us = cpu_us() - c0;
  base.wall_us = lasercam::monotonic_us() - w0;
  base.frames = frames;
  c0 = cpu_us();
  w0 = lasercam::monotonic_us();
  for (int i = 0; i < frames; ++i) {
    auto out = enc->encode_yuyv(inputs[static_cast<std::size_t>(i) % inputs.size()]);
    if (!out) {
      std::fprintf(stderr, "%s\n", out.error().message.c_str());
      return 1;
    }
    jpeg.bytes_out += out->size();
  }
  jpeg.cpu_us = cpu_us() - c0;
  jpeg.wall_us = lasercam::monotonic_us() - w0;
  jpeg.frames = frames;
  report("synthetic", base, jpeg, 0.0);
  return 0;
}

// One pass over the device: `frames` frames, each copied or encoded.
bool device_pass(lasercamd::V4l2Camera& cam, int frames, lasercamd::JpegEncoder* enc,
                 std::vector<std::uint8_t>& copy, Pass& pass, double& device_fps) {
  pass.frames = 0;
  std::int64_t first_ts = 0;
  std::int64_t last_ts = 0;
  const std::int64_t c0 = cpu_us();
  const std::int64_t w0 = lasercam::monotonic_us();
  while (pass.frames < frames) {
    pollfd p{cam.fd(), POLLIN, 0};
    const int n = ::poll(&p, 1, 3000);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      std::fprintf(stderr, "no frame within 3 s\n");
      return false;
    }
    auto r = cam.read();
    if (!r) {
      std::fprintf(stderr, "%s\n", r.error().message.c_str());
      return false;
    }
    if (!*r) continue;
    const lasercamd::CameraFrame& f = **r;
    if (pass.frames == 0) first_ts = f.exposure_start_mono_us;
    last_ts = f.exposure_start_mono_us;
    if (enc != nullptr) {
      auto out = enc->encode_yuyv(f.data, static_cast<int>(cam.format().bytes_per_line));
      if (!out) {
        std::fprintf(stderr, "%s\n", out.error().message.c_str());
        return false;
      }
      pass.bytes_out += out->size();
    } else {
      const std::size_t n_bytes = std::min(copy.size(), f.data.size());
      std::memcpy(copy.data(), f.data.data(), n_bytes);
      g_sink = g_sink + copy[static_cast<std::size_t>(pass.frames) % n_bytes];
      pass.bytes_out += n_bytes;
    }
    ++pass.frames;
  }
  pass.cpu_us = cpu_us() - c0;
  pass.wall_us = lasercam::monotonic_us() - w0;
  if (pass.frames > 1 && last_ts > first_ts) {
    device_fps = 1e6 * (pass.frames - 1) / static_cast<double>(last_ts - first_ts);
  }
  return true;
}

int run_device(const std::string& device, int frames, int quality) {
  lasercamd::CameraSettings s;
  s.device = device;
  s.width = kWidth;
  s.height = kHeight;
  s.fps = 30;
  lasercamd::V4l2Camera cam(s);
  if (auto r = cam.open(); !r) {
    std::fprintf(stderr, "%s\n", r.error().message.c_str());
    return 1;
  }
  std::printf("BENCH camera %s\n", cam.describe().c_str());
  if (cam.format().fourcc != lasercamd::fourcc('Y', 'U', 'Y', 'V')) {
    std::fprintf(stderr, "bench needs YUYV frames\n");
    return 1;
  }
  auto enc = lasercamd::JpegEncoder::create(cam.format().width, cam.format().height, quality);
  if (!enc) {
    std::fprintf(stderr, "%s\n", enc.error().message.c_str());
    return 1;
  }
  std::vector<std::uint8_t> copy(cam.format().size_image);
  Pass warm{"warm-up"};
  Pass base{"copy (baseline)"};
  Pass jpeg{"YUYV->JPEG"};
  double fps_warm = 0;
  double fps_base = 0;
  double fps_jpeg = 0;
  if (!device_pass(cam, 5, &*enc, copy, warm, fps_warm) ||
      !device_pass(cam, frames, nullptr, copy, base, fps_base) ||
      !device_pass(cam, frames, &*enc, copy, jpeg, fps_jpeg)) {
    return 1;
  }
  cam.close();
  report(device.c_str(), base, jpeg, fps_jpeg);
  std::printf("BENCH   device frame rate during the copy pass %.2f frames/s\n", fps_base);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string device;
  int frames = -1;
  int quality = 90;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--device" && i + 1 < argc) {
      device = argv[++i];
    } else if (a == "--frames" && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else if (a == "--quality" && i + 1 < argc) {
      quality = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: %s [--device /dev/videoN] [--frames N] [--quality 1..100]\n",
                   argv[0]);
      return 2;
    }
  }
  if (device.empty()) return run_synthetic(frames > 0 ? frames : 300, quality);
  return run_device(device, frames > 0 ? frames : 50, quality);
}
