# Workstation core: cloud files, the log reader, sweep assembly.
lasercam_add_gtest(test_ws_cloud_io SOURCES test_cloud_io.cpp LIBS lasercam::ws_core
                   LABELS ws_core)
# The test compares with PCL's own readers.
target_include_directories(test_ws_cloud_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

# LAS, our own writer and reader (no PCL).
lasercam_add_gtest(test_ws_cloud_las SOURCES test_cloud_las.cpp LIBS lasercam::ws_core
                   LABELS ws_core)

# Synthetic logs with exact geometry (also used by the log fuzzer's seeds and the benchmark).
add_library(lasercam_ws_synthetic STATIC synthetic_log.cpp)
target_include_directories(lasercam_ws_synthetic PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(lasercam_ws_synthetic PUBLIC lasercam::common lasercam::lcmtypes
                      PkgConfig::LCM PRIVATE lasercam::warnings)

lasercam_add_gtest(test_ws_log SOURCES test_log.cpp
                   LIBS lasercam::ws_core lasercam_ws_synthetic LABELS ws_core)
lasercam_add_gtest(test_ws_sweeps SOURCES test_sweeps.cpp
                   LIBS lasercam::ws_core lasercam_ws_synthetic LABELS ws_core)

# Against the simulator's truth: the real chain's log (fixture log_calibration_room, from
# tests/e2e) and scans cast in-process at a fast tilt. Skipped without the simulator library.
if(TARGET lasercam_sim)
  add_executable(test_ws_sweeps_sim test_sweeps_sim.cpp)
  target_link_libraries(test_ws_sweeps_sim PRIVATE lasercam::ws_core lasercam::sim
                        lasercam_ws_synthetic GTest::gtest_main lasercam::warnings)
  target_compile_definitions(test_ws_sweeps_sim PRIVATE
    LASERCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LASERCAM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  lasercam_discover_gtests(test_ws_sweeps_sim LABELS ws_core e2e
                           PROPERTIES FIXTURES_REQUIRED log_calibration_room)
endif()

# The commands as a user runs them (exit codes, outputs).
if(TARGET lasercam)
  lasercam_add_gtest(test_ws_cli SOURCES test_cli.cpp
                     LIBS lasercam::ws_core lasercam_ws_synthetic LABELS ws_core)
  target_compile_definitions(test_ws_cli PRIVATE LASERCAM_TOOL="$<TARGET_FILE:lasercam>")
  add_dependencies(test_ws_cli lasercam)
endif()

# LAS against laspy (an independent reader and writer, from the project venv) on the real
# chain's log: `sweeps`/`colorize --format las` read by laspy against our PCDs, laspy's files
# read by `fuse` and `register`. Skips only when the log fixture skipped; fails without .venv.
if(TARGET lasercam)
  add_test(NAME Las.LaspyReadsOursAndWeReadLaspys
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_las_laspy.sh" "${PROJECT_SOURCE_DIR}"
            "$<TARGET_FILE:lasercam>" "${PROJECT_BINARY_DIR}/e2e/calibration-room"
            "${PROJECT_BINARY_DIR}/test-tmp/las_laspy")
  set_tests_properties(Las.LaspyReadsOursAndWeReadLaspys PROPERTIES
    FIXTURES_REQUIRED log_calibration_room SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "ws_core;e2e")
endif()
