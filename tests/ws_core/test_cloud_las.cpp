// LAS files: our writer read back by our reader (millimetre coordinates, every attribute),
// the header as the LAS 1.4 specification wants it for point format 7, files in the other
// point formats built here byte by byte from the specification's tables, and errors that name
// the file and the field. (laspy reading ours, and ours reading laspy's: las_laspy.py.)
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lasercam/ws/cloud_io.hpp"

namespace lasercam::ws {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = fs::path(LASERCAM_BINARY_DIR) / "test-tmp" / "ws_core_cloud_las";
  fs::create_directories(d);
  return d;
}

// A cloud far from the origin (the offsets matter), with every attribute; some points
// uncoloured, intensities with fractions the 1/256 steps hold exactly.
Cloud survey_cloud(std::size_t n = 2000) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-30.0f, 30.0f);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.xyz.emplace_back(1234.5f + u(rng), -567.25f + u(rng), 12.0f + 0.1f * u(rng));
    c.intensity.push_back(static_cast<float>(i % 4) + (i % 7 == 0 ? 0.5f : 0.0f));
    c.rgb.push_back(Rgb{static_cast<std::uint8_t>(i * 7), static_cast<std::uint8_t>(255 - i % 256),
                        static_cast<std::uint8_t>((i * 31) % 256)});
    c.weight.push_back(i % 5 == 0 ? Cloud::kNoColour : static_cast<float>(i % 100) / 99.0f);
    c.row.push_back(static_cast<std::uint16_t>(i / 361));
    c.col.push_back(static_cast<std::uint16_t>(i % 361));
    c.time_s.push_back(1e-6 * static_cast<double>(i) * 13.3 + 0.123456789);
    c.capture.push_back(static_cast<std::uint16_t>(i % 3 + 40000));
  }
  c.grid_rows = static_cast<int>(n / 361) + 3;
  c.grid_cols = 361;
  return c;
}

std::vector<unsigned char> file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T>
T at(const std::vector<unsigned char>& b, std::size_t offset) {
  T v;
  std::memcpy(&v, b.data() + offset, sizeof(T));
  return v;
}

// Half a millimetre (the rounding), plus the float's own resolution at that magnitude.
float tolerance(float v) { return 0.0005f + 2.0f * std::abs(v) * std::numeric_limits<float>::epsilon(); }

TEST(CloudLas, RoundTripWithinHalfAMillimetreAndEveryAttributeExact) {
  const Cloud c = survey_cloud();
  const std::string path = (temp_dir() / "survey.las").string();
  ASSERT_TRUE(write_cloud(path, c).has_value());
  auto r = read_cloud(path);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_EQ(r->size(), c.size());
  ASSERT_TRUE(r->has_intensity() && r->has_colour() && r->has_grid() && r->has_time() && r->has_capture());
  EXPECT_EQ(r->grid_rows, c.grid_rows);
  EXPECT_EQ(r->grid_cols, c.grid_cols);
  double worst = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      ASSERT_NEAR(r->xyz[i][a], c.xyz[i][a], tolerance(c.xyz[i][a])) << "point " << i << " axis " << a;
      worst = std::max(worst, std::abs(static_cast<double>(r->xyz[i][a]) - c.xyz[i][a]));
    }
    ASSERT_EQ(r->intensity[i], c.intensity[i]) << i;
    ASSERT_EQ(r->weight[i], c.weight[i]) << i;
    // Uncoloured points carry black; coloured ones their colour, exactly (x257 and back).
    ASSERT_EQ(r->rgb[i], c.weight[i] >= 0.0f ? c.rgb[i] : Rgb{}) << i;
    ASSERT_EQ(r->time_s[i], c.time_s[i]) << i;
    ASSERT_EQ(r->row[i], c.row[i]) << i;
    ASSERT_EQ(r->col[i], c.col[i]) << i;
    ASSERT_EQ(r->capture[i], c.capture[i]) << i;
  }
  EXPECT_GT(worst, 1e-5);  // really quantised: the test would notice a float copy
}

