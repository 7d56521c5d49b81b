lasercam_add_gtest(test_camera_socket
  SOURCES test_camera_socket.cpp
  LIBS lasercam::common)
if(TARGET lasercam::sim)
  lasercam_add_gtest(test_sim
    SOURCES test_scene.cpp test_raycast.cpp test_motion.cpp test_emulators.cpp
    LIBS lasercam::sim)
  lasercam_add_gtest(test_sim_devices
    SOURCES test_sim_devices.cpp
    LIBS lasercam::sim)
endif()
