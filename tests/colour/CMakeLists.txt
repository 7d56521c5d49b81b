lasercam_add_gtest(test_colour
  SOURCES test_colour.cpp test_fusion.cpp test_colour_io.cpp
  LIBS lasercam::ws_colour
  LABELS colour)
target_include_directories(test_colour SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
