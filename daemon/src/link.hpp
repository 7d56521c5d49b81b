// What a device driver needs from its serial port, so that the drivers are pure state machines
// testable with in-process fakes: write bytes, change the line rate. Errors are the port
// owner's business (it closes, reopens with backoff and restarts the driver).
#pragma once

#include <cstdint>
#include <span>

namespace lasercamd {

class Link {
 public:
  virtual ~Link() = default;
  virtual void write(std::span<const std::uint8_t> bytes) = 0;
  virtual void set_baud(int baud) = 0;
};

}  // namespace lasercamd