TEST(CloudLas, HeaderIsLas14PointFormat7WithMillimetreScaleAndFloorOffsets) {
  const Cloud c = survey_cloud(500);
  const fs::path path = temp_dir() / "header.las";
  ASSERT_TRUE(write_las(path.string(), c).has_value());
  const auto b = file_bytes(path);
  ASSERT_GE(b.size(), 375u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "LASF");
  EXPECT_EQ(at<std::uint16_t>(b, 6), 1u << 4);  // global encoding: WKT, GPS week time
  EXPECT_EQ(b[24], 1);
  EXPECT_EQ(b[25], 4);
  EXPECT_EQ(at<std::uint16_t>(b, 94), 375);
  EXPECT_EQ(b[104], 7);
  const std::size_t record = at<std::uint16_t>(b, 105);
  EXPECT_EQ(record, 36u + 4u + 2u + 2u);  // weight, row, col
  EXPECT_EQ(at<std::uint32_t>(b, 107), 0u);  // legacy count: 0 for format 7
  EXPECT_EQ(at<std::uint64_t>(b, 247), c.size());
  EXPECT_EQ(at<std::uint64_t>(b, 255), c.size());  // all points are return 1
  const std::size_t point_offset = at<std::uint32_t>(b, 96);
  EXPECT_EQ(b.size(), point_offset + record * c.size());
  EXPECT_EQ(at<std::uint32_t>(b, 100), 2u);  // ours and the Extra Bytes VLR
  Eigen::Vector3d lo = c.xyz[0].cast<double>(), hi = lo;
  for (const auto& p : c.xyz) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(at<double>(b, 131 + 8 * a), 0.001);
    EXPECT_EQ(at<double>(b, 155 + 8 * a), std::floor(lo[a])) << a;
    EXPECT_NEAR(at<double>(b, 179 + 16 * a), hi[a], 0.0005) << a;  // max
    EXPECT_NEAR(at<double>(b, 187 + 16 * a), lo[a], 0.0005) << a;  // min
  }
  // The first point's record, field by field (format 7).
  const std::size_t p = point_offset;
  EXPECT_EQ(at<std::int32_t>(b, p), std::lround((c.xyz[0].x() - std::floor(lo.x())) / 0.001));
  EXPECT_EQ(at<std::uint16_t>(b, p + 12), std::lround(256 * c.intensity[0]));
  EXPECT_EQ(b[p + 14], 0x11);  // return 1 of 1
  EXPECT_EQ(at<std::uint16_t>(b, p + 20), c.capture[0]);
  EXPECT_EQ(at<double>(b, p + 22), c.time_s[0]);
  const std::size_t q = p + record;  // point 1 is coloured (point 0 is not)
  EXPECT_EQ(at<std::uint16_t>(b, q + 30), c.rgb[1].r * 257);
  EXPECT_EQ(at<std::uint16_t>(b, q + 32), c.rgb[1].g * 257);
  EXPECT_EQ(at<std::uint16_t>(b, q + 34), c.rgb[1].b * 257);
  EXPECT_EQ(at<std::uint16_t>(b, p + 30), 0);  // point 0: no colour, black
  EXPECT_EQ(at<float>(b, p + 36), Cloud::kNoColour);
}

TEST(CloudLas, SweepWithoutColourStaysUncolouredAndEmptyCloudRoundTrips) {
  Cloud c = survey_cloud(300);
  c.rgb.clear();
  c.weight.clear();
  c.capture.clear();
  const std::string path = (temp_dir() / "sweep.las").string();
  ASSERT_TRUE(write_las(path, c).has_value());
  auto r = read_las(path);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_FALSE(r->has_colour());
  EXPECT_FALSE(r->has_capture());
  EXPECT_TRUE(r->has_time() && r->has_intensity() && r->has_grid());
  const auto b = file_bytes(path);
  EXPECT_EQ(at<std::uint16_t>(b, 105), 36 + 2 + 2);  // format 7, then row and col
  EXPECT_EQ(b.size(), at<std::uint32_t>(b, 96) + 300u * 40u);

  const std::string empty = (temp_dir() / "empty.las").string();
  ASSERT_TRUE(write_las(empty, Cloud{}).has_value());
  auto e = read_las(empty);
  ASSERT_TRUE(e.has_value()) << e.error().message;
  EXPECT_TRUE(e->empty());
}

// A LAS file as another tool writes it, from the specification's tables: version 1.minor,
// the given point format, scale 0.01 and offsets (100, 200, 300), one foreign VLR, and
// `extra` undocumented bytes per record.
struct Foreign {
  int format = 3;
  int minor = 2;
  std::size_t extra = 3;
};

