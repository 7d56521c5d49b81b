// The session layer (lasercam/ws/session.hpp): opening a log with its rig, decoding images,
// the colour dispatch on the calibration's method, colouring a sweep, and the summary of a log,
// on synthetic logs written in the test (tests/ws_core/synthetic_log.hpp).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "lasercam/ws/calib.hpp"
#include "lasercam/ws/session.hpp"
#include "synthetic_log.hpp"

namespace lasercam::ws {
namespace {

namespace fs = std::filesystem;
using testing::make_synthetic;
using testing::SynthConfig;
using testing::SynthLog;
using testing::write_log;

fs::path scratch() { return testing::scratch_dir(LASERCAM_BINARY_DIR, "session"); }

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = (scratch() / name).string();
  std::ofstream(path) << text;
  return path;
}

std::vector<std::uint8_t> encode(const cv::Mat& bgr, const char* ext) {
  std::vector<std::uint8_t> out;
  EXPECT_TRUE(cv::imencode(ext, bgr, out));
  return out;
}

// A pinhole camera looking along the arm's x axis from the arm's origin (the virtual
// image's axes, calib::R_virtual_arm), for 640x480 images.
Calibration forward_calibration(CalibrationMethod method) {
  Calibration c;
  c.method = method;
  c.camera.width = 640;
  c.camera.height = 480;
  c.camera.K << 400, 0, 320, 0, 400, 240, 0, 0, 1;
  c.T_camera_arm = Isometry::Identity();
  c.T_camera_arm.linear() = calib::R_virtual_arm();
  return c;
}

// A wall 3 m ahead in the arm frame, on a 20 x 30 grid.
Cloud wall() {
  Cloud c;
  for (int r = 0; r < 20; ++r) {
    for (int k = 0; k < 30; ++k) {
      c.xyz.emplace_back(3.0f, -1.0f + 0.07f * static_cast<float>(k),
                         -0.6f + 0.06f * static_cast<float>(r));
      c.row.push_back(static_cast<std::uint16_t>(r));
      c.col.push_back(static_cast<std::uint16_t>(k));
    }
  }
  c.grid_rows = 20;
  c.grid_cols = 30;
  return c;
}

// Left half red, right half blue (RGB), so that a dispatch to the wrong mapping shows.
RgbImage halves(int w, int h) {
  RgbImage img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.set(x, y, x < w / 2 ? Rgb{220, 30, 20} : Rgb{10, 40, 230});
  return img;
}

void expect_same_colours(const ColourResult& a, const ColourResult& b) {
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  EXPECT_EQ(a.stats.n_coloured, b.stats.n_coloured);
  EXPECT_EQ(a.cloud.rgb, b.cloud.rgb);
  EXPECT_EQ(a.cloud.weight, b.cloud.weight);
  EXPECT_EQ(a.cloud.capture, b.cloud.capture);
}

// ---- colour_cloud: one dispatch on CalibrationMethod ---------------------------------------

TEST(ColourCloud, PnpAndTruthColourThroughTheCameraModel) {
  const Cloud cloud = wall();
  const RgbImage img = halves(640, 480);
  ColourOptions o;
  o.capture = 3;
  for (const auto m : {CalibrationMethod::kPnp, CalibrationMethod::kTruth}) {
    const Calibration cal = forward_calibration(m);
    auto r = colour_cloud(cloud, img, cal, "calib.yaml", o, Eigen::Vector3d::Zero(), "image.png");
    ASSERT_TRUE(r) << r.error().message;
    expect_same_colours(*r, colorize(cloud, img.view(), cal.camera, cal.T_camera_arm, o));
    EXPECT_GT(r->stats.n_coloured, 500u) << calibration_method_name(m);
  }
}

TEST(ColourCloud, HomographyColoursThroughTheVirtualImage) {
  const Cloud cloud = wall();
  const RgbImage img = halves(640, 480);
  Calibration cal = forward_calibration(CalibrationMethod::kHomography);
  // Camera pixel = virtual pixel mirrored left-right: a camera-model dispatch would give each
  // point the other half's colour.
  HomographyModel h;
  h.focal_px = 400;
  h.width = 640;
  h.height = 480;
  h.cx = 320;
  h.cy = 240;
  h.H << -1, 0, 640, 0, 1, 0, 0, 0, 1;
  cal.homography = h;
  // The homography carries its own image sizes: a camera model of another size is not used.
  cal.camera.width = 1280;
  cal.camera.height = 960;
  const Eigen::Vector3d origin(0.0, 0.0, 0.0);
  auto r = colour_cloud(cloud, img, cal, "calib.yaml", ColourOptions{}, origin, "image.png");
  ASSERT_TRUE(r) << r.error().message;
  expect_same_colours(*r, colorize_homography(cloud, img.view(), h, ColourOptions{}, origin));
  const auto by_camera =
      colorize(cloud, img.view(), forward_calibration(CalibrationMethod::kPnp).camera,
               cal.T_camera_arm, ColourOptions{});
  std::size_t differ = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (r->cloud.coloured(i) && by_camera.cloud.coloured(i) &&
        !(r->cloud.rgb[i] == by_camera.cloud.rgb[i]))
      ++differ;
  }
  EXPECT_GT(differ, 400u);
}

