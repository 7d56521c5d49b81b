// `lasercam inspect` and `lasercam sweeps` as a user runs them: outputs and exit codes on
// intact, damaged and incomplete synthetic logs (exit codes of app/commands.hpp).
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "lasercam/ws/cloud_io.hpp"
#include "synthetic_log.hpp"

namespace {

namespace fs = std::filesystem;
namespace syn = lasercam::testing;
namespace ws = lasercam::ws;

const std::string kTool = LASERCAM_TOOL;

struct RunResult {
  int code = -1;
  std::string out;
};

RunResult run(const std::string& args) {
  const std::string dir = syn::scratch_dir(LASERCAM_BINARY_DIR, "ws_core_cli");
  const std::string out = dir + "/stdout.txt";
  const std::string cmd = kTool + " " + args + " > " + out + " 2>&1";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  r.out = ss.str();
  return r;
}

struct Logs {
  std::string dir, intact, cut, norig, notilt, garbage, rig_toml;
};

const Logs& logs() {
  static const Logs L = [] {
    Logs l;
    l.dir = syn::scratch_dir(LASERCAM_BINARY_DIR, "ws_core_cli");
    syn::SynthConfig cfg;
    cfg.rig = syn::make_rig();
    cfg.sweeps = 2;
    const auto s = syn::make_synthetic(cfg);
    l.intact = l.dir + "/intact.lcmlog";
    const auto index = syn::write_log(s, l.intact);
    l.cut = l.dir + "/cut.lcmlog";
    fs::copy_file(l.intact, l.cut, fs::copy_options::overwrite_existing);
    fs::resize_file(l.cut, index.offset[index.offset.size() / 2] + 40);
    syn::WriteOptions w;
    w.rig = false;
    l.norig = l.dir + "/norig.lcmlog";
    syn::write_log(s, l.norig, w);
    syn::WriteOptions nt;
    nt.tilt = false;
    l.notilt = l.dir + "/notilt.lcmlog";
    syn::write_log(s, l.notilt, nt);
    l.garbage = l.dir + "/garbage.lcmlog";
    std::ofstream(l.garbage) << std::string(4096, 'g');
    l.rig_toml = l.dir + "/rig.toml";
    std::ofstream(l.rig_toml) << "[rig]\nT_arm_laser = { translation = [0.05, 0.0, 0.1], rpy_deg = "
                                 "[0.5729578, -1.1459156, 1.7188734] }\ntilt_axis = [0, 1, 0]\n"
                                 "[camera]\nfx = 500\n";
    return l;
  }();
  return L;
}

TEST(Cli, InspectIntactLog) {
  const auto r = run("inspect " + logs().intact);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("LASER_SCAN"), std::string::npos);
  EXPECT_NE(r.out.find("sweeps (2;"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sick streaming"), std::string::npos);
  const auto j = run("inspect --json " + logs().intact);
  EXPECT_EQ(j.code, 0);
  EXPECT_NE(j.out.find("\"damaged\": false"), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("\"missing_channels\": []"), std::string::npos) << j.out;
}

TEST(Cli, InspectDamagedAndMissing) {
  const auto r = run("inspect " + logs().cut);
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("cut short"), std::string::npos) << r.out;
  const auto n = run("inspect " + logs().norig);
  EXPECT_EQ(n.code, 0) << n.out;
  EXPECT_NE(n.out.find("LASERCAM_RIG       MISSING"), std::string::npos) << n.out;
  const auto g = run("inspect " + logs().garbage);
  EXPECT_EQ(g.code, 3) << g.out;
  EXPECT_NE(g.out.find("garbage.lcmlog"), std::string::npos) << g.out;
  EXPECT_EQ(run("inspect").code, 2);
  EXPECT_EQ(run("inspect --help").code, 0);
}

TEST(Cli, SweepsWritesCloudsImagesAndSummary) {
  const std::string out = logs().dir + "/out_pcd";
  fs::remove_all(out);
  const auto r = run("sweeps " + logs().intact + " --out " + out);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(out + "/sweep_0000.pcd"));
  EXPECT_TRUE(fs::exists(out + "/sweep_0001.jpg"));
  EXPECT_TRUE(fs::exists(out + "/sweeps.json"));
  auto c = ws::read_pcd(out + "/sweep_0001.pcd");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_TRUE(c->has_grid() && c->has_time() && c->has_intensity());
  EXPECT_EQ(c->grid_cols, 361);
  const std::string ply = logs().dir + "/out_ply";
  EXPECT_EQ(run("sweeps " + logs().intact + " --out " + ply + " --format ply --quiet").code, 0);
  EXPECT_TRUE(fs::exists(ply + "/sweep_0000.ply"));
  EXPECT_EQ(run("sweeps " + logs().intact + " --out " + ply + " --format xyz").code, 2);
  const std::string las = logs().dir + "/out_las";
  EXPECT_EQ(run("sweeps " + logs().intact + " --out " + las + " --format las --quiet").code, 0);
  auto l = ws::read_cloud(las + "/sweep_0001.las");
  ASSERT_TRUE(l.has_value()) << l.error().message;
  EXPECT_EQ(l->size(), c->size());
  EXPECT_TRUE(l->has_grid() && l->has_time() && l->has_intensity() && !l->has_colour());
  EXPECT_EQ(l->grid_cols, 361);
}

TEST(Cli, SweepsOnBadInput) {
  const std::string out = logs().dir + "/out_bad";
  const auto cut = run("sweeps " + logs().cut + " --out " + out);
  EXPECT_EQ(cut.code, 4) << cut.out;
  EXPECT_NE(cut.out.find("cut short"), std::string::npos) << cut.out;
  const auto norig = run("sweeps " + logs().norig + " --out " + out);
  EXPECT_EQ(norig.code, 3) << norig.out;
  EXPECT_NE(norig.out.find("LASERCAM_RIG"), std::string::npos) << norig.out;
  const auto with_rig = run("sweeps " + logs().norig + " --out " + out + " --rig " + logs().rig_toml);
  EXPECT_EQ(with_rig.code, 0) << with_rig.out;
  EXPECT_NE(with_rig.out.find("rig from command line"), std::string::npos) << with_rig.out;
  const auto bad_rig = run("sweeps " + logs().intact + " --out " + out + " --rig " + logs().dir + "/nope.toml");
  EXPECT_EQ(bad_rig.code, 3) << bad_rig.out;
  EXPECT_NE(bad_rig.out.find("nope.toml"), std::string::npos) << bad_rig.out;
  const auto notilt = run("sweeps " + logs().notilt + " --out " + out);
  EXPECT_EQ(notilt.code, 3) << notilt.out;
  EXPECT_NE(notilt.out.find("TILT_STATE"), std::string::npos) << notilt.out;
  const auto garbage = run("sweeps " + logs().garbage + " --out " + out);
  EXPECT_EQ(garbage.code, 3) << garbage.out;
  EXPECT_EQ(run("sweeps " + logs().intact).code, 2);  // --out missing
}

}  // namespace
