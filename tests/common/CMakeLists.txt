lasercam_add_gtest(test_common
  SOURCES test_config.cpp test_clock.cpp test_transform.cpp test_result.cpp
  LIBS lasercam::common)
lasercam_add_gtest(test_lcmtypes
  SOURCES test_lcmtypes.cpp
  LIBS lasercam::lcmtypes lasercam::common)
