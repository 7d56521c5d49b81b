// The camera of the device table: a CameraSource (V4L2 or the simulator's socket) that comes
// and goes. Each frame is offered to the sweep controller; the one it takes (the first whose
// exposure starts after the arm reached a limit) is published as the next sweep's image:
// MJPEG passes through, YUYV is encoded with libjpeg-turbo. A camera that delivers nothing
// for a second (ten frames at 10 fps) is "stalled" and counted as a drop.
#pragma once

#include <memory>
#include <optional>

#include "camera_source.hpp"
#include "device.hpp"
#include "jpeg_encoder.hpp"
#include "lasercam/clock.hpp"
#include "lasercam/image_t.hpp"
#include "publisher.hpp"
#include "sweep_controller.hpp"

namespace lasercamd {

class CameraDevice final : public Device {
 public:
  // source null: no camera configured (state "none", never opens).
  CameraDevice(std::unique_ptr<CameraSource> source, int jpeg_quality, Backoff backoff,
               lasercam::DaemonClock clock, SweepController& sweeps, Publisher& publisher);

  void on_readable(std::int64_t now_us) override;
  [[nodiscard]] std::string_view role() const override { return "camera"; }
  [[nodiscard]] DeviceState state() const override;
  void fill_status(lasercam::status_t& status) override;

 protected:
  lasercam::Result<void> open_device(std::int64_t now_us) override;
  void close_device() override;
  [[nodiscard]] bool can_open() const override { return source_ != nullptr; }
  [[nodiscard]] std::string describe() const override { return source_ ? source_->describe() : "none"; }
  [[nodiscard]] int fd_to_poll(std::int64_t /*now_us*/) const override { return source_->fd(); }
  [[nodiscard]] std::int64_t due_us() const override;
  void tick(std::int64_t now_us) override;

 private:
  static constexpr std::int64_t kStallUs = 1'000'000;
  void publish(const CameraFrame& f, const FrameUse& use);

  std::unique_ptr<CameraSource> source_;
  int jpeg_quality_;
  lasercam::DaemonClock clock_;
  SweepController& sweeps_;
  Publisher& pub_;
  std::optional<JpegEncoder> encoder_;
  lasercam::image_t image_;
  bool stalled_ = false;
  std::int64_t last_frame_us_ = 0;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
  std::int64_t frames_captured_ = 0;
  std::int64_t images_published_ = 0;
  std::int64_t frame_drops_ = 0;
};

}  // namespace lasercamd
