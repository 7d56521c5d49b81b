// Cloud files: our writers read back by our readers and by PCL's own readers (colours
// included), PCL-written files and the real shared data read by ours, and errors that name
// the file and the field.
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "lasercam/ws/cloud_io.hpp"

namespace lasercam::ws {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = fs::path(LASERCAM_BINARY_DIR) / "test-tmp" / "ws_core_cloud_io";
  fs::create_directories(d);
  return d;
}

// A cloud with every attribute, values that exercise the packing.
Cloud full_cloud(std::size_t n = 500) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.xyz.emplace_back(u(rng), u(rng), u(rng));
    c.intensity.push_back(static_cast<float>(i % 4));
    c.rgb.push_back(Rgb{static_cast<std::uint8_t>(i * 7), static_cast<std::uint8_t>(255 - i % 256),
                        static_cast<std::uint8_t>((i * 31) % 256)});
    c.weight.push_back(i % 5 == 0 ? Cloud::kNoColour : static_cast<float>(i % 100) / 100.0f);
    c.row.push_back(static_cast<std::uint16_t>(i / 50));
    c.col.push_back(static_cast<std::uint16_t>(i % 50 + 300));
    c.time_s.push_back(1e-6 * static_cast<double>(i) * 13.3 + 0.123456789);
    c.capture.push_back(static_cast<std::uint16_t>(i % 3));
  }
  c.grid_rows = static_cast<int>(n / 50) + 2;
  c.grid_cols = 361;
  return c;
}

void expect_same(const Cloud& a, const Cloud& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.intensity.size(), b.intensity.size());
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  ASSERT_EQ(a.weight.size(), b.weight.size());
  ASSERT_EQ(a.row.size(), b.row.size());
  ASSERT_EQ(a.col.size(), b.col.size());
  ASSERT_EQ(a.time_s.size(), b.time_s.size());
  ASSERT_EQ(a.capture.size(), b.capture.size());
  EXPECT_EQ(a.grid_rows, b.grid_rows);
  EXPECT_EQ(a.grid_cols, b.grid_cols);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.xyz[i], b.xyz[i]) << i;
    if (!a.intensity.empty()) { ASSERT_EQ(a.intensity[i], b.intensity[i]) << i; }
    if (!a.rgb.empty()) { ASSERT_EQ(a.rgb[i], b.rgb[i]) << i; }
    if (!a.weight.empty()) { ASSERT_EQ(a.weight[i], b.weight[i]) << i; }
    if (!a.row.empty()) { ASSERT_EQ(a.row[i], b.row[i]) << i; }
    if (!a.col.empty()) { ASSERT_EQ(a.col[i], b.col[i]) << i; }
    if (!a.time_s.empty()) { ASSERT_EQ(a.time_s[i], b.time_s[i]) << i; }
    if (!a.capture.empty()) { ASSERT_EQ(a.capture[i], b.capture[i]) << i; }
  }
}

