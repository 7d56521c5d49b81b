lasercam_add_gtest(test_calibration_io
  SOURCES test_calibration_io.cpp
  LIBS lasercam::ws_core)
lasercam_add_gtest(test_calib
  SOURCES test_calib.cpp synthetic.cpp
  LIBS lasercam::ws_calib)
target_include_directories(test_calib SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# End to end through the `lasercam` binary (and lasercam-sim for the chessboard frames), on
# logs written from the ws_core synthetic room (its generator compiled in: tests/ws_core is
# added after this folder).
set(ws_synth "${PROJECT_SOURCE_DIR}/tests/ws_core/synthetic_log.cpp")
if(EXISTS "${ws_synth}")
  lasercam_add_gtest(test_calib_cli
    SOURCES test_calib_cli.cpp synthetic.cpp "${ws_synth}"
    LIBS lasercam::ws_calib PkgConfig::LCM
    LABELS cli)
  target_include_directories(test_calib_cli PRIVATE "${PROJECT_SOURCE_DIR}/tests/ws_core")
  target_include_directories(test_calib_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  add_dependencies(test_calib_cli lasercam)
  if(TARGET lasercam-sim)
    add_dependencies(test_calib_cli lasercam-sim)
  endif()
endif()

# Against the simulator's truth (its world and camera renderer, no devices).
if(TARGET lasercam_sim)
  lasercam_add_gtest(test_calib_sim
    SOURCES test_calib_sim.cpp
    LIBS lasercam::ws_calib lasercam::sim
    LABELS sim)
  target_include_directories(test_calib_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
