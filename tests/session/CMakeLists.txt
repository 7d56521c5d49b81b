# The session layer (lasercam/ws/session.hpp) on synthetic logs written in the test.
lasercam_add_gtest(test_ws_session SOURCES test_session.cpp
                   LIBS lasercam::ws_session lasercam_ws_synthetic LABELS session)
target_include_directories(test_ws_session SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
