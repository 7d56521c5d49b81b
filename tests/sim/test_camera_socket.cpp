#include <gtest/gtest.h>

#include <numeric>

#include "lasercam/camera_socket.hpp"

using namespace lasercam::camsock;

namespace {
FrameHeader sample() {
  FrameHeader h;
  h.sequence = 42;
  h.width = 640;
  h.height = 480;
  h.exposure_start_mono_us = 1234567890123LL;
  h.exposure_us = 8000;
  return h;
}
}  // namespace

TEST(CameraSocket, HeaderLayoutIsLittleEndian) {
  auto h = sample();
  h.payload_bytes = 0x01020304;
  const auto b = encode_header(h);
  EXPECT_EQ(b[0], 'L');
  EXPECT_EQ(b[3], 'M');
  EXPECT_EQ(b[4], 1);
  EXPECT_EQ(b[6], 48);
  EXPECT_EQ(b[8], 42);
  EXPECT_EQ(b[12], 0x80);  // 640 = 0x280
  EXPECT_EQ(b[13], 0x02);
  EXPECT_EQ(b[20], 'M');
  EXPECT_EQ(b[23], 'G');
  EXPECT_EQ(b[40], 0x04);
  EXPECT_EQ(b[43], 0x01);
}

TEST(CameraSocket, RoundTrip) {
  auto h = sample();
  h.exposure_start_mono_us = -5;
  h.payload_bytes = 10;
  const auto b = encode_header(h);
  auto d = decode_header(b);
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(d->sequence, 42u);
  EXPECT_EQ(d->width, 640u);
  EXPECT_EQ(d->height, 480u);
  EXPECT_EQ(d->fourcc, kFourccMjpg);
  EXPECT_EQ(d->exposure_start_mono_us, -5);
  EXPECT_EQ(d->exposure_us, 8000);
  EXPECT_EQ(d->payload_bytes, 10u);
}

TEST(CameraSocket, RejectsBadHeaders) {
  auto good = encode_header(sample());
  EXPECT_FALSE(decode_header(std::span(good).first(47)));
  auto bad = good;
  bad[0] = 'X';
  EXPECT_FALSE(decode_header(bad));
  bad = good;
  bad[4] = 2;
  EXPECT_FALSE(decode_header(bad));
  bad = good;
  bad[6] = 40;
  EXPECT_FALSE(decode_header(bad));
  auto h = sample();
  h.width = 0;
  EXPECT_FALSE(decode_header(encode_header(h)));
  h = sample();
  h.payload_bytes = kMaxPayloadBytes + 1;
  EXPECT_FALSE(decode_header(encode_header(h)));
  h = sample();
  h.exposure_us = -1;
  EXPECT_FALSE(decode_header(encode_header(h)));
}

TEST(CameraSocket, ReaderAssemblesFramesFromArbitraryChunks) {
  std::vector<std::uint8_t> stream;
  for (std::uint32_t k = 0; k < 5; ++k) {
    auto h = sample();
    h.sequence = k;
    std::vector<std::uint8_t> payload(100 + k * 37);
    std::iota(payload.begin(), payload.end(), static_cast<std::uint8_t>(k));
    const auto f = encode_frame(h, payload);
    stream.insert(stream.end(), f.begin(), f.end());
  }
  for (std::size_t chunk : {1u, 7u, 48u, 1000u}) {
    FrameReader r;
    std::vector<Frame> got;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      const std::size_t n = std::min(chunk, stream.size() - i);
      r.feed(std::span(stream).subspan(i, n));
      while (true) {
        auto f = r.next();
        ASSERT_TRUE(f) << f.error().message;
        if (!*f) break;
        got.push_back(std::move(**f));
      }
    }
    ASSERT_EQ(got.size(), 5u) << "chunk " << chunk;
    for (std::uint32_t k = 0; k < 5; ++k) {
      EXPECT_EQ(got[k].header.sequence, k);
      ASSERT_EQ(got[k].payload.size(), 100 + k * 37);
      EXPECT_EQ(got[k].payload[0], k);
    }
    EXPECT_EQ(r.buffered(), 0u);
  }
}

TEST(CameraSocket, ReaderErrorSticksUntilReset) {
  FrameReader r;
  std::vector<std::uint8_t> junk(60, 0xAA);
  r.feed(junk);
  EXPECT_FALSE(r.next());
  EXPECT_FALSE(r.next());
  r.reset();
  const auto f = encode_frame(sample(), std::vector<std::uint8_t>(3, 1));
  r.feed(f);
  auto got = r.next();
  ASSERT_TRUE(got);
  ASSERT_TRUE(*got);
  EXPECT_EQ((*got)->payload.size(), 3u);
}
