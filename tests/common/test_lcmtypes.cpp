// Every message type encodes and decodes back to equal values, and a memq:// publish
// reaches a subscriber.
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/rig_message.hpp"
#include "lasercam/rig_t.hpp"
#include "lasercam/status_t.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"

namespace {

template <typename Msg>
Msg round_trip(const Msg& in) {
  const int size = in.getEncodedSize();
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(size));
  EXPECT_EQ(in.encode(buf.data(), 0, size), size);
  Msg out;
  EXPECT_EQ(out.decode(buf.data(), 0, size), size);
  // Re-encoding the decoded message gives the same bytes.
  std::vector<std::uint8_t> again(static_cast<std::size_t>(out.getEncodedSize()));
  out.encode(again.data(), 0, static_cast<int>(again.size()));
  EXPECT_EQ(buf, again);
  return out;
}

TEST(LcmTypes, LaserScanRoundTrip) {
  lasercam::laser_scan_t m;
  m.utime = 1'700'000'000'123'456;
  m.seq = 42;
  m.sweep_id = 7;
  m.start_angle_rad = -1.5707964f;
  m.angle_step_rad = 0.0087266f;
  m.beam_dt_s = 3.7e-5f;
  m.tilt_mid_rad = 0.25f;
  m.measuring_mode = 3;
  m.units_mm = 1;
  m.telegram_latency_us = 15000;
  m.nbeams = 361;
  for (int i = 0; i < m.nbeams; ++i) {
    m.range_m.push_back(0.001f * static_cast<float>(i));
    m.reflectivity.push_back(static_cast<int8_t>(i % 4));
    // The generated constants are declared, not defined: read them as values (int8_t(...)).
    m.code.push_back(i == 5 ? int8_t(lasercam::laser_scan_t::CODE_DAZZLE)
                            : int8_t(lasercam::laser_scan_t::CODE_VALID));
  }
  const auto out = round_trip(m);
  EXPECT_EQ(out.utime, m.utime);
  EXPECT_EQ(out.seq, m.seq);
  EXPECT_EQ(out.sweep_id, m.sweep_id);
  EXPECT_EQ(out.start_angle_rad, m.start_angle_rad);
  EXPECT_EQ(out.angle_step_rad, m.angle_step_rad);
  EXPECT_EQ(out.beam_dt_s, m.beam_dt_s);
  EXPECT_EQ(out.tilt_mid_rad, m.tilt_mid_rad);
  EXPECT_EQ(out.measuring_mode, m.measuring_mode);
  EXPECT_EQ(out.units_mm, m.units_mm);
  EXPECT_EQ(out.telegram_latency_us, m.telegram_latency_us);
  EXPECT_EQ(out.nbeams, m.nbeams);
  EXPECT_EQ(out.range_m, m.range_m);
  EXPECT_EQ(out.reflectivity, m.reflectivity);
  EXPECT_EQ(out.code, m.code);
}

TEST(LcmTypes, TiltStateRoundTrip) {
  lasercam::tilt_state_t m;
  m.utime = 123;
  m.seq = 9;
  m.position_rad = -0.4f;
  m.velocity_rad_s = 0.8f;
  m.state = 0x2 | 0x800;
  m.round_trip_us = 4100;
  m.sweep_id = 3;
  const auto out = round_trip(m);
  EXPECT_EQ(out.utime, m.utime);
  EXPECT_EQ(out.seq, m.seq);
  EXPECT_EQ(out.position_rad, m.position_rad);
  EXPECT_EQ(out.velocity_rad_s, m.velocity_rad_s);
  EXPECT_EQ(out.state, m.state);
  EXPECT_EQ(out.round_trip_us, m.round_trip_us);
  EXPECT_EQ(out.sweep_id, m.sweep_id);
}

TEST(LcmTypes, ImageRoundTrip) {
  lasercam::image_t m;
  m.utime = 55;
  m.seq = 2;
  m.exposure_us = 8000;
  m.width = 640;
  m.height = 480;
  m.pixelformat = 0x47504A4D;  // 'MJPG'
  m.sweep_id = 4;
  m.tilt_rad = 0.5f;
  m.data = {0xFF, 0xD8, 0xFF, 0xD9};
  m.size = static_cast<int32_t>(m.data.size());
  const auto out = round_trip(m);
  EXPECT_EQ(out.utime, m.utime);
  EXPECT_EQ(out.seq, m.seq);
  EXPECT_EQ(out.exposure_us, m.exposure_us);
  EXPECT_EQ(out.width, m.width);
  EXPECT_EQ(out.height, m.height);
  EXPECT_EQ(out.pixelformat, m.pixelformat);
  EXPECT_EQ(out.sweep_id, m.sweep_id);
  EXPECT_EQ(out.tilt_rad, m.tilt_rad);
  EXPECT_EQ(out.size, m.size);
  EXPECT_EQ(out.data, m.data);
}

