#include "lasercam/config.hpp"

#include <gtest/gtest.h>

namespace lasercam::config {
namespace {

struct Sample {
  std::string device;
  int baud = 9600;
  double latency_ms = 0.0;
  bool enabled = true;
  std::vector<double> limits;
  Isometry T_arm_laser = Isometry::Identity();
};

ConfigResult<Sample> parse(std::string_view text) {
  return load_string<Sample>(text, "test.toml", [](Table& root) {
    Sample s;
    Table sick = root.table("sick");
    s.device = sick.string("device");
    s.baud = static_cast<int>(sick.integer("baud", s.baud));
    sick.check(s.baud == 9600 || s.baud == 38400 || s.baud == 500000, "baud",
               "must be 9600, 38400 or 500000");
    s.latency_ms = sick.number("latency_ms", s.latency_ms);
    s.enabled = sick.boolean("enabled", s.enabled);
    s.limits = sick.numbers("limits", 2, false);
    s.T_arm_laser = sick.transform("T_arm_laser", s.T_arm_laser);
    return s;
  });
}

TEST(Config, ReadsValuesAndDefaults) {
  auto s = parse(R"(
[sick]
device = "/dev/ttyUSB0"
baud = 500000
latency_ms = 2
limits = [-0.5, 0.7]
T_arm_laser = { translation = [0.0, 0.0, 0.1], rpy_deg = [0, 0, 90] }
)");
  ASSERT_TRUE(s) << s.error().to_string();
  EXPECT_EQ(s->device, "/dev/ttyUSB0");
  EXPECT_EQ(s->baud, 500000);
  EXPECT_DOUBLE_EQ(s->latency_ms, 2.0);  // an integer where a number is asked for
  EXPECT_TRUE(s->enabled);
  ASSERT_EQ(s->limits.size(), 2u);
  EXPECT_DOUBLE_EQ(s->limits[1], 0.7);
  EXPECT_NEAR(s->T_arm_laser.translation().z(), 0.1, 1e-12);
  EXPECT_NEAR((s->T_arm_laser.linear() * Eigen::Vector3d::UnitX()).y(), 1.0, 1e-12);
}

TEST(Config, SyntaxErrorNamesFileAndLine) {
  auto s = parse("[sick]\ndevice = \"/dev/ttyS0\"\nbaud = = 3\n");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().file, "test.toml");
  EXPECT_EQ(s.error().line, 3);
  EXPECT_NE(s.error().to_string().find("test.toml:3:"), std::string::npos)
      << s.error().to_string();
  EXPECT_NE(s.error().message.find("syntax error"), std::string::npos);
}

TEST(Config, WrongTypeNamesLineAndKey) {
  auto s = parse("[sick]\ndevice = \"/dev/ttyS0\"\n\nbaud = \"fast\"\n");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().line, 4);
  EXPECT_EQ(s.error().key, "sick.baud");
  EXPECT_NE(s.error().message.find("expected an integer, found a string"), std::string::npos)
      << s.error().to_string();
}

TEST(Config, MissingRequiredKeyNamesKeyAndTableLine) {
  auto s = parse("# comment\n[sick]\nbaud = 9600\n");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().key, "sick.device");
  EXPECT_EQ(s.error().line, 2);
  EXPECT_NE(s.error().message.find("missing required key"), std::string::npos);

  auto no_table = parse("title = 1\n");
  ASSERT_FALSE(no_table);
  EXPECT_EQ(no_table.error().key, "sick");
}

TEST(Config, RangeCheckAndUnknownKeyAndBadArrays) {
  auto range = parse("[sick]\ndevice = \"x\"\nbaud = 1234\n");
  ASSERT_FALSE(range);
  EXPECT_EQ(range.error().key, "sick.baud");
  EXPECT_EQ(range.error().line, 3);
  EXPECT_NE(range.error().message.find("must be"), std::string::npos);

  auto unknown = parse("[sick]\ndevice = \"x\"\nbuad = 9600\n");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().key, "sick.buad");
  EXPECT_EQ(unknown.error().message, "unknown key");

  auto size = parse("[sick]\ndevice = \"x\"\nlimits = [1, 2, 3]\n");
  ASSERT_FALSE(size);
  EXPECT_EQ(size.error().key, "sick.limits");
  EXPECT_NE(size.error().message.find("expected 2 numbers, found 3"), std::string::npos);

  auto rigid = parse("[sick]\ndevice = \"x\"\nT_arm_laser = [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n");
  ASSERT_FALSE(rigid);
  EXPECT_EQ(rigid.error().key, "sick.T_arm_laser");
  EXPECT_NE(rigid.error().message.find("not a rigid transform"), std::string::npos);
}

TEST(Config, MissingFileIsAnError) {
  auto doc = Document::parse_file("/nonexistent/lasercamd.toml");
  ASSERT_FALSE(doc);
  EXPECT_EQ(doc.error().file, "/nonexistent/lasercamd.toml");
  EXPECT_NE(doc.error().to_string().find("cannot open"), std::string::npos);
}

TEST(Config, ArraysOfTables) {
  auto doc = Document::parse_string("[[plane]]\nname = \"a\"\n[[plane]]\nname = 3\n", "s.toml");
  ASSERT_TRUE(doc);
  Table root = doc->root();
  auto planes = root.tables("plane");
  ASSERT_EQ(planes.size(), 2u);
  EXPECT_EQ(planes[0].string("name"), "a");
  EXPECT_TRUE(root.ok());
  planes[1].string("name");
  ASSERT_TRUE(doc->error());
  EXPECT_EQ(doc->error()->key, "plane[1].name");
  EXPECT_EQ(doc->error()->line, 4);
}

}  // namespace
}  // namespace lasercam::config
