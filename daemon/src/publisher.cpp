#include "publisher.hpp"

namespace lasercamd {

lasercam::Result<Publisher> Publisher::create(const std::string& url) {
  Publisher p;
  p.lcm_ = std::make_unique<lcm::LCM>(url);
  if (!p.lcm_->good()) {
    return lasercam::fail("LCM: cannot open '", url.empty() ? "(default)" : url,
                          "' (for udpm, is there a multicast route?)");
  }
  p.buffer_.resize(64 * 1024);
  return p;
}

}  // namespace lasercamd
