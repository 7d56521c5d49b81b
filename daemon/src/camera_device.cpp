#include "camera_device.hpp"

namespace lasercamd {

CameraDevice::CameraDevice(std::unique_ptr<CameraSource> source, int jpeg_quality, Backoff backoff,
                           lasercam::DaemonClock clock, SweepController& sweeps, Publisher& publisher)
    : Device("camera", backoff), source_(std::move(source)), jpeg_quality_(jpeg_quality), clock_(clock),
      sweeps_(sweeps), pub_(publisher) {
  image_.data.reserve(512 * 1024);
}

lasercam::Result<void> CameraDevice::open_device(std::int64_t now_us) {
  if (auto r = source_->open(); !r) return r;
  last_frame_us_ = now_us;
  have_seq_ = false;
  stalled_ = false;
  return {};
}

void CameraDevice::close_device() { source_->close(); }

DeviceState CameraDevice::state() const {
  if (!source_) return {0, "none"};
  if (!is_open()) return {1, "absent"};
  return stalled_ ? DeviceState{2, "stalled"} : DeviceState{3, "streaming"};
}

std::int64_t CameraDevice::due_us() const { return stalled_ ? kNever : last_frame_us_ + kStallUs + 1; }

void CameraDevice::tick(std::int64_t now_us) {
  if (!stalled_ && now_us - last_frame_us_ > kStallUs) {
    stalled_ = true;
    ++frame_drops_;
    report_error("camera: no frame for 1 s");
  }
}

void CameraDevice::on_readable(std::int64_t now_us) {
  auto r = source_->read();
  if (!r) {
    lost(r.error().message, now_us);
    return;
  }
  if (!*r) return;
  const CameraFrame& f = **r;
  ++frames_captured_;
  last_frame_us_ = now_us;
  stalled_ = false;
  if (have_seq_ && f.sequence > last_seq_ + 1) frame_drops_ += f.sequence - last_seq_ - 1;
  have_seq_ = true;
  last_seq_ = f.sequence;
  if (const auto use = sweeps_.offer_frame(f.exposure_start_mono_us, f.exposure_us)) publish(f, *use);
}

void CameraDevice::publish(const CameraFrame& f, const FrameUse& use) {
  std::span<const std::uint8_t> jpeg = f.data;
  if (f.fourcc == fourcc('Y', 'U', 'Y', 'V')) {
    if (!encoder_ || encoder_->width() != f.width || encoder_->height() != f.height) {
      auto e = JpegEncoder::create(f.width, f.height, jpeg_quality_);
      if (!e) {
        report_error(e.error().message);
        return;
      }
      encoder_ = std::move(*e);
    }
    auto enc = encoder_->encode_yuyv(f.data);
    if (!enc) {
      report_error(enc.error().message);
      return;
    }
    jpeg = *enc;
  } else if (f.fourcc != fourcc('M', 'J', 'P', 'G')) {
    report_error("camera: unsupported pixel format");
    return;
  }
  image_.utime = clock_.from_monotonic_us(f.exposure_start_mono_us + f.exposure_us / 2);
  image_.seq = images_published_++;
  image_.exposure_us = f.exposure_us;
  image_.width = f.width;
  image_.height = f.height;
  image_.pixelformat = static_cast<std::int32_t>(fourcc('M', 'J', 'P', 'G'));
  image_.sweep_id = use.sweep_id;
  image_.tilt_rad = use.tilt_rad;
  image_.data.assign(jpeg.begin(), jpeg.end());
  image_.size = static_cast<std::int32_t>(image_.data.size());
  pub_.publish(channel::kCameraImage, image_);
  sweeps_.frame_used(image_.utime);
}

void CameraDevice::fill_status(lasercam::status_t& s) {
  s.camera_state = std::string(state().name);
  s.frames_captured = frames_captured_;
  s.frames_published = images_published_;
  s.frame_drops = frame_drops_;
  s.camera_reconnects = reconnects();
}

}  // namespace lasercamd
