// lasercamd's configuration: a plain struct with defaults, read from TOML in one function
// (lasercam::config: errors name file, line and key; unknown keys are errors). Every key and
// its default is in daemon/lasercamd.example.toml.
#pragma once

#include <cstdint>
#include <string>

#include "camera_source.hpp"
#include "lasercam/config.hpp"
#include "lasercam/rig.hpp"
#include "powercube_driver.hpp"
#include "sick_driver.hpp"
#include "sweep_controller.hpp"

namespace lasercamd {

struct DaemonConfig {
  std::string lcm_url;  // "" = LCM's own default
  std::string log_level = "info";
  double status_period_s = 1.0;
  double reopen_min_s = 0.25;   // backoff when a device is absent or lost
  double reopen_max_s = 2.0;

  std::string sick_device = "/dev/ttyUSB0";
  SickDriverConfig sick;

  std::string powercube_device = "/dev/ttyUSB1";
  int powercube_baud = 38400;
  PowerCubeDriverConfig powercube;

  CameraSettings camera;  // device "" = no camera

  SweepConfig sweep;
  lasercam::Rig rig;
};

lasercam::config::ConfigResult<DaemonConfig> load_config(const std::string& path);
lasercam::config::ConfigResult<DaemonConfig> parse_config(std::string_view text,
                                                          const std::string& name);

}  // namespace lasercamd