// Index of a field of a PCLPointCloud2, or -1.
int field_index(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (std::size_t i = 0; i < blob.fields.size(); ++i) {
    if (blob.fields[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

template <typename T>
T blob_value(const pcl::PCLPointCloud2& blob, const std::string& name, std::size_t i) {
  const int f = field_index(blob, name);
  T v{};
  std::memcpy(&v, blob.data.data() + i * blob.point_step + blob.fields[static_cast<std::size_t>(f)].offset,
              sizeof(T));
  return v;
}

TEST(CloudIo, RoundTripKeepsEveryAttribute) {
  const Cloud c = full_cloud();
  for (const char* name : {"full.pcd", "full.ply"}) {
    const std::string path = (temp_dir() / name).string();
    ASSERT_TRUE(write_cloud(path, c).has_value()) << name;
    auto back = read_cloud(path);
    ASSERT_TRUE(back.has_value()) << back.error().message;
    expect_same(c, *back);
  }
}

TEST(CloudIo, PclReadsOurPcdWithColoursAndEveryField) {
  const Cloud c = full_cloud();
  const std::string path = (temp_dir() / "for_pcl.pcd").string();
  ASSERT_TRUE(write_pcd(path, c).has_value());

  pcl::PointCloud<pcl::PointXYZRGB> rgb;
  ASSERT_EQ(pcl::io::loadPCDFile(path, rgb), 0);
  ASSERT_EQ(rgb.size(), c.size());
  pcl::PointCloud<pcl::PointXYZI> xyzi;
  ASSERT_EQ(pcl::io::loadPCDFile(path, xyzi), 0);
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::io::loadPCDFile(path, blob), 0);
  for (const char* f : {"x", "y", "z", "intensity", "rgb", "weight", "row", "col", "time", "capture"})
    ASSERT_GE(field_index(blob, f), 0) << f;
  EXPECT_EQ(blob.fields[static_cast<std::size_t>(field_index(blob, "time"))].datatype,
            pcl::PCLPointField::FLOAT64);
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_EQ(rgb[i].x, c.xyz[i].x());
    ASSERT_EQ(rgb[i].z, c.xyz[i].z());
    ASSERT_EQ(rgb[i].r, c.rgb[i].r) << i;
    ASSERT_EQ(rgb[i].g, c.rgb[i].g) << i;
    ASSERT_EQ(rgb[i].b, c.rgb[i].b) << i;
    ASSERT_EQ(xyzi[i].intensity, c.intensity[i]);
    ASSERT_EQ(blob_value<float>(blob, "weight", i), c.weight[i]);
    ASSERT_EQ(blob_value<std::uint16_t>(blob, "row", i), c.row[i]);
    ASSERT_EQ(blob_value<std::uint16_t>(blob, "col", i), c.col[i]);
    ASSERT_EQ(blob_value<double>(blob, "time", i), c.time_s[i]);
    ASSERT_EQ(blob_value<std::uint16_t>(blob, "capture", i), c.capture[i]);
  }
}

TEST(CloudIo, PclReadsOurPlyWithColoursAndEveryField) {
  const Cloud c = full_cloud();
  const std::string path = (temp_dir() / "for_pcl.ply").string();
  ASSERT_TRUE(write_ply(path, c).has_value());

  pcl::PLYReader reader;
  pcl::PointCloud<pcl::PointXYZRGB> rgb;
  ASSERT_EQ(reader.read(path, rgb), 0);
  ASSERT_EQ(rgb.size(), c.size());
  pcl::PointCloud<pcl::PointXYZI> xyzi;
  ASSERT_EQ(reader.read(path, xyzi), 0);
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(reader.read(path, blob), 0);
  for (const char* f : {"x", "y", "z", "rgb", "intensity", "weight", "row", "col", "time", "capture"})
    ASSERT_GE(field_index(blob, f), 0) << f;
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_EQ(rgb[i].x, c.xyz[i].x());
    ASSERT_EQ(rgb[i].y, c.xyz[i].y());
    ASSERT_EQ(rgb[i].r, c.rgb[i].r) << i;
    ASSERT_EQ(rgb[i].g, c.rgb[i].g) << i;
    ASSERT_EQ(rgb[i].b, c.rgb[i].b) << i;
    ASSERT_EQ(xyzi[i].intensity, c.intensity[i]);
    ASSERT_EQ(blob_value<float>(blob, "weight", i), c.weight[i]);
    ASSERT_EQ(blob_value<std::uint16_t>(blob, "row", i), c.row[i]);
    ASSERT_EQ(blob_value<double>(blob, "time", i), c.time_s[i]);
  }
}

TEST(CloudIo, ReadsPclWrittenPcdInEveryEncoding) {
  pcl::PointCloud<pcl::PointXYZRGB> src;
  for (int i = 0; i < 300; ++i) {
    pcl::PointXYZRGB p;
    p.x = 0.01f * static_cast<float>(i);
    p.y = -1.5f;
    p.z = 2.0f + 0.001f * static_cast<float>(i);
    p.r = static_cast<std::uint8_t>(i);
    p.g = static_cast<std::uint8_t>(i * 3);
    p.b = 200;
    src.push_back(p);
  }
  const fs::path d = temp_dir();
  ASSERT_EQ(pcl::io::savePCDFileASCII((d / "pcl_ascii.pcd").string(), src), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinary((d / "pcl_binary.pcd").string(), src), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed((d / "pcl_compressed.pcd").string(), src), 0);
  for (const char* name : {"pcl_ascii.pcd", "pcl_binary.pcd", "pcl_compressed.pcd"}) {
    auto c = read_pcd((d / name).string());
    ASSERT_TRUE(c.has_value()) << name << ": " << c.error().message;
    ASSERT_EQ(c->size(), src.size()) << name;
    ASSERT_TRUE(c->has_colour()) << name;
    for (std::size_t i = 0; i < src.size(); ++i) {
      ASSERT_NEAR(c->xyz[i].x(), src[i].x, 1e-6) << name;
      ASSERT_NEAR(c->xyz[i].z(), src[i].z, 1e-6) << name;
      ASSERT_EQ(c->rgb[i], (Rgb{src[i].r, src[i].g, src[i].b})) << name << " " << i;
    }
  }
}

TEST(CloudIo, ReadsPclWrittenAsciiPly) {
  pcl::PointCloud<pcl::PointXYZI> src;
  for (int i = 0; i < 100; ++i) {
    pcl::PointXYZI p;
    p.x = static_cast<float>(i);
    p.y = 0.5f;
    p.z = -0.25f * static_cast<float>(i);
    p.intensity = static_cast<float>(i % 4);
    src.push_back(p);
  }
  const std::string path = (temp_dir() / "pcl_ascii.ply").string();
  ASSERT_EQ(pcl::io::savePLYFileASCII(path, src), 0);
  auto c = read_ply(path);
  ASSERT_TRUE(c.has_value()) << c.error().message;
  ASSERT_EQ(c->size(), src.size());
  ASSERT_TRUE(c->has_intensity());
  for (std::size_t i = 0; i < src.size(); ++i) {
    ASSERT_FLOAT_EQ(c->xyz[i].z(), src[i].z);
    ASSERT_FLOAT_EQ(c->intensity[i], src[i].intensity);
  }
}

TEST(CloudIo, OrganisedPcdKeepsItsGridAndDropsNaN) {
  pcl::PointCloud<pcl::PointXYZ> src(20, 10);  // width 20, height 10
  for (std::uint32_t r = 0; r < 10; ++r) {
    for (std::uint32_t c = 0; c < 20; ++c) {
      auto& p = src.at(c, r);
      p.x = static_cast<float>(c);
      p.y = static_cast<float>(r);
      p.z = (r + c) % 7 == 0 ? std::numeric_limits<float>::quiet_NaN() : 1.0f;
    }
  }
  src.is_dense = false;
  const std::string path = (temp_dir() / "organised.pcd").string();
  ASSERT_EQ(pcl::io::savePCDFileBinary(path, src), 0);
  auto c = read_pcd(path);
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->grid_rows, 10);
  EXPECT_EQ(c->grid_cols, 20);
  ASSERT_TRUE(c->has_grid());
  std::size_t expected = 0;
  for (const auto& p : src) expected += std::isfinite(p.z) ? 1 : 0;
  ASSERT_EQ(c->size(), expected);
  for (std::size_t i = 0; i < c->size(); ++i) {
    EXPECT_EQ(c->xyz[i].x(), static_cast<float>(c->col[i]));
    EXPECT_EQ(c->xyz[i].y(), static_cast<float>(c->row[i]));
  }
}

