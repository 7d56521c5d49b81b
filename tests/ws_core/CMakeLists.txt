# Workstation core: cloud files, the log reader, sweep assembly.
lasercam_add_gtest(test_ws_cloud_io SOURCES test_cloud_io.cpp LIBS lasercam::ws_core
                   LABELS ws_core)
# The test compares with PCL's own readers.
target_include_directories(test_ws_cloud_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

# Synthetic logs with exact geometry (also used by the log fuzzer's seeds and the benchmark).
add_library(lasercam_ws_synthetic STATIC synthetic_log.cpp)
target_include_directories(lasercam_ws_synthetic PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(lasercam_ws_synthetic PUBLIC lasercam::common lasercam::lcmtypes
                      PkgConfig::LCM PRIVATE lasercam::warnings)

lasercam_add_gtest(test_ws_log SOURCES test_log.cpp
                   LIBS lasercam::ws_core lasercam_ws_synthetic LABELS ws_core)
lasercam_add_gtest(test_ws_sweeps SOURCES test_sweeps.cpp
                   LIBS lasercam::ws_core lasercam_ws_synthetic LABELS ws_core)
