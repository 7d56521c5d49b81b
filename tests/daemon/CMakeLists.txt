lasercam_add_gtest(test_daemon
  SOURCES test_daemon.cpp
  LIBS lasercam::daemon
  LABELS daemon)
target_include_directories(test_daemon PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
if(TARGET lasercamd)
  add_dependencies(test_daemon lasercamd)
endif()