TEST(CloudIo, ReadsTheRealRoomScanCompressed) {
  const fs::path path = fs::path(LASERCAM_SHARED_DATA_DIR) / "pcl-room-scans" / "room_scan1.pcd";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data missing: " << path;
  auto c = read_pcd(path.string());
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->size(), 112586u);
  pcl::PointCloud<pcl::PointXYZ> ref;
  ASSERT_EQ(pcl::io::loadPCDFile(path.string(), ref), 0);
  std::size_t j = 0;
  for (const auto& p : ref) {
    if (!std::isfinite(p.x)) continue;
    ASSERT_EQ(c->xyz[j].x(), p.x);
    ASSERT_EQ(c->xyz[j].z(), p.z);
    ++j;
  }
  EXPECT_EQ(j, c->size());
}

TEST(CloudIo, ReadsTheRealSmallGicpPlyWithIntensity) {
  const fs::path path = fs::path(LASERCAM_SHARED_DATA_DIR) / "small-gicp-pair" / "source.ply";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data missing: " << path;
  auto c = read_ply(path.string());
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->size(), 69792u);
  ASSERT_TRUE(c->has_intensity());
  pcl::PointCloud<pcl::PointXYZ> ref;
  ASSERT_EQ(pcl::PLYReader().read(path.string(), ref), 0);
  ASSERT_EQ(ref.size(), c->size());
  for (std::size_t i = 0; i < ref.size(); i += 97) {
    ASSERT_EQ(c->xyz[i].x(), ref[i].x);
    ASSERT_EQ(c->xyz[i].y(), ref[i].y);
  }
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

