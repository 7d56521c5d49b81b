// The LCM channels (docs/ARCHITECTURE.md), one list for the daemon that publishes them and
// the workstation that reads them.
#pragma once

namespace lasercam::channel {

inline constexpr const char* kLaserScan = "LASER_SCAN";          // laser_scan_t
inline constexpr const char* kTiltState = "TILT_STATE";          // tilt_state_t
inline constexpr const char* kCameraImage = "CAMERA_IMAGE";      // image_t
inline constexpr const char* kSweep = "SWEEP";                   // sweep_t
inline constexpr const char* kStatus = "LASERCAMD_STATUS";       // status_t
inline constexpr const char* kRig = "LASERCAM_RIG";              // rig_t
inline constexpr const char* kOdometry = "ODOMETRY";             // odometry_t (any robot process)

}  // namespace lasercam::channel
