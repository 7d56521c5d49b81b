lasercam_add_gtest(test_protocols
  SOURCES test_sick.cpp test_powercube.cpp
  LIBS lasercam::common lasercam::lcmtypes
  LABELS protocols)