TEST(ColourCloud, AnImageOfAnotherSizeIsAnErrorNamingTheImageAndTheCalibration) {
  const Calibration cal = forward_calibration(CalibrationMethod::kPnp);
  auto r = colour_cloud(wall(), halves(320, 240), cal, "/data/calib.yaml", ColourOptions{},
                        Eigen::Vector3d::Zero(), "frame.jpg");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "frame.jpg: image is 320x240 but /data/calib.yaml is for 640x480");
}

TEST(ColourCloud, AHomographyCalibrationWithoutItsHomographyIsAnError) {
  const Calibration cal = forward_calibration(CalibrationMethod::kHomography);
  auto r = colour_cloud(wall(), halves(640, 480), cal, "/data/calib.yaml", ColourOptions{},
                        Eigen::Vector3d::Zero(), "frame.jpg");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "/data/calib.yaml: method homography without a homography");
}

TEST(CalibrationMethodNames, RoundTrip) {
  for (const auto m :
       {CalibrationMethod::kPnp, CalibrationMethod::kHomography, CalibrationMethod::kTruth}) {
    const auto back = parse_calibration_method(calibration_method_name(m));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, m);
  }
  EXPECT_FALSE(parse_calibration_method("magic").has_value());
  EXPECT_FALSE(parse_calibration_method("").has_value());
}

// ---- images -----------------------------------------------------------------------------------

TEST(DecodeRgb, GivesRgbOrderFromOpenCvsBgr) {
  cv::Mat bgr(4, 6, CV_8UC3, cv::Scalar(10, 20, 30));  // B G R
  bgr.at<cv::Vec3b>(1, 2) = cv::Vec3b(200, 100, 50);
  auto img = decode_rgb(encode(bgr, ".png"));
  ASSERT_TRUE(img) << img.error().message;
  ASSERT_EQ(img->width, 6);
  ASSERT_EQ(img->height, 4);
  EXPECT_EQ(img->at(0, 0)[0], 30);
  EXPECT_EQ(img->at(0, 0)[1], 20);
  EXPECT_EQ(img->at(0, 0)[2], 10);
  EXPECT_EQ(img->at(2, 1)[0], 50);
  EXPECT_EQ(img->at(2, 1)[1], 100);
  EXPECT_EQ(img->at(2, 1)[2], 200);
}

TEST(DecodeRgb, ErrorsSayWhyAndNameTheFile) {
  EXPECT_FALSE(decode_rgb({}));
  EXPECT_FALSE(decode_rgb({0xFF, 0xD8, 0x00, 0x01}));
  const std::string missing = (scratch() / "no-such-image.png").string();
  auto r = read_rgb(missing);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(missing), std::string::npos) << r.error().message;
  const std::string junk = write_text("junk.png", "not an image");
  auto j = read_rgb(junk);
  ASSERT_FALSE(j);
  EXPECT_NE(j.error().message.find(junk), std::string::npos) << j.error().message;
}

// ---- open_session -----------------------------------------------------------------------------

SessionOptions with_rig(const std::string& rig_path) {
  SessionOptions o;
  o.rig_path = rig_path;
  return o;
}