std::vector<unsigned char> foreign_las(const Foreign& f, std::size_t n) {
  static const std::size_t kSize[] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  static const int kTime[] = {-1, 20, -1, 20, 20, 20, 22, 22, 22, 22, 22};
  static const int kRgb[] = {-1, -1, 20, 28, -1, 28, -1, 30, 30, -1, 30};
  const std::size_t header = f.minor >= 4 ? 375 : f.minor == 3 ? 235 : 227;
  const std::size_t record = kSize[f.format] + f.extra;
  const std::size_t vlr = 54 + 10;
  std::vector<unsigned char> b(header + vlr + record * n, 0);
  auto put = [&](std::size_t o, auto v) { std::memcpy(b.data() + o, &v, sizeof(v)); };
  std::memcpy(b.data(), "LASF", 4);
  b[24] = 1;
  b[25] = static_cast<unsigned char>(f.minor);
  put(94, static_cast<std::uint16_t>(header));
  put(96, static_cast<std::uint32_t>(header + vlr));
  put(100, std::uint32_t{1});
  b[104] = static_cast<unsigned char>(f.format);
  put(105, static_cast<std::uint16_t>(record));
  put(107, static_cast<std::uint32_t>(f.format >= 6 ? 0 : n));
  for (int a = 0; a < 3; ++a) {
    put(131 + 8 * a, 0.01);
    put(155 + 8 * a, 100.0 * (a + 1));
  }
  if (f.minor >= 4) put(247, static_cast<std::uint64_t>(n));
  std::memcpy(b.data() + header + 2, "SomeoneElse", 11);  // a VLR we do not know
  put(header + 18, std::uint16_t{42});
  put(header + 20, std::uint16_t{10});
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t p = header + vlr + i * record;
    put(p, static_cast<std::int32_t>(i));            // x = 100 + 0.01 i
    put(p + 4, static_cast<std::int32_t>(-2 * i));   // y = 200 - 0.02 i
    put(p + 8, static_cast<std::int32_t>(i % 10));   // z = 300 + 0.01 (i % 10)
    put(p + 12, static_cast<std::uint16_t>(256 * (i % 4)));
    if (kTime[f.format] >= 0) put(p + kTime[f.format], 1000.0 + 0.5 * i);
    if (kRgb[f.format] >= 0) {
      put(p + kRgb[f.format], static_cast<std::uint16_t>(257 * (i % 256)));
      put(p + kRgb[f.format] + 2, static_cast<std::uint16_t>(65535));
      put(p + kRgb[f.format] + 4, static_cast<std::uint16_t>(0));
    }
    for (std::size_t k = 0; k < f.extra; ++k) b[p + kSize[f.format] + k] = 0xEE;
  }
  return b;
}

void write_bytes(const std::string& path, const std::vector<unsigned char>& b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()),
                                              static_cast<std::streamsize>(b.size()));
}

TEST(CloudLas, ReadsEveryPointFormatOfOtherToolsHonouringScaleAndOffset) {
  for (int format : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10}) {
    for (int minor : {2, 3, 4}) {
      if (format >= 6 && minor < 4) continue;  // formats 6-10 came with LAS 1.4
      if ((format == 4 || format == 5) && minor < 3) continue;
      SCOPED_TRACE("format " + std::to_string(format) + ", LAS 1." + std::to_string(minor));
      const std::size_t n = 300;
      const std::string path = (temp_dir() / ("foreign_" + std::to_string(format) + "_" +
                                              std::to_string(minor) + ".las")).string();
      write_bytes(path, foreign_las({format, minor, 3}, n));
      auto r = read_las(path);
      ASSERT_TRUE(r.has_value()) << r.error().message;
      ASSERT_EQ(r->size(), n);
      const bool time = format != 0 && format != 2;
      const bool rgb = format == 2 || format == 3 || format == 5 || format == 7 || format == 8 || format == 10;
      EXPECT_EQ(r->has_time(), time);
      EXPECT_EQ(r->has_colour(), rgb);
      EXPECT_FALSE(r->has_grid());
      EXPECT_FALSE(r->has_capture());
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_NEAR(r->xyz[i].x(), 100.0 + 0.01 * i, 1e-4) << i;
        ASSERT_NEAR(r->xyz[i].y(), 200.0 - 0.02 * i, 1e-4) << i;
        ASSERT_NEAR(r->xyz[i].z(), 300.0 + 0.01 * (i % 10), 1e-4) << i;
        ASSERT_EQ(r->intensity[i], static_cast<float>(i % 4)) << i;
        if (time) {
          ASSERT_EQ(r->time_s[i], 1000.0 + 0.5 * i) << i;
        }
        if (rgb) {
          ASSERT_EQ(r->rgb[i], (Rgb{static_cast<std::uint8_t>(i % 256), 255, 0})) << i;
          ASSERT_EQ(r->weight[i], 1.0f) << i;
        }
      }
    }
  }
}