TEST(CloudIo, ErrorsNameTheFileAndField) {
  const fs::path d = temp_dir();
  {
    auto r = read_cloud((d / "missing.pcd").string());
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("missing.pcd"), std::string::npos) << r.error().message;
  }
  {
    auto r = read_cloud((d / "cloud.xyz").string());
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find(".xyz"), std::string::npos) << r.error().message;
  }
  {  // a binary PCD cut short
    const std::string path = (d / "cut.pcd").string();
    ASSERT_TRUE(write_pcd(path, full_cloud()).has_value());
    fs::resize_file(path, fs::file_size(path) - 100);
    auto r = read_pcd(path);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("cut.pcd"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("cut short"), std::string::npos) << r.error().message;
  }
  {  // a PCD without z
    const std::string path = (d / "noz.pcd").string();
    write_text(path,
               "VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\n"
               "POINTS 1\nDATA ascii\n1 2\n");
    auto r = read_pcd(path);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("'z'"), std::string::npos) << r.error().message;
  }
  {  // a PCD whose header is inconsistent: the line is named
    const std::string path = (d / "badtype.pcd").string();
    write_text(path, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nDATA ascii\n");
    auto r = read_pcd(path);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("badtype.pcd:4"), std::string::npos) << r.error().message;
  }
  {  // a PLY without z
    const std::string path = (d / "noz.ply").string();
    write_text(path,
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "end_header\n1 2\n");
    auto r = read_ply(path);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("noz.ply"), std::string::npos);
    EXPECT_NE(r.error().message.find("'z'"), std::string::npos) << r.error().message;
  }
  {  // a binary PLY cut short: the vertex and property are named
    const std::string path = (d / "cut.ply").string();
    ASSERT_TRUE(write_ply(path, full_cloud()).has_value());
    fs::resize_file(path, fs::file_size(path) - 7);
    auto r = read_ply(path);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("cut.ply"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("vertex 499"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("property"), std::string::npos) << r.error().message;
  }
  {  // a PLY with an unknown property type
    const std::string path = (d / "badtype.ply").string();
    write_text(path,
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n1\n");
    auto r = read_ply(path);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("badtype.ply:4"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("'x'"), std::string::npos) << r.error().message;
  }
}

// parse_ply: the PLY parser over bytes in memory (read_ply reads the file, then this), so
// that it can be driven without files; messages name what the caller says the bytes are.
TEST(CloudIo, ParsePlyReadsBytesAsReadPlyReadsTheFile) {
  const std::string path = (temp_dir() / "bytes.ply").string();
  ASSERT_TRUE(write_ply(path, full_cloud()).has_value());
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto from_bytes = parse_ply(bytes, "in memory");
  ASSERT_TRUE(from_bytes.has_value()) << from_bytes.error().message;
  expect_same(full_cloud(), *from_bytes);
  auto from_file = read_ply(path);
  ASSERT_TRUE(from_file.has_value());
  expect_same(*from_file, *from_bytes);

  auto cut = parse_ply(bytes.substr(0, bytes.size() - 7), "capture 3");
  ASSERT_FALSE(cut.has_value());
  EXPECT_EQ(cut.error().message.rfind("capture 3: data ends in vertex 499", 0), 0u) << cut.error().message;
  auto noz = parse_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "mem");
  ASSERT_FALSE(noz.has_value());
  EXPECT_EQ(noz.error().message, "mem: vertex element has no property 'y'");
  auto not_ply = parse_ply("solid cube\n", "mem");
  ASSERT_FALSE(not_ply.has_value());
  EXPECT_EQ(not_ply.error().message, "mem: not a PLY file (first line is not 'ply')");
}