SynthConfig small_config() {
  SynthConfig cfg;
  cfg.rig = testing::make_rig();
  cfg.sweeps = 2;
  return cfg;
}

// The synthetic log with its sweep ids moved up by `offset` (a daemon that had swept before
// the logger started), written to NAME.
std::string write_offset_log(SynthLog s, int offset, const std::string& name) {
  for (auto& m : s.scans)
    if (m.sweep_id >= 0) m.sweep_id += offset;
  for (auto& m : s.tilts)
    if (m.sweep_id >= 0) m.sweep_id += offset;
  for (auto& m : s.images) m.sweep_id += offset;
  for (auto& m : s.sweeps) m.sweep_id += offset;
  const std::string path = (scratch() / name).string();
  write_log(s, path);
  return path;
}

TEST(OpenSession, ErrorsNameTheLog) {
  const std::string missing = (scratch() / "no-such.lcmlog").string();
  auto s = open_session(missing);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find(missing), std::string::npos) << s.error().message;
  // A log without LASER_SCAN: assembly fails, naming it.
  SynthLog synth = make_synthetic(small_config());
  const std::string path = (scratch() / "no-scans.lcmlog").string();
  testing::WriteOptions w;
  w.scans = false;
  write_log(synth, path, w);
  auto n = open_session(path);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().message, path + ": no LASER_SCAN messages");
}

TEST(OpenSession, AnUnreadableRigFailsFirstAndIsNamed) {
  const std::string rig = write_text("bad-rig.toml", "[rig]\nT_arm_laser = \"not a matrix\"\n");
  // The log does not exist: the rig is read first, so its error is the one reported.
  auto s = open_session((scratch() / "no-such.lcmlog").string(), with_rig(rig));
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find(rig), std::string::npos) << s.error().message;
}

TEST(OpenSession, TheRigComesFromTheLogOrFromRigToml) {
  const SynthLog synth = make_synthetic(small_config());
  const std::string path = (scratch() / "intact.lcmlog").string();
  write_log(synth, path);
  auto from_log = open_session(path);
  ASSERT_TRUE(from_log) << from_log.error().message;
  EXPECT_EQ(from_log->sweeps.rig_source, "log (LASERCAM_RIG)");
  EXPECT_EQ(from_log->sweeps.sweeps.size(), 2u);
  EXPECT_EQ(from_log->log.path, path);

  Rig other = synth.cfg.rig;
  other.T_arm_laser.translation().z() += 0.05;
  const std::string rig = write_text("other-rig.toml", rig_toml(other, "test"));
  auto from_toml = open_session(path, with_rig(rig));
  ASSERT_TRUE(from_toml) << from_toml.error().message;
  EXPECT_EQ(from_toml->sweeps.rig_source, "command line");
  EXPECT_NEAR(from_toml->sweeps.rig.T_arm_laser.translation().z(),
              other.T_arm_laser.translation().z(), 1e-9);
  for (const auto& sw : from_toml->sweeps.sweeps) {
    EXPECT_NEAR(sw.rig.T_arm_laser.translation().z(), other.T_arm_laser.translation().z(), 1e-9);
  }
  // A rig in the options (a caller that read it itself) is used when no rig_path is given.
  SessionOptions given;
  given.sweeps.rig = other;
  auto from_options = open_session(path, given);
  ASSERT_TRUE(from_options);
  EXPECT_EQ(from_options->sweeps.rig_source, "command line");
}

TEST(OpenSession, BeforeAssemblyRunsOnceWithTheLogBeforeTheSweeps) {
  const std::string path = (scratch() / "order.lcmlog").string();
  write_log(make_synthetic(small_config()), path);
  std::vector<std::string> events;
  SessionOptions o;
  o.before_assembly = [&](const Log& log) {
    events.push_back("log " + std::to_string(log.scans.size() > 0));
  };
  o.sweeps.progress = [&](std::size_t, std::size_t) {
    if (events.empty() || events.back() != "sweep") events.push_back("sweep");
  };
  ASSERT_TRUE(open_session(path, o));
  EXPECT_EQ(events, (std::vector<std::string>{"log 1", "sweep"}));
}

