lasercam_add_gtest(test_colour
  SOURCES test_colour.cpp test_fusion.cpp test_colour_io.cpp
  LIBS lasercam::ws_colour
  LABELS colour)
target_include_directories(test_colour SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})

# Colour accuracy against the simulator's true surface colours (corridor-loop scene).
if(TARGET lasercam_sim)
  lasercam_add_gtest(test_colour_sim
    SOURCES test_colour_sim.cpp
    LIBS lasercam::ws_colour lasercam::sim
    LABELS colour)
endif()

# The commands on files (needs the lasercam tool).
lasercam_add_gtest(test_colour_cli
  SOURCES test_colour_cli.cpp
  LIBS lasercam::ws_colour
  LABELS colour)
target_include_directories(test_colour_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_colour_cli PRIVATE LASERCAM_TOOL="$<TARGET_FILE:lasercam>")
add_dependencies(test_colour_cli lasercam)