TEST(LcmTypes, SweepRoundTrip) {
  lasercam::sweep_t m;
  m.sweep_id = 11;
  m.start_utime = 1000;
  m.end_utime = 5000;
  m.start_tilt_rad = -0.5f;
  m.end_tilt_rad = 0.6f;
  m.nscans = 150;
  m.first_scan_seq = 1200;
  m.image_utime = 990;
  const auto out = round_trip(m);
  EXPECT_EQ(out.sweep_id, m.sweep_id);
  EXPECT_EQ(out.start_utime, m.start_utime);
  EXPECT_EQ(out.end_utime, m.end_utime);
  EXPECT_EQ(out.start_tilt_rad, m.start_tilt_rad);
  EXPECT_EQ(out.end_tilt_rad, m.end_tilt_rad);
  EXPECT_EQ(out.nscans, m.nscans);
  EXPECT_EQ(out.first_scan_seq, m.first_scan_seq);
  EXPECT_EQ(out.image_utime, m.image_utime);
}

TEST(LcmTypes, StatusRoundTrip) {
  lasercam::status_t m{};
  m.utime = 77;
  m.uptime_s = 12;
  m.sick_state = "streaming";
  m.tilt_state = "nodding";
  m.camera_state = "absent";
  m.sick_baud = 500000;
  m.scans_published = 1000;
  m.crc_errors = 3;
  m.resyncs = 4;
  m.naks = 1;
  m.sick_reinits = 2;
  m.sick_reconnects = 5;
  m.tilt_readings = 600;
  m.tilt_errors = 6;
  m.tilt_recoveries = 6;
  m.tilt_reconnects = 7;
  m.tilt_timeouts = 8;
  m.frames_captured = 90;
  m.frames_published = 9;
  m.frame_drops = 10;
  m.camera_reconnects = 11;
  m.sweeps = 12;
  m.eeprom_writes = 1;
  m.scan_rate_hz = 37.5f;
  m.tilt_rate_hz = 50.0f;
  m.telegram_latency_us = 15500;
  m.last_error = "sick: bad CRC";
  const auto out = round_trip(m);
  EXPECT_EQ(out.sick_state, m.sick_state);
  EXPECT_EQ(out.tilt_state, m.tilt_state);
  EXPECT_EQ(out.camera_state, m.camera_state);
  EXPECT_EQ(out.sick_baud, m.sick_baud);
  EXPECT_EQ(out.scans_published, m.scans_published);
  EXPECT_EQ(out.crc_errors, m.crc_errors);
  EXPECT_EQ(out.resyncs, m.resyncs);
  EXPECT_EQ(out.naks, m.naks);
  EXPECT_EQ(out.sick_reinits, m.sick_reinits);
  EXPECT_EQ(out.sick_reconnects, m.sick_reconnects);
  EXPECT_EQ(out.tilt_readings, m.tilt_readings);
  EXPECT_EQ(out.tilt_errors, m.tilt_errors);
  EXPECT_EQ(out.tilt_recoveries, m.tilt_recoveries);
  EXPECT_EQ(out.tilt_reconnects, m.tilt_reconnects);
  EXPECT_EQ(out.tilt_timeouts, m.tilt_timeouts);
  EXPECT_EQ(out.frames_captured, m.frames_captured);
  EXPECT_EQ(out.frames_published, m.frames_published);
  EXPECT_EQ(out.frame_drops, m.frame_drops);
  EXPECT_EQ(out.camera_reconnects, m.camera_reconnects);
  EXPECT_EQ(out.sweeps, m.sweeps);
  EXPECT_EQ(out.eeprom_writes, m.eeprom_writes);
  EXPECT_EQ(out.scan_rate_hz, m.scan_rate_hz);
  EXPECT_EQ(out.tilt_rate_hz, m.tilt_rate_hz);
  EXPECT_EQ(out.telegram_latency_us, m.telegram_latency_us);
  EXPECT_EQ(out.last_error, m.last_error);
  EXPECT_EQ(out.utime, m.utime);
  EXPECT_EQ(out.uptime_s, m.uptime_s);
}

TEST(LcmTypes, RigRoundTrip) {
  lasercam::rig_t m;
  m.utime = 99;
  for (int i = 0; i < 16; ++i) m.T_arm_laser[i] = (i % 5 == 0) ? 1.0 : 0.01 * i;
  m.tilt_axis[0] = 0.0;
  m.tilt_axis[1] = 1.0;
  m.tilt_axis[2] = 0.0;
  m.fov_deg = 180;
  m.resolution_cdeg = 50;
  m.measuring_mode = 3;
  m.units_mm = 1;
  m.tilt_min_rad = -0.6f;
  m.tilt_max_rad = 0.4f;
  m.laser_model = "LMS200";
  const auto out = round_trip(m);
  EXPECT_EQ(out.utime, m.utime);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(out.T_arm_laser[i], m.T_arm_laser[i]);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(out.tilt_axis[i], m.tilt_axis[i]);
  EXPECT_EQ(out.fov_deg, m.fov_deg);
  EXPECT_EQ(out.resolution_cdeg, m.resolution_cdeg);
  EXPECT_EQ(out.measuring_mode, m.measuring_mode);
  EXPECT_EQ(out.units_mm, m.units_mm);
  EXPECT_EQ(out.tilt_min_rad, m.tilt_min_rad);
  EXPECT_EQ(out.tilt_max_rad, m.tilt_max_rad);
  EXPECT_EQ(out.laser_model, m.laser_model);
}

