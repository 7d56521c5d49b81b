// Host tests of the V4L2 backend's error paths (no camera needed) and of the YUYV -> JPEG
// encoder on synthetic frames. The driver paths are tested against vivid in the VM test.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "jpeg_encoder.hpp"
#include "lasercam/unique_fd.hpp"
#include "v4l2_camera.hpp"

namespace {

using lasercamd::CameraSettings;
using lasercamd::JpegEncoder;
using lasercamd::V4l2Camera;

// A smooth synthetic YUYV frame (luma ramp plus a disc, chroma ramps), rows `stride` apart.
std::vector<std::uint8_t> synthetic_yuyv(int width, int height, int stride) {
  std::vector<std::uint8_t> frame(static_cast<std::size_t>(stride) * height, 0xEE);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; c += 2) {
      std::uint8_t* px = frame.data() + static_cast<std::size_t>(r) * stride + 2 * c;
      auto luma = [&](int x) {
        const double dx = x - width / 2.0;
        const double dy = r - height / 2.0;
        const bool disc = dx * dx + dy * dy < (height / 4.0) * (height / 4.0);
        return static_cast<std::uint8_t>(16 + (200 * x) / width + (disc ? 30 : 0));
      };
      px[0] = luma(c);
      px[1] = static_cast<std::uint8_t>(64 + (128 * r) / height);
      px[2] = luma(c + 1);
      px[3] = static_cast<std::uint8_t>(192 - (128 * c) / width);
    }
  }
  return frame;
}

double mean_luma_error(const std::vector<std::uint8_t>& yuyv, int stride,
                       const std::vector<std::uint8_t>& luma, int width, int height) {
  double sum = 0.0;
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      sum += std::abs(yuyv[static_cast<std::size_t>(r) * stride + 2 * c] -
                      luma[static_cast<std::size_t>(r) * width + c]);
    }
  }
  return sum / (static_cast<double>(width) * height);
}

TEST(V4l2JpegEncoder, RoundTripKeepsSizeAndLuma) {
  constexpr int kW = 640;
  constexpr int kH = 480;
  auto frame = synthetic_yuyv(kW, kH, 2 * kW);
  auto enc = JpegEncoder::create(kW, kH, 90);
  ASSERT_TRUE(enc) << enc.error().message;
  auto jpeg = enc->encode_yuyv(frame);
  ASSERT_TRUE(jpeg) << jpeg.error().message;
  ASSERT_GT(jpeg->size(), 100u);
  EXPECT_EQ((*jpeg)[0], 0xFF);
  EXPECT_EQ((*jpeg)[1], 0xD8);  // SOI
  std::vector<std::uint8_t> luma;
  auto info = lasercamd::decode_jpeg(*jpeg, &luma);
  ASSERT_TRUE(info) << info.error().message;
  EXPECT_EQ(info->width, kW);
  EXPECT_EQ(info->height, kH);
  EXPECT_TRUE(info->subsampling_422);
  // Quality 90 on a smooth image: the mean luma error stays within a couple of levels.
  EXPECT_LT(mean_luma_error(frame, 2 * kW, luma, kW, kH), 2.0);
}

TEST(V4l2JpegEncoder, HonoursRowStrideAndReusesItsBuffer) {
  constexpr int kW = 320;
  constexpr int kH = 240;
  constexpr int kStride = 2 * kW + 64;
  auto frame = synthetic_yuyv(kW, kH, kStride);
  auto enc = JpegEncoder::create(kW, kH, 85);
  ASSERT_TRUE(enc);
  auto first = enc->encode_yuyv(frame, kStride);
  ASSERT_TRUE(first);
  const std::uint8_t* where = first->data();
  std::vector<std::uint8_t> luma;
  auto info = lasercamd::decode_jpeg(*first, &luma);
  ASSERT_TRUE(info);
  EXPECT_LT(mean_luma_error(frame, kStride, luma, kW, kH), 2.5);
  auto second = enc->encode_yuyv(frame, kStride);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->data(), where);  // the output buffer was allocated once
  EXPECT_EQ(second->size(), first->size());
}