TEST(OpenSession, FailsNamingTheLogWhenNoSweepCanBeAssembled) {
  const SynthLog synth = make_synthetic(small_config());
  const std::string path = (scratch() / "no-tilt-in-sweeps.lcmlog").string();
  // No tilt reading during either sweep (readings remain outside them): both are skipped.
  testing::WriteOptions w;
  w.drop_tilt_from = synth.sweeps.front().start_utime - 200000;
  w.drop_tilt_to = synth.sweeps.back().end_utime + 200000;
  write_log(synth, path, w);
  // (So a session always holds a sweep: `map` and `calibrate-rig` need not check.)
  auto s = open_session(path);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message.rfind(path + ": no sweep could be assembled:", 0), 0u)
      << s.error().message;
}

// ---- colour_sweep -----------------------------------------------------------------------------

TEST(ColourSweep, CapturesAreTheSweepsPlaceInTheLogNotTheirIds) {
  SynthLog synth = make_synthetic(small_config());
  // Real JPEGs of the calibration's size (the synthetic log's are noise).
  const auto jpeg = encode(cv::Mat(480, 640, CV_8UC3, cv::Scalar(40, 90, 200)), ".jpg");
  for (auto& im : synth.images) {
    im.data = jpeg;
    im.size = static_cast<std::int32_t>(jpeg.size());
  }
  const std::string path = write_offset_log(synth, 40, "offset-ids.lcmlog");
  auto s = open_session(path);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->sweeps.sweeps.size(), 2u);
  const Calibration cal = forward_calibration(CalibrationMethod::kPnp);
  for (std::size_t k = 0; k < 2; ++k) {
    const Sweep& sw = s->sweeps.sweeps[k];
    EXPECT_EQ(sw.id, 40 + static_cast<int>(k));
    auto c = colour_sweep(s->sweeps, k, cal, "calib.yaml");
    ASSERT_TRUE(c) << c.error().message;
    ASSERT_TRUE(c->coloured.has_value()) << c->skipped;
    EXPECT_TRUE(c->has_image);
    EXPECT_TRUE(c->skipped.empty());
    const ColourResult& r = *c->coloured;
    ASSERT_GT(r.stats.n_coloured, 100u);
    std::size_t seen = 0;
    for (std::size_t i = 0; i < r.cloud.size(); ++i) {
      if (!r.cloud.coloured(i)) continue;
      ++seen;
      EXPECT_EQ(r.cloud.capture[i], k);
      // JPEG of a uniform image: within a grey level or two of B G R = 40 90 200.
      EXPECT_NEAR(r.cloud.rgb[i].r, 200, 3);
      EXPECT_NEAR(r.cloud.rgb[i].g, 90, 3);
      EXPECT_NEAR(r.cloud.rgb[i].b, 40, 3);
    }
    EXPECT_EQ(seen, r.stats.n_coloured);
    // The same as colour_cloud with the sweep's own rig and capture k.
    ColourOptions o;
    o.capture = static_cast<std::uint16_t>(k);
    auto direct = colour_cloud(sw.cloud, *decode_rgb(sw.image->data), cal, "calib.yaml", o,
                               sw.rig.T_arm_laser.translation(), "x");
    ASSERT_TRUE(direct);
    expect_same_colours(r, *direct);
  }
}

