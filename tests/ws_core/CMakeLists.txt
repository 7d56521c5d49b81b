# Workstation core: cloud files, the log reader, sweep assembly.
lasercam_add_gtest(test_ws_cloud_io SOURCES test_cloud_io.cpp LIBS lasercam::ws_core
                   LABELS ws_core)
# The test compares with PCL's own readers.
target_include_directories(test_ws_cloud_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
