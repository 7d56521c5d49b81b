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
  # The same on the real chain's log (tests/e2e fixture log_corridor_loop); skips without it.
  add_executable(test_colour_e2e test_colour_e2e.cpp)
  target_link_libraries(test_colour_e2e PRIVATE lasercam::ws_colour lasercam::ws_calib lasercam::sim
                                                GTest::gtest_main lasercam::warnings)
  target_compile_definitions(test_colour_e2e PRIVATE
    LASERCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LASERCAM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  lasercam_discover_gtests(test_colour_e2e LABELS colour e2e
                           PROPERTIES FIXTURES_REQUIRED log_corridor_loop)
endif()

# The commands on files (needs the lasercam tool).
lasercam_add_gtest(test_colour_cli
  SOURCES test_colour_cli.cpp
  LIBS lasercam::ws_colour
  LABELS colour)
target_include_directories(test_colour_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_colour_cli PRIVATE LASERCAM_TOOL="$<TARGET_FILE:lasercam>")
add_dependencies(test_colour_cli lasercam)