TEST(ColourSweep, ACalibrationForAnotherImageSizeIsAnErrorNamingTheSweep) {
  SynthLog synth = make_synthetic(small_config());
  const auto jpeg = encode(cv::Mat(240, 320, CV_8UC3, cv::Scalar(0, 0, 0)), ".jpg");
  for (auto& im : synth.images) im.data = jpeg, im.size = static_cast<std::int32_t>(jpeg.size());
  const std::string path = write_offset_log(synth, 7, "small-images.lcmlog");
  auto s = open_session(path);
  ASSERT_TRUE(s) << s.error().message;
  auto c = colour_sweep(s->sweeps, 1, forward_calibration(CalibrationMethod::kPnp), "cal.yaml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().message, "sweep 8: image is 320x240 but cal.yaml is for 640x480");
}

TEST(ColourSweep, ASweepWithoutAnImageOrWithAnUndecodableOneIsSkippedWithTheReason) {
  const Calibration cal = forward_calibration(CalibrationMethod::kPnp);
  SynthConfig cfg = small_config();
  cfg.images = false;
  const std::string bare = (scratch() / "no-images.lcmlog").string();
  write_log(make_synthetic(cfg), bare);
  auto s = open_session(bare);
  ASSERT_TRUE(s) << s.error().message;
  auto c = colour_sweep(s->sweeps, 0, cal, "calib.yaml");
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->coloured.has_value());
  EXPECT_FALSE(c->has_image);
  EXPECT_EQ(c->skipped, "no image");

  // The synthetic images are noise after a JPEG marker: they do not decode.
  const std::string noisy = (scratch() / "noise-images.lcmlog").string();
  write_log(make_synthetic(small_config()), noisy);
  auto n = open_session(noisy);
  ASSERT_TRUE(n) << n.error().message;
  auto d = colour_sweep(n->sweeps, 1, cal, "calib.yaml");
  ASSERT_TRUE(d);
  EXPECT_FALSE(d->coloured.has_value());
  EXPECT_TRUE(d->has_image);
  EXPECT_EQ(d->skipped, decode_rgb(n->sweeps.sweeps[1].image->data).error().message);
  EXPECT_FALSE(d->skipped.empty());
}

// ---- summarise_log ----------------------------------------------------------------------------

TEST(SummariseLog, FiguresAgreeWithTheMessagesWritten) {
  SynthLog synth = make_synthetic(small_config());
  // Scans 10, 11 and 12 lost; tilt readings 30..49 lost; one sweep's image lost.
  const auto lost = [](std::int64_t lo, std::int64_t hi) {
    return [=](const auto& m) { return m.seq >= lo && m.seq <= hi; };
  };
  std::erase_if(synth.scans, lost(10, 12));
  std::erase_if(synth.tilts, lost(30, 49));
  ASSERT_EQ(synth.images.size(), 2u);
  synth.images.erase(synth.images.begin());
  const std::string path = (scratch() / "summary.lcmlog").string();
  testing::WriteOptions w;
  w.rig = false;  // and no LASERCAM_RIG
  write_log(synth, path, w);
  auto log = read_log(path);
  ASSERT_TRUE(log) << log.error().message;
  const LogSummary s = summarise_log(*log);

  // Sequence gaps: where they are and how many numbers are missing.
  const SequenceGaps& scan = s.sequence.at("LASER_SCAN");
  EXPECT_EQ(scan.gaps, 1u);
  EXPECT_EQ(scan.missing, 3u);
  EXPECT_EQ(scan.resets, 0u);
  ASSERT_EQ(scan.first.size(), 1u);
  EXPECT_EQ(scan.first[0], std::make_pair(std::int64_t{10}, std::int64_t{12}));
  const SequenceGaps& tilt = s.sequence.at("TILT_STATE");
  EXPECT_EQ(tilt.gaps, 1u);
  EXPECT_EQ(tilt.missing, 20u);
  EXPECT_EQ(s.sequence.at("CAMERA_IMAGE").gaps, 0u);  // image seq 1 alone

  // Time gaps: the scans are evenly spaced but for the hole of four periods.
  const double period_s = 1e-6 * static_cast<double>(synth.scans[1].utime - synth.scans[0].utime);
  const TimeGaps& st = s.time.at("LASER_SCAN");
  EXPECT_NEAR(st.median_s, period_s, 2e-6);
  EXPECT_EQ(st.count, 1u);
  EXPECT_NEAR(st.longest_s, 4 * period_s, 4e-6);
  EXPECT_EQ(st.longest_at, synth.scans[9].utime);  // scan 9, the last before the hole
  EXPECT_EQ(s.time.at("TILT_STATE").count, 1u);

  // Rates over the event timestamps (write_log stamps each scan 30 ms after its utime).
  const double span_s =
      1e-6 * static_cast<double>(synth.scans.back().utime - synth.scans.front().utime);
  EXPECT_NEAR(channel_rate_hz(log->channels.at("LASER_SCAN")),
              static_cast<double>(synth.scans.size() - 1) / span_s, 1e-9);
  EXPECT_EQ(channel_rate_hz(ChannelStats{}), 0.0);

  // Sweeps: scans, tilt range, image and SWEEP message per id, from the messages themselves.
  ASSERT_EQ(s.sweeps.size(), synth.sweeps.size());
  std::uint64_t outside = 0;
  for (const auto& m : synth.scans) outside += m.sweep_id < 0;
  EXPECT_EQ(s.scans_outside_sweeps, outside);
  for (const LogSweep& w : s.sweeps) {
    std::uint64_t n = 0;
    double lo = 1e9, hi = -1e9;
    std::int64_t first = 0, last = 0;
    for (const auto& m : synth.scans) {
      if (m.sweep_id != w.id) continue;
      if (n++ == 0) first = m.utime;
      last = m.utime;
      lo = std::min<double>(lo, m.tilt_mid_rad);
      hi = std::max<double>(hi, m.tilt_mid_rad);
    }
    EXPECT_EQ(w.scans, n) << w.id;
    EXPECT_EQ(w.tilt_lo, lo);
    EXPECT_EQ(w.tilt_hi, hi);
    EXPECT_EQ(w.first_scan_utime, first);
    EXPECT_EQ(w.last_scan_utime, last);
    EXPECT_EQ(w.image, w.id == 1) << w.id;  // sweep 0's image was dropped
    ASSERT_TRUE(w.closed.has_value());
    EXPECT_EQ(w.start_utime(), synth.sweeps[static_cast<std::size_t>(w.id)].start_utime);
    EXPECT_EQ(w.end_utime(), synth.sweeps[static_cast<std::size_t>(w.id)].end_utime);
  }
  EXPECT_EQ(s.missing_channels, std::vector<std::string>{"LASERCAM_RIG"});
  EXPECT_EQ(s.seconds(s.t0), 0.0);
}

