// The daemon's configuration (the shipped files, errors naming line and key), the binary's
// --check-config exit statuses, the LCM publisher on memq://.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "daemon_config.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "publisher.hpp"

using namespace lasercamd;

TEST(DaemonConfig, ShippedFilesParse) {
  for (const char* f : {"/daemon/lasercamd.example.toml", "/sim/lasercamd-sim.toml"}) {
    auto c = load_config(std::string(LASERCAM_SOURCE_DIR) + f);
    ASSERT_TRUE(c) << f << ": " << c.error().to_string();
  }
  auto c = load_config(std::string(LASERCAM_SOURCE_DIR) + "/sim/lasercamd-sim.toml");
  EXPECT_EQ(c->sick.baud, 500000);
  EXPECT_EQ(c->sick.fov_deg, 180);
  EXPECT_EQ(c->sick.resolution_cdeg, 50);
  EXPECT_EQ(c->sick.measuring_mode, 0x03);
  EXPECT_TRUE(c->sick.units_mm);
  EXPECT_EQ(c->camera.device, "unix:/run/lasercam-sim/camera.sock");
  EXPECT_EQ(c->sick_device, "/run/lasercam-sim/sick");
  EXPECT_EQ(c->powercube_device, "/run/lasercam-sim/powercube");
  EXPECT_TRUE(c->sweep.camera_enabled);
}

TEST(DaemonConfig, ErrorsNameLineAndKey) {
  auto c = parse_config("[sick]\nbaud = 115200\n[powercube]\n", "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().line, 2);
  EXPECT_EQ(c.error().key, "sick.baud");
  c = parse_config("[sick]\n[powercube]\nmodul_id = 3\n", "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().key, "powercube.modul_id");
  c = parse_config("[sick]\n[powercube]\n[camera]\ndevice = \"video0\"\n", "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().key, "camera.device");
  c = parse_config("[powercube]\n", "x.toml");
  ASSERT_FALSE(c);  // [sick] is required
  // The image guard must leave time for a frame before the image timeout.
  c = parse_config("[sick]\n[powercube]\n[sweep]\nimage_timeout_s = 1.0\nimage_guard_s = 1.0\n",
                   "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().key, "sweep.image_guard_s");
  c = parse_config("[sick]\n[powercube]\n[sweep]\nimage_guard_s = -0.01\n", "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().line, 4);
  c = parse_config("[sick]\n[powercube]\n[sweep]\nimage_guard_s = 0.1\n", "x.toml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->sweep.image_guard_us, 100'000);
}

// Found by fuzz_daemon_config: a timeout of inf or nan was cast to an integer before its
// range error was returned (undefined behaviour); now only the error comes back.
TEST(DaemonConfig, NonFiniteTimesAreErrorsNotCasts) {
  for (const char* text : {"[sick]\n[powercube]\n[sweep]\nimage_timeout_s = inf\n",
                           "[sick]\nreply_timeout_s = nan\n[powercube]\n",
                           "[sick]\n[powercube]\n[sweep]\ndwell_s = -inf\n"}) {
    auto c = parse_config(text, "x.toml");
    ASSERT_FALSE(c) << text;
    EXPECT_NE(c.error().key.find("_s"), std::string::npos) << c.error().key;
  }
}

TEST(DaemonBinary, CheckConfigExitStatus) {
  const std::string bin = std::string(LASERCAM_BINARY_DIR) + "/daemon/lasercamd";
  if (!std::ifstream(bin)) GTEST_SKIP() << "lasercamd not built";
  const std::string good = bin + " --check-config " + LASERCAM_SOURCE_DIR + "/sim/lasercamd-sim.toml >/dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(good.c_str())), 0);
  const std::string bad_path = std::string(LASERCAM_BINARY_DIR) + "/tests/daemon/bad.toml";
  std::ofstream(bad_path) << "[sick]\nbaud = 7\n[powercube]\n";
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " --check-config " + bad_path + " 2>/dev/null").c_str())), 78);
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " --config /nonexistent.toml 2>/dev/null").c_str())), 78);
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " --bogus 2>/dev/null").c_str())), 2);
}

TEST(Publisher, MemqRoundTrip) {
  auto pub = Publisher::create("memq://");
  ASSERT_TRUE(pub);
  struct Handler {
    std::vector<lasercam::laser_scan_t> got;
    void on(const lcm::ReceiveBuffer*, const std::string&, const lasercam::laser_scan_t* m) {
      got.push_back(*m);
    }
  } h;
  pub->lcm().subscribe("LASER_SCAN", &Handler::on, &h);
  lasercam::laser_scan_t m{};
  m.utime = 123;
  m.seq = 7;
  m.nbeams = 3;
  m.range_m = {1.f, 2.f, 3.f};
  m.reflectivity = {0, 1, 3};
  m.code = {0, 0, int8_t(lasercam::laser_scan_t::CODE_DAZZLE)};
  ASSERT_TRUE(pub->publish(channel::kLaserScan, m));
  pub->lcm().handleTimeout(100);
  ASSERT_EQ(h.got.size(), 1u);
  EXPECT_EQ(h.got[0].seq, 7);
  EXPECT_EQ(h.got[0].range_m[2], 3.f);
  EXPECT_EQ(h.got[0].code[2], int8_t(lasercam::laser_scan_t::CODE_DAZZLE));
}
