// The one place that touches LCM: encodes messages into a buffer kept across calls (no
// allocation per scan once it has grown to the largest message) and publishes them.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lasercam/channels.hpp"
#include "lasercam/result.hpp"

namespace lasercamd {

namespace channel = lasercam::channel;

class Publisher {
 public:
  // url "" = LCM's default (udpm://239.255.76.67:7667?ttl=0 unless LCM_DEFAULT_URL is set).
  static lasercam::Result<Publisher> create(const std::string& url);

  template <typename Msg>
  bool publish(const char* channel, const Msg& msg) {
    const int size = msg.getEncodedSize();
    if (size < 0) return false;
    if (buffer_.size() < static_cast<std::size_t>(size)) buffer_.resize(static_cast<std::size_t>(size));
    if (msg.encode(buffer_.data(), 0, size) != size) return false;
    ++published_;
    return lcm_->publish(channel, buffer_.data(), static_cast<unsigned int>(size)) == 0;
  }
  [[nodiscard]] std::int64_t published() const { return published_; }
  // The LCM instance (tests on memq:// subscribe to it).
  lcm::LCM& lcm() { return *lcm_; }

 private:
  std::unique_ptr<lcm::LCM> lcm_;
  std::vector<std::uint8_t> buffer_;
  std::int64_t published_ = 0;
};

}  // namespace lasercamd