TEST(SummariseLog, ASweepWithoutItsSweepMessageTakesItsScansTimes) {
  SynthLog synth = make_synthetic(small_config());
  synth.sweeps.pop_back();  // the last sweep never closed
  const std::string path = (scratch() / "unclosed.lcmlog").string();
  write_log(synth, path);
  auto log = read_log(path);
  ASSERT_TRUE(log);
  const LogSummary s = summarise_log(*log);
  ASSERT_EQ(s.sweeps.size(), 2u);
  EXPECT_TRUE(s.sweeps[0].closed.has_value());
  EXPECT_FALSE(s.sweeps[1].closed.has_value());
  EXPECT_EQ(s.sweeps[1].start_utime(), s.sweeps[1].first_scan_utime);
  EXPECT_EQ(s.sweeps[1].end_utime(), s.sweeps[1].last_scan_utime);
  EXPECT_TRUE(s.missing_channels.empty());
}

TEST(SequenceGaps, CountsJumpsMissingNumbersAndResets) {
  const SequenceGaps g = sequence_gaps({1, 2, 5, 6, 6, 2, 3, 10, 11, 13, 20, 30, 40});
  EXPECT_EQ(g.gaps, 6u);  // 2->5, 3->10, 11->13, 13->20, 20->30, 30->40
  EXPECT_EQ(g.missing, 2u + 6u + 1u + 6u + 9u + 9u);
  EXPECT_EQ(g.resets, 2u);        // 6->6, 6->2
  ASSERT_EQ(g.first.size(), 5u);  // only the first five ranges are kept
  EXPECT_EQ(g.first[0], std::make_pair(std::int64_t{3}, std::int64_t{4}));
  EXPECT_EQ(g.first[4], std::make_pair(std::int64_t{21}, std::int64_t{29}));
  EXPECT_EQ(sequence_gaps({}).gaps, 0u);
}

TEST(TimeGaps, FewerThanThreeTimesGiveNothing) {
  EXPECT_EQ(time_gaps({1, 2}).median_s, 0.0);
  const TimeGaps g = time_gaps({3000, 0, 1000, 2000, 9000});  // any order
  EXPECT_DOUBLE_EQ(g.median_s, 1e-3);
  EXPECT_EQ(g.count, 1u);
  EXPECT_DOUBLE_EQ(g.longest_s, 6e-3);
  EXPECT_EQ(g.longest_at, 3000);
}

}  // namespace
}  // namespace lasercam::ws