TEST(V4l2JpegEncoder, QualityChangesTheSize) {
  constexpr int kW = 320;
  constexpr int kH = 240;
  std::mt19937 rng(7);
  std::vector<std::uint8_t> noisy(static_cast<std::size_t>(2 * kW) * kH);
  for (auto& b : noisy) b = static_cast<std::uint8_t>(rng() & 0xff);
  auto enc = JpegEncoder::create(kW, kH, 95);
  ASSERT_TRUE(enc);
  const std::size_t high = enc->encode_yuyv(noisy)->size();
  enc->set_quality(30);
  const std::size_t low = enc->encode_yuyv(noisy)->size();
  EXPECT_LT(low, high / 2);
}

TEST(V4l2JpegEncoder, RejectsBadInput) {
  EXPECT_FALSE(JpegEncoder::create(641, 480, 90));
  EXPECT_FALSE(JpegEncoder::create(0, 480, 90));
  EXPECT_FALSE(JpegEncoder::create(640, 480, 0));
  EXPECT_FALSE(JpegEncoder::create(640, 480, 101));
  auto enc = JpegEncoder::create(64, 48, 90);
  ASSERT_TRUE(enc);
  std::vector<std::uint8_t> short_frame(2 * 64 * 48 - 1);
  auto r = enc->encode_yuyv(short_frame);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("6143 bytes"), std::string::npos) << r.error().message;
  std::vector<std::uint8_t> frame(2 * 64 * 48);
  EXPECT_FALSE(enc->encode_yuyv(frame, 100));  // stride shorter than a row
  const std::uint8_t not_jpeg[] = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_FALSE(lasercamd::decode_jpeg(not_jpeg));
}

CameraSettings settings(const std::string& device) {
  CameraSettings s;
  s.device = device;
  return s;
}

TEST(V4l2Camera, MissingDeviceNamesDeviceAndStep) {
  V4l2Camera cam(settings("/nonexistent/video7"));
  auto r = cam.open();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message.rfind("/nonexistent/video7: open: ", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find("(-2)"), std::string::npos) << r.error().message;
  EXPECT_EQ(cam.fd(), -1);
  EXPECT_NE(cam.describe().find("closed"), std::string::npos);
}

TEST(V4l2Camera, NotAVideoDeviceFailsAtQuerycap) {
  V4l2Camera cam(settings("/dev/null"));
  auto r = cam.open();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message.rfind("/dev/null: VIDIOC_QUERYCAP: ", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find("(-25)"), std::string::npos) << r.error().message;  // ENOTTY
  EXPECT_EQ(cam.fd(), -1);  // cleaned up after the failed open
  EXPECT_EQ(cam.mapped_buffers(), 0);
}

TEST(V4l2Camera, ReadWhenClosedIsAnError) {
  V4l2Camera cam(settings("/dev/video0"));
  auto r = cam.read();
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("/dev/video0: read: not streaming"), std::string::npos);
  cam.close();  // closing twice is harmless
  cam.close();
}

TEST(V4l2Camera, FourccNames) {
  EXPECT_EQ(lasercamd::fourcc_name(lasercamd::fourcc('Y', 'U', 'Y', 'V')), "YUYV");
  EXPECT_EQ(lasercamd::fourcc_name(lasercamd::fourcc('M', 'J', 'P', 'G')), "MJPG");
  EXPECT_EQ(lasercamd::fourcc_name(0), "????");
}

TEST(V4l2UniqueFd, ClosesOnceAndMoves) {
  const int raw = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  ASSERT_GE(raw, 0);
  lasercam::UniqueFd a(raw);
  lasercam::UniqueFd b(std::move(a));
  EXPECT_FALSE(a.valid());  // NOLINT(bugprone-use-after-move): moved-from state is defined
  EXPECT_EQ(b.get(), raw);
  b.reset();
  EXPECT_EQ(::fcntl(raw, F_GETFD), -1);  // closed
  lasercam::UniqueFd c(::open("/dev/null", O_RDONLY | O_CLOEXEC));
  const int kept = c.release();
  EXPECT_FALSE(c.valid());
  EXPECT_NE(::fcntl(kept, F_GETFD), -1);  // release() did not close
  ::close(kept);
}

}  // namespace
