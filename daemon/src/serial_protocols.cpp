#include "serial_protocols.hpp"

namespace lasercamd {

void SickProtocol::fill_status(lasercam::status_t& s, bool port_open, std::int64_t reconnects) const {
  s.sick_state = SickDriver::state_name(driver_.state());
  s.sick_baud = port_open ? driver_.baud() : 0;
  const auto& fc = driver_.framer_counters();
  s.crc_errors = static_cast<std::int64_t>(fc.crc_errors);
  s.resyncs = static_cast<std::int64_t>(fc.resyncs);
  s.naks = static_cast<std::int64_t>(driver_.counters().naks);
  s.sick_reinits = static_cast<std::int64_t>(driver_.counters().reinits);
  s.sick_reconnects = reconnects;
  s.eeprom_writes = static_cast<std::int64_t>(driver_.counters().eeprom_writes);
  s.telegram_latency_us = driver_.last_latency_us();
}

void PowerCubeProtocol::fill_status(lasercam::status_t& s, bool /*port_open*/, std::int64_t reconnects) const {
  s.tilt_state = driver_.state_name();
  s.tilt_readings = static_cast<std::int64_t>(driver_.counters().readings);
  s.tilt_errors = static_cast<std::int64_t>(driver_.counters().errors);
  s.tilt_recoveries = static_cast<std::int64_t>(driver_.counters().recoveries);
  s.tilt_reconnects = reconnects;
  s.tilt_timeouts = static_cast<std::int64_t>(driver_.counters().timeouts);
}

}  // namespace lasercamd