TEST(CloudIo, AsciiPlyWithFacesAndFloatColours) {
  const std::string path = (temp_dir() / "faces.ply").string();
  write_text(path,
             "ply\nformat ascii 1.0\ncomment test\nelement vertex 3\nproperty double x\n"
             "property double y\nproperty double z\nproperty float red\nproperty float green\n"
             "property float blue\nelement face 1\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0 1 0 0.5\n1 0 0 0 1 0\n0 1 0 0 0 1\n3 0 1 2\n");
  auto c = read_ply(path);
  ASSERT_TRUE(c.has_value()) << c.error().message;
  ASSERT_EQ(c->size(), 3u);
  ASSERT_TRUE(c->has_colour());
  EXPECT_EQ(c->rgb[0], (Rgb{255, 0, 128}));
  EXPECT_EQ(c->rgb[2], (Rgb{0, 0, 255}));
  EXPECT_EQ(c->xyz[2], Eigen::Vector3f(0, 1, 0));
}

// ---- Fuzzer reproducers (tests/fuzz_files/corpus/*/regress-*, docs/fuzzing.md): each once
// crashed, hung or broke an invariant under the fuzz preset; here the release build holds the
// fix.

std::string corpus(const std::string& name) {
  return std::string(LASERCAM_SOURCE_DIR) + "/tests/fuzz_files/corpus/" + name;
}

// Writes `c` to `name` in the temp folder and reads it back.
Cloud round_trip(const Cloud& c, const std::string& name) {
  const std::string path = (temp_dir() / name).string();
  auto w = write_cloud(path, c);
  EXPECT_TRUE(w.has_value()) << w.error().message;
  auto back = read_cloud(path);
  EXPECT_TRUE(back.has_value()) << back.error().message;
  return back.value_or(Cloud{});
}

void expect_error(const Result<Cloud>& r, std::initializer_list<std::string> parts) {
  ASSERT_FALSE(r.has_value()) << "read " << r->size() << " points";
  for (const std::string& p : parts)
    EXPECT_NE(r.error().message.find(p), std::string::npos) << "'" << p << "' not in: " << r.error().message;
}

TEST(CloudIoRegress, EmptyCloudWritesAValidEmptyFileInBothFormats) {
  // Writing an empty cloud offset the null data() of an empty buffer (UBSan).
  for (const char* name : {"empty.pcd", "empty.ply"}) {
    const Cloud back = round_trip(Cloud{}, name);
    EXPECT_TRUE(back.empty()) << name;
  }
  for (const char* name : {"pcd_binary/regress-empty-cloud-write.pcd", "ply/regress-empty-cloud-write.ply"}) {
    auto c = read_cloud(corpus(name));
    ASSERT_TRUE(c.has_value()) << name << ": " << c.error().message;
    EXPECT_TRUE(c->empty()) << name;
    const std::string out = std::string("empty_again.") + (std::string(name).ends_with(".pcd") ? "pcd" : "ply");
    EXPECT_TRUE(round_trip(*c, out).empty()) << name;
  }
}