std::string read_error(const std::string& name, const std::vector<unsigned char>& bytes) {
  const std::string path = (temp_dir() / name).string();
  write_bytes(path, bytes);
  auto r = read_cloud(path);
  if (r) return "(read without error)";
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  return r.error().message;
}

TEST(CloudLas, ErrorsNameTheFileAndTheField) {
  const auto good = foreign_las({3, 2, 0}, 50);
  auto has = [](const std::string& msg, const std::string& what) {
    return msg.find(what) != std::string::npos;
  };

  auto sig = good;
  sig[0] = 'X';
  EXPECT_TRUE(has(read_error("signature.las", sig), "signature")) << read_error("signature.las", sig);

  const std::vector<unsigned char> cut_header(good.begin(), good.begin() + 100);
  EXPECT_TRUE(has(read_error("cut_header.las", cut_header), "header cut short")) << read_error("cut_header.las", cut_header);

  auto cut = good;
  cut.resize(cut.size() - 10);
  const std::string cut_msg = read_error("cut.las", cut);
  EXPECT_TRUE(has(cut_msg, "announces 50 point records")) << cut_msg;

  auto many = good;
  const std::uint32_t lots = 4000000000u;
  std::memcpy(many.data() + 107, &lots, 4);
  EXPECT_TRUE(has(read_error("many.las", many), "4000000000")) << read_error("many.las", many);

  auto fmt = good;
  fmt[104] = 11;
  EXPECT_TRUE(has(read_error("format11.las", fmt), "point data record format 11"))
      << read_error("format11.las", fmt);

  auto laz = good;
  laz[104] = 3 | 0x80;  // what laszip writes into the format byte
  EXPECT_TRUE(has(read_error("compressed.las", laz), "LAZ")) << read_error("compressed.las", laz);

  auto short_record = good;
  short_record[105] = 20;
  short_record[106] = 0;
  EXPECT_TRUE(has(read_error("record.las", short_record), "record length 20"))
      << read_error("record.las", short_record);

  auto version = good;
  version[25] = 7;
  EXPECT_TRUE(has(read_error("version.las", version), "version 1.7")) << read_error("version.las", version);

  auto vlr = good;
  vlr[227 + 20] = 0xFF;  // the VLR's length runs into the points
  EXPECT_TRUE(has(read_error("vlr.las", vlr), "variable length record 1 of 1"))
      << read_error("vlr.las", vlr);

  auto scale = good;
  const double zero = 0.0;
  std::memcpy(scale.data() + 139, &zero, 8);
  EXPECT_TRUE(has(read_error("scale.las", scale), "Y scale factor")) << read_error("scale.las", scale);

  auto huge = good;
  const double big = 1e30;
  std::memcpy(huge.data() + 147, &big, 8);  // Z scale: int32 counts beyond float range
  EXPECT_TRUE(has(read_error("huge.las", huge), "Z scale factor")) << read_error("huge.las", huge);

  const auto laz_name = read_cloud((temp_dir() / "points.laz").string());
  ASSERT_FALSE(laz_name.has_value());
  EXPECT_TRUE(has(laz_name.error().message, "LAZ")) << laz_name.error().message;

  // Writing: a cloud wider than int32 millimetres, and a non-finite point.
  Cloud wide;
  wide.xyz = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(3.0e6f, 0, 0)};
  const std::string wide_path = (temp_dir() / "wide.las").string();
  auto w = write_las(wide_path, wide);
  ASSERT_FALSE(w.has_value());
  EXPECT_TRUE(has(w.error().message, wide_path) && has(w.error().message, "spans")) << w.error().message;
  Cloud nan;
  nan.xyz = {Eigen::Vector3f(0, std::numeric_limits<float>::quiet_NaN(), 0)};
  auto wn = write_las(wide_path, nan);
  ASSERT_FALSE(wn.has_value());
  EXPECT_TRUE(has(wn.error().message, "point 0")) << wn.error().message;
}

}  // namespace
}  // namespace lasercam::ws
