// calib.yaml round trips, and every malformed or missing field is named with the file; a rig
// TOML's camera table.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lasercam/ws/calibration.hpp"
#include "../scratch_dir.hpp"

namespace lasercam::ws {
namespace {

std::string temp_path(const std::string& name) {
  static const auto dir = ::lasercam::test::scratch_dir("calibration-io");
  return (dir / name).string();
}

Calibration sample() {
  Calibration c;
  c.camera.K << 800.5, 0, 320.25, 0, 801.0, 240.75, 0, 0, 1;
  c.camera.distortion = {-0.25, 0.08, 0.001, -0.0005, 0.01};
  c.camera.width = 640;
  c.camera.height = 480;
  c.T_camera_arm = make_transform_rpy(0.1, -0.2, 0.3, Eigen::Vector3d(0.01, -0.1, 0.02));
  c.method = CalibrationMethod::kPnp;
  c.rms_px = 0.31;
  c.heldout_rms_px = 0.42;
  c.n_correspondences = 24;
  return c;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(CalibrationIo, RoundTripsPnp) {
  const std::string path = temp_path("pnp.yaml");
  const Calibration c = sample();
  ASSERT_TRUE(write_calibration(c, path));
  auto r = read_calibration(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->camera.K.isApprox(c.camera.K, 1e-12));
  ASSERT_EQ(r->camera.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(r->camera.distortion[0], -0.25);
  EXPECT_EQ(r->camera.width, 640);
  EXPECT_EQ(r->camera.height, 480);
  EXPECT_TRUE(r->T_camera_arm.matrix().isApprox(c.T_camera_arm.matrix(), 1e-12));
  EXPECT_EQ(r->method, CalibrationMethod::kPnp);
  EXPECT_DOUBLE_EQ(r->rms_px, 0.31);
  EXPECT_DOUBLE_EQ(r->heldout_rms_px, 0.42);
  EXPECT_EQ(r->n_correspondences, 24);
  EXPECT_FALSE(r->homography);
  EXPECT_FALSE(r->T_arm_laser);
}

TEST(CalibrationIo, RoundTripsHomographyAndLaser) {
  const std::string path = temp_path("homography.yaml");
  Calibration c = sample();
  c.method = CalibrationMethod::kHomography;
  HomographyModel h;
  h.H << 1.1, 0.01, 5, -0.02, 0.98, -3, 1e-5, 2e-5, 1;
  h.focal_px = 114.6;
  h.width = 241;
  h.height = 181;
  h.cx = 120;
  h.cy = 90;
  c.homography = h;
  c.T_arm_laser = make_transform_rpy(0, 0, 0, Eigen::Vector3d(0, 0, 0.1));
  ASSERT_TRUE(write_calibration(c, path));
  auto r = read_calibration(path);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(r->homography);
  EXPECT_TRUE(r->homography->H.isApprox(h.H, 1e-12));
  EXPECT_DOUBLE_EQ(r->homography->focal_px, 114.6);
  EXPECT_EQ(r->homography->width, 241);
  EXPECT_EQ(r->homography->height, 181);
  EXPECT_DOUBLE_EQ(r->homography->cx, 120);
  EXPECT_DOUBLE_EQ(r->homography->cy, 90);
  ASSERT_TRUE(r->T_arm_laser);
  EXPECT_NEAR(r->T_arm_laser->translation().z(), 0.1, 1e-12);
}

// The simulator's rig.yaml: no method, no figures; reads as method "truth".
TEST(CalibrationIo, ReadsTruthRig) {
  const std::string path = temp_path("rig.yaml");
  write_text(path,
             "%YAML:1.0\n---\n"
             "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
             "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
             "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
             "   data: [ -0.2, 0.05, 0., 0., 0. ]\n"
             "image_width: 640\nimage_height: 480\n"
             "T_camera_arm: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
             "   data: [ 0., -1., 0., 0., 0., 0., -1., 0.1, 1., 0., 0., 0., 0., 0., 0., 1. ]\n"
             "T_arm_laser: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
             "   data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0.05, 0., 0., 0., 1. ]\n"
             "tilt_axis: [ 0., 1., 0. ]\n");
  auto r = read_calibration(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->method, CalibrationMethod::kTruth);
  EXPECT_NEAR(r->T_camera_arm.translation().y(), 0.1, 1e-12);
  ASSERT_TRUE(r->T_arm_laser);
  EXPECT_NEAR(r->T_arm_laser->translation().z(), 0.05, 1e-12);
}

struct BadCase {
  const char* name;
  std::string text;
  const char* expected;  // a substring of the message
};

const char* kHead = "%YAML:1.0\n---\n";
const char* kK =
    "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
    "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n";
const char* kD =
    "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
    "   data: [ 0., 0., 0., 0., 0. ]\n";
const char* kSize = "image_width: 640\nimage_height: 480\n";
const char* kT =
    "T_camera_arm: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
    "   data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n";

TEST(CalibrationIo, NamesFileAndField) {
  const std::vector<BadCase> cases = {
      {"no_K", std::string(kHead) + kD + kSize + kT, "missing field 'camera_matrix'"},
      {"no_D", std::string(kHead) + kK + kSize + kT, "missing field 'distortion_coefficients'"},
      {"no_w", std::string(kHead) + kK + kD + "image_height: 480\n" + kT,
       "missing field 'image_width'"},
      {"no_T", std::string(kHead) + kK + kD + kSize, "missing field 'T_camera_arm'"},
      {"K_shape",
       std::string(kHead) +
           "camera_matrix: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n"
           "   data: [ 1., 0., 0., 1. ]\n" +
           kD + kSize + kT,
       "field 'camera_matrix' expected 3x3, found 2x2"},
      {"w_string", std::string(kHead) + kK + kD + "image_width: wide\nimage_height: 480\n" + kT,
       "field 'image_width' expected an integer"},
      {"T_not_rigid",
       std::string(kHead) + kK + kD + kSize +
           "T_camera_arm: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
           "   data: [ 2., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n",
       "field 'T_camera_arm' is not a rigid transform"},
      {"bad_method", std::string(kHead) + kK + kD + kSize + kT + "method: magic\n",
       "field 'method' must be pnp, homography or truth"},
      {"homography_missing", std::string(kHead) + kK + kD + kSize + kT + "method: homography\n",
       "missing field 'homography'"},
  };
  for (const BadCase& c : cases) {
    const std::string path = temp_path(std::string(c.name) + ".yaml");
    write_text(path, c.text);
    auto r = read_calibration(path);
    ASSERT_FALSE(r) << c.name;
    EXPECT_NE(r.error().message.find(path), std::string::npos) << c.name << ": " << r.error().message;
    EXPECT_NE(r.error().message.find(c.expected), std::string::npos)
        << c.name << ": " << r.error().message;
  }
}

TEST(CalibrationIo, MissingAndGarbageFiles) {
  auto r = read_calibration(temp_path("does_not_exist.yaml"));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("does_not_exist.yaml"), std::string::npos);
  const std::string garbage = temp_path("garbage.yaml");
  write_text(garbage, "%YAML:1.0\n---\ncamera_matrix: [ unclosed\n  : : :\n");
  auto g = read_calibration(garbage);
  ASSERT_FALSE(g);
  EXPECT_NE(g.error().message.find("garbage.yaml"), std::string::npos) << g.error().message;
}

// Fuzzer reproducer (docs/fuzzing.md): OpenCV's `FileNode >> Mat` allocated 16 GiB for this
// file. Matrices are now read entry by entry after their declared size is checked.
TEST(CalibrationIo, CraftedMatrixSizesAreRefusedBeforeAllocating) {
  const std::string regress = std::string(LASERCAM_SOURCE_DIR) +
                              "/tests/fuzz_files/corpus/calibration/regress-opencv-filestorage-16gib-malloc.yaml";
  auto r = read_calibration(regress);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("regress-opencv-filestorage-16gib-malloc.yaml:"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("field 'distortion_coefficients'"), std::string::npos) << r.error().message;

  const std::vector<BadCase> cases = {
      {"huge_D",
       std::string(kHead) + kK +
           "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 2000000000\n   dt: d\n"
           "   data: [ 0., 0., 0., 0., 0. ]\n" +
           kSize + kT,
       ":8: field 'distortion_coefficients' declares 1x2000000000 (rows and cols must be 1 to 16)"},
      {"huge_K",
       std::string(kHead) +
           "camera_matrix: !!opencv-matrix\n   rows: 65536\n   cols: 65536\n   dt: d\n"
           "   data: [ 1., 0., 0., 1. ]\n" +
           kD + kSize + kT,
       ":3: field 'camera_matrix' expected 3x3, found 65536x65536"},
      {"short_data",
       std::string(kHead) + kK +
           "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
           "   data: [ 0., 0., 0. ]\n" +
           kSize + kT,
       ":8: field 'distortion_coefficients' data has 3 entries, 1x5 needs 5"},
      {"multichannel",
       std::string(kHead) + kK +
           "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: q\n"
           "   data: [ 0., 0., 0., 0., 0. ]\n" +
           kSize + kT,
       ":8: field 'distortion_coefficients' dt 'q' is not one channel of u, c, w, s, i, f or d"},
      {"text_entry",
       std::string(kHead) + kK +
           "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
           "   data: [ 0., 0., zero, 0., 0. ]\n" +
           kSize + kT,
       ":8: field 'distortion_coefficients' data entry 2 is not a number"},
  };
  for (const BadCase& c : cases) {
    const std::string path = temp_path(std::string(c.name) + ".yaml");
    write_text(path, c.text);
    auto e = read_calibration(path);
    ASSERT_FALSE(e) << c.name;
    EXPECT_NE(e.error().message.find(path + c.expected), std::string::npos)
        << c.name << ": " << e.error().message;
  }
  // A file far larger than any calibration is refused before OpenCV parses it.
  const std::string big = temp_path("big.yaml");
  write_text(big, std::string(kHead) + kK + kD + kSize + kT + "# " + std::string(2u << 20, 'x') + "\n");
  auto b = read_calibration(big);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("too large for a calibration file"), std::string::npos) << b.error().message;
}

// Fuzzer reproducer (docs/fuzzing.md): OpenCV 4.6's YAML parser looped for ever on this file
// (its first key is commented out, so the document starts indented, and a later line starts
// at column 0). The layout is checked before OpenCV sees the file.
TEST(CalibrationIo, LayoutsThatHangOpenCvAreRefused) {
  const std::string regress = std::string(LASERCAM_SOURCE_DIR) +
                              "/tests/fuzz_files/corpus/calibration/regress-opencv-yaml-dedent-hang.yaml";
  auto r = read_calibration(regress);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("regress-opencv-yaml-dedent-hang.yaml:4: the first key is indented by 3 spaces"),
            std::string::npos)
      << r.error().message;
  const std::vector<BadCase> cases = {
      {"dots", std::string(kHead) + kK + kD + kSize + kT + "...\n-\n", ":20: '...' ends the YAML document"},
      {"second_doc", std::string(kHead) + kK + kD + kSize + kT + "---\na: 1\n", ":20: '---' ends the YAML document"},
      {"after_dashes", std::string("%YAML:1.0\n--- a: 1\n") + kK, ":2: text after '---'"},
  };
  for (const BadCase& c : cases) {
    const std::string path = temp_path(std::string(c.name) + ".yaml");
    write_text(path, c.text);
    auto e = read_calibration(path);
    ASSERT_FALSE(e) << c.name;
    EXPECT_NE(e.error().message.find(path + c.expected), std::string::npos)
        << c.name << ": " << e.error().message;
  }
  // A NUL byte made OpenCV see other lines than the layout check did, and hang (found by the
  // long run of 2026-12-17).
  const std::string nul = std::string(LASERCAM_SOURCE_DIR) +
                          "/tests/fuzz_files/corpus/calibration/regress-opencv-nul-byte-hang.yaml";
  auto n = read_calibration(nul);
  ASSERT_FALSE(n);
  EXPECT_NE(n.error().message.find("regress-opencv-nul-byte-hang.yaml:1: control character 0x01 in column 9"),
            std::string::npos)
      << n.error().message;
  const std::string lone_cr = temp_path("lone_cr.yaml");
  write_text(lone_cr, std::string(kHead) + kK + kD + "image_width: 640\rimage_height: 480\n" + kT);
  auto cr = read_calibration(lone_cr);
  ASSERT_FALSE(cr);
  EXPECT_NE(cr.error().message.find(lone_cr + ":13: control character 0x0d in column 17"), std::string::npos)
      << cr.error().message;
  // Comments, blank lines and indented comments anywhere are fine; so are CRLF line ends.
  const std::string path = temp_path("comments.yaml");
  write_text(path, std::string("%YAML:1.0\n# made by hand\n\n---  # start\n   # indented comment\n") + kK +
                       kD + "\n# sizes\n" + kSize + kT);
  auto ok = read_calibration(path);
  EXPECT_TRUE(ok) << ok.error().message;
  std::string crlf = std::string(kHead) + kK + kD + kSize + kT;
  for (std::size_t at = crlf.find('\n'); at != std::string::npos; at = crlf.find('\n', at + 2))
    crlf.replace(at, 1, "\r\n");
  const std::string crlf_path = temp_path("crlf.yaml");
  write_text(crlf_path, crlf);
  auto c = read_calibration(crlf_path);
  EXPECT_TRUE(c) << c.error().message;
}

// Fuzzer reproducers (docs/fuzzing.md): OpenCV threw out of read_calibration, a cv::Exception
// from FileStorage::operator[] on a top level that is a sequence, and std::length_error from
// its parser on a line starting with ':' (an empty key).
TEST(CalibrationIo, OpenCvExceptionsBecomeErrors) {
  const std::string dir = std::string(LASERCAM_SOURCE_DIR) + "/tests/fuzz_files/corpus/calibration/";
  // The reproducer also holds a NUL byte, now refused first; the sequence case is made below.
  auto seq = read_calibration(dir + "regress-opencv-filenode-index-throws.yaml");
  ASSERT_FALSE(seq);
  EXPECT_NE(seq.error().message.find("regress-opencv-filenode-index-throws.yaml:3: control character 0x00"),
            std::string::npos)
      << seq.error().message;
  auto key = read_calibration(dir + "regress-opencv-empty-key-length-error.yaml");
  ASSERT_FALSE(key);
  EXPECT_NE(key.error().message.find("regress-opencv-empty-key-length-error.yaml:6: a key is empty"),
            std::string::npos)
      << key.error().message;
  const std::string path = temp_path("top_level_seq.yaml");
  write_text(path, "%YAML:1.0\n---\n- 1\n- 2\n");
  auto r = read_calibration(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(path + ": the top level is not a map"), std::string::npos)
      << r.error().message;
}

// A rig TOML in the scratch folder; its path.
std::string rig_file(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  write_text(path, text);
  return path;
}

TEST(ReadRigCamera, TheCameraTableOfARigTomlOrNone) {
  const std::string with = rig_file(
      "rig-with-camera.toml",
      "[rig]\nfov_deg = 180\n[camera]\nfx = 500\nfy = 510\ncx = 320\ncy = 240\nwidth = 640\n"
      "height = 480\ndistortion = [0.1, -0.2, 0, 0, 0]\n");
  auto cam = read_rig_camera(with);
  ASSERT_TRUE(cam) << cam.error().message;
  ASSERT_TRUE(cam->has_value());
  const CameraModel& m = **cam;
  EXPECT_EQ(m.K(0, 0), 500.0);
  EXPECT_EQ(m.K(1, 1), 510.0);
  EXPECT_EQ(m.K(0, 2), 320.0);
  EXPECT_EQ(m.K(1, 2), 240.0);
  EXPECT_EQ(m.K(2, 2), 1.0);
  EXPECT_EQ(m.width, 640);
  EXPECT_EQ(m.height, 480);
  EXPECT_EQ(m.distortion, (std::vector<double>{0.1, -0.2, 0, 0, 0}));

  // No [camera] table, or a daemon's [camera] device table without intrinsics: none.
  auto none = read_rig_camera(rig_file("rig-only.toml", "[rig]\nfov_deg = 180\n"));
  ASSERT_TRUE(none) << none.error().message;
  EXPECT_FALSE(none->has_value());
  auto device = read_rig_camera(rig_file("rig-device.toml", "[rig]\n[camera]\ndevice = \"video0\"\n"));
  ASSERT_TRUE(device) << device.error().message;
  EXPECT_FALSE(device->has_value());

  // Intrinsics begun but not finished: an error naming the file and the key.
  const std::string half = rig_file("rig-half-camera.toml", "[camera]\nfx = 500\n");
  auto bad = read_rig_camera(half);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find(half), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("cx"), std::string::npos) << bad.error().message;
}

}  // namespace
}  // namespace lasercam::ws
