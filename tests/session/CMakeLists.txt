# The session layer (lasercam/ws/session.hpp) on synthetic logs written in the test.
# calib: the tests' forward calibrations use calib::R_virtual_arm; the session layer itself
# does not calibrate.
lasercam_add_gtest(test_ws_session SOURCES test_session.cpp
                   LIBS lasercam::ws_session lasercam::ws_calib lasercam_ws_synthetic LABELS session)
target_include_directories(test_ws_session SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The colour behaviour the two commands share, as a user runs them.
if(TARGET lasercam)
  lasercam_add_gtest(test_ws_session_cli SOURCES test_session_cli.cpp
                     LIBS lasercam::ws_session lasercam::ws_calib lasercam_ws_synthetic LABELS session)
  target_include_directories(test_ws_session_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(test_ws_session_cli PRIVATE LASERCAM_TOOL="$<TARGET_FILE:lasercam>")
  add_dependencies(test_ws_session_cli lasercam)
endif()
