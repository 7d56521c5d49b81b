lasercam_add_gtest(test_calibration_io
  SOURCES test_calibration_io.cpp
  LIBS lasercam::ws_core)
