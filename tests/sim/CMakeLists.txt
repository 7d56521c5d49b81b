lasercam_add_gtest(test_camera_socket
  SOURCES test_camera_socket.cpp
  LIBS lasercam::common)