TEST(CloudIoRegress, BinaryDataStartingWithHeaderWordsReadsBack) {
  // PCL's header parser read on after DATA and took binary data starting with "COLUMNS" for a
  // header line, so our own output was unreadable. Our reader stops at DATA.
  auto c = read_pcd(corpus("pcd_binary/regress-data-starting-with-COLUMNS.pcd"));
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->size(), 8u);  // 9 points, one with a NaN coordinate
  expect_same(*c, round_trip(*c, "columns.pcd"));
  // The same made on purpose: the first point's bytes spell "COLUMNS x\n".
  Cloud d;
  float words[3];
  std::memcpy(words, "COLUMNS x\n\0\0", 12);
  d.xyz.emplace_back(words[0], words[1], words[2]);
  d.xyz.emplace_back(1.0f, 2.0f, 3.0f);
  expect_same(d, round_trip(d, "columns_made.pcd"));
}

TEST(CloudIoRegress, CraftedBinaryCompressedIsRefusedWithoutPcl) {
  // PCL's PCDReader::read faulted on this file (SEGV); the LZF data is decoded here, every
  // run and back reference checked.
  auto c = read_pcd(corpus("pcd_binary_compressed/regress-pcl-read-segv.pcd"));
  expect_error(c, {"regress-pcl-read-segv.pcd", "binary_compressed data is corrupt"});
}

TEST(CloudIoRegress, LzfSizesAreCheckedBeforeDecoding) {
  const std::string head =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000\nHEIGHT 1\n"
      "POINTS 1000000\nDATA binary_compressed\n";
  const std::string path = (temp_dir() / "lzf_sizes.pcd").string();
  auto with_sizes = [&](std::uint32_t packed, std::uint32_t unpacked, const std::string& payload) {
    std::string text = head;
    text.append(reinterpret_cast<const char*>(&packed), 4);
    text.append(reinterpret_cast<const char*>(&unpacked), 4);
    text += payload;
    write_text(path, text);
    return read_pcd(path);
  };
  // 12 MB announced from 4 bytes of LZF: refused before anything is allocated.
  expect_error(with_sizes(4, 12000000, "abcd"), {"lzf_sizes.pcd", "cannot come from 4 bytes"});
  expect_error(with_sizes(400, 12000000, "abcd"), {"compressed data cut short"});
  expect_error(with_sizes(4, 12, "abcd"), {"uncompressed size 12 is not 1000000 points x 12 bytes"});
}

TEST(CloudIoRegress, AsciiPcdWithAShortLineNamesTheLine) {
  // PCL's ascii reader threw std::out_of_range (st.at) on a line with too few values.
  auto c = read_pcd(corpus("pcd_ascii/regress-pcl-readheader-out-of-range.pcd"));
  expect_error(c, {"regress-pcl-readheader-out-of-range.pcd:12:", "8 values, expected 3"});
  const std::string path = (temp_dir() / "short_line.pcd").string();
  write_text(path,
             "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
             "POINTS 2\nDATA ascii\n1 2 3\n4 5\n");
  expect_error(read_pcd(path), {"short_line.pcd:11:", "2 values, expected 3"});
}

