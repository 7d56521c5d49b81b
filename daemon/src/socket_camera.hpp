// The camera backend for the simulator's Unix socket ("unix:PATH"): connects non-blocking,
// reads the framing of lasercam/camera_socket.hpp (docs/camera-socket.md). Exposure times are
// CLOCK_MONOTONIC (sim and daemon share the machine). A bad header or EOF is an error: the
// daemon closes and reconnects with backoff.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "camera_source.hpp"
#include "lasercam/camera_socket.hpp"
#include "lasercam/unique_fd.hpp"

namespace lasercamd {

class SocketCamera final : public CameraSource {
 public:
  SocketCamera(CameraSettings settings, std::string path);
  lasercam::Result<void> open() override;
  [[nodiscard]] int fd() const override { return fd_.get(); }
  lasercam::Result<std::optional<CameraFrame>> read() override;
  void close() override;
  [[nodiscard]] std::string describe() const override { return "unix:" + path_; }

 private:
  CameraSettings settings_;
  std::string path_;
  lasercam::UniqueFd fd_;
  lasercam::camsock::FrameReader reader_;
  std::optional<lasercam::camsock::Frame> current_;  // keeps the payload the frame points at
  std::array<std::uint8_t, 65536> buf_{};
};

// The backend for a configured device: "unix:PATH" -> SocketCamera, "/dev/..." -> V4l2Camera;
// an error for anything else.
lasercam::Result<std::unique_ptr<CameraSource>> make_camera(const CameraSettings& settings);

}  // namespace lasercamd
