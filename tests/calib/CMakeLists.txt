lasercam_add_gtest(test_calibration_io
  SOURCES test_calibration_io.cpp
  LIBS lasercam::ws_core)
lasercam_add_gtest(test_calib
  SOURCES test_calib.cpp synthetic.cpp
  LIBS lasercam::ws_calib)
target_include_directories(test_calib SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