TEST(CloudIoRegress, DoubleBeyondFloatRangeIsAnError) {
  // A double coordinate beyond float range became an infinite float point.
  auto c = read_ply(corpus("ply/regress-double-beyond-float-range.ply"));
  expect_error(c, {"regress-double-beyond-float-range.ply: vertex ", "beyond float range"});
  const fs::path d = temp_dir();
  write_text((d / "big.ply").string(),
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
             "property double z\nproperty double intensity\nend_header\n1 2 3 4\n1 2 3 1e39\n");
  expect_error(read_ply((d / "big.ply").string()),
               {"big.ply:10:", "property 'intensity' value 1e+39 is beyond float range"});
  // The PCD twin (fuzz_pcd_binary): an F8 field.
  const std::string pcd = (d / "big.pcd").string();
  std::string text =
      "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
      "POINTS 2\nDATA binary\n";
  for (double v : {1.0, 2.0, 3.0, 1.0, -1e300, 3.0}) text.append(reinterpret_cast<const char*>(&v), 8);
  write_text(pcd, text);
  expect_error(read_pcd(pcd), {"big.pcd: point 1: field 'y' value -1e+300 is beyond float range"});
  write_text(pcd,
             "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
             "POINTS 1\nDATA ascii\n1 2 4e38\n");
  expect_error(read_pcd(pcd), {"big.pcd:10:", "field 'z' value 4e+38 is beyond float range"});
  // Infinite and NaN coordinates still only drop the point.
  write_text(pcd,
             "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
             "POINTS 3\nDATA ascii\n1 2 3\nnan 0 0\n0 inf 0\n");
  auto ok = read_pcd(pcd);
  ASSERT_TRUE(ok.has_value()) << ok.error().message;
  EXPECT_EQ(ok->size(), 1u);
}

TEST(CloudIoRegress, ElementCountTheDataCannotHoldIsRefused) {
  // A property-less element of 10^11 entries: read_ply looped once per entry (a 20 s timeout).
  auto c = read_ply(corpus("ply/regress-zero-property-element-hang.ply"));
  expect_error(c, {"regress-zero-property-element-hang.ply", "100000000000 'face' elements"});
  // Binary: the smallest size of each element against the bytes after end_header.
  const std::string path = (temp_dir() / "many_faces.ply").string();
  std::string text =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n";
  text.append(12, '\0');
  text.append(100, '\0');
  write_text(path, text);
  expect_error(read_ply(path), {"many_faces.ply", "data ends in face 100 of 4000000000"});
  // A binary element with no properties holds no bytes: any count is read at once.
  text = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
         "property float z\nelement nothing 100000000000\nend_header\n";
  text.append(12, '\0');
  write_text(path, text);
  auto r = read_ply(path);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->size(), 1u);
}

TEST(CloudIoRegress, GridAndColourValuesOutsideTheirRangeAreErrors) {
  // A NaN row went through std::clamp (NaN stays NaN) into a uint16_t: undefined behaviour.
  const fs::path d = temp_dir();
  const std::string ply = (d / "nan_row.ply").string();
  write_text(ply,
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
             "property float z\nproperty float row\nproperty float col\nend_header\n"
             "1 2 3 0 0\n1 2 3 nan 4\n");
  expect_error(read_ply(ply), {"nan_row.ply:11:", "property 'row' value nan is not within 0 to 65535"});
  write_text(ply,
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nproperty float red\nend_header\n1 2 3 nan\n");
  expect_error(read_ply(ply), {"nan_row.ply:9:", "property 'red' value nan is not a finite colour"});
  write_text(ply,
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
             "1 2 3\n1e30 1 2 3\n");
  expect_error(read_ply(ply), {"nan_row.ply:11:", "list 'vertex_indices' of face 0 announces 1e+30 entries"});
  const std::string pcd = (d / "big_row.pcd").string();
  write_text(pcd,
             "VERSION 0.7\nFIELDS x y z row col\nSIZE 4 4 4 4 4\nTYPE F F F F I\nCOUNT 1 1 1 1 1\n"
             "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 70000 -1\n");
  expect_error(read_pcd(pcd), {"big_row.pcd:10:", "field 'row' value 70000 is not within 0 to 65535"});
  write_text(pcd,
             "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 1\nTYPE F F F U\nCOUNT 1 1 1 1\n"
             "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 256\n");
  expect_error(read_pcd(pcd), {"big_row.pcd:10:", "field 'intensity' value '256' is not an integer that fits U1"});
}

}  // namespace
}  // namespace lasercam::ws