// The one conversion (lasercam/rig_message.hpp): a rig through its message and back is the
// same rig (floats where the message holds floats), and a message with a bad field is refused
// by name.
TEST(RigMessage, ARigThroughItsMessageIsTheSameRigAndBadFieldsAreNamed) {
  lasercam::Rig rig;
  rig.T_arm_laser = lasercam::make_transform_rpy(0.01, -0.02, 0.03, Eigen::Vector3d(0.05, -0.01, 0.12));
  rig.tilt_axis = Eigen::Vector3d(0.0, 1.0, 0.0);
  rig.fov_deg = 100;
  rig.resolution_cdeg = 25;
  rig.measuring_mode = 3;
  rig.units_mm = true;
  rig.tilt_min_rad = -0.6;
  rig.tilt_max_rad = 0.4;
  rig.laser_model = "LMS200-30106";
  rig.encoder_offset_rad = 0.004;
  rig.backlash_rad = 0.0017;
  const auto back = lasercam::rig_from_message(round_trip(lasercam::rig_message(rig)));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_LT((back->T_arm_laser.matrix() - rig.T_arm_laser.matrix()).norm(), 1e-12);
  EXPECT_EQ(back->tilt_axis, rig.tilt_axis);
  EXPECT_EQ(back->fov_deg, rig.fov_deg);
  EXPECT_EQ(back->resolution_cdeg, rig.resolution_cdeg);
  EXPECT_EQ(back->measuring_mode, rig.measuring_mode);
  EXPECT_EQ(back->units_mm, rig.units_mm);
  EXPECT_NEAR(back->tilt_min_rad, rig.tilt_min_rad, 1e-7);
  EXPECT_NEAR(back->tilt_max_rad, rig.tilt_max_rad, 1e-7);
  EXPECT_EQ(back->laser_model, rig.laser_model);
  EXPECT_NEAR(back->encoder_offset_rad, rig.encoder_offset_rad, 1e-9);
  EXPECT_NEAR(back->backlash_rad, rig.backlash_rad, 1e-9);

  lasercam::rig_t m = lasercam::rig_message(rig);
  m.T_arm_laser[0] = 2.0;  // not a rotation
  EXPECT_NE(lasercam::rig_from_message(m).error().message.find("T_arm_laser"), std::string::npos);
  m = lasercam::rig_message(rig);
  m.resolution_cdeg = 30;
  EXPECT_NE(lasercam::rig_from_message(m).error().message.find("resolution_cdeg"), std::string::npos);
  m = lasercam::rig_message(rig);
  m.backlash_rad = -0.1f;
  EXPECT_NE(lasercam::rig_from_message(m).error().message.find("backlash_rad"), std::string::npos);
}

TEST(LcmTypes, TruncatedBufferDoesNotDecode) {
  lasercam::sweep_t m{};
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  lasercam::sweep_t out;
  EXPECT_LT(out.decode(buf.data(), 0, static_cast<int>(buf.size()) - 3), 0);
  buf[0] ^= 0xFF;  // the fingerprint no longer matches
  EXPECT_LT(out.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
}

struct Receiver {
  std::vector<lasercam::tilt_state_t> got;
  void on_tilt(const lcm::ReceiveBuffer*, const std::string& channel,
               const lasercam::tilt_state_t* msg) {
    EXPECT_EQ(channel, "TILT_STATE");
    got.push_back(*msg);
  }
};

TEST(LcmTypes, MemqPublishReachesSubscriber) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  Receiver rx;
  bus.subscribe("TILT_STATE", &Receiver::on_tilt, &rx);
  lasercam::tilt_state_t m{};
  m.utime = 1234;
  m.position_rad = 0.125f;
  ASSERT_EQ(bus.publish("TILT_STATE", &m), 0);
  ASSERT_EQ(bus.publish("OTHER", &m), 0);  // not subscribed: not delivered
  for (int i = 0; i < 5 && rx.got.size() < 1; ++i) bus.handleTimeout(100);
  ASSERT_EQ(rx.got.size(), 1u);
  EXPECT_EQ(rx.got[0].utime, 1234);
  EXPECT_EQ(rx.got[0].position_rad, 0.125f);
  EXPECT_EQ(bus.handleTimeout(50), 0);  // nothing else pending
}

}  // namespace
