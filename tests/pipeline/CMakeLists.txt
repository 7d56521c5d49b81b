# The demo's workstation half (scripts/process) on the test run's own real-chain logs, then
# checks on what it produced: calibration and trajectory against the simulator's truth, and
# the report opened in headless Chromium.
if(NOT (TARGET lasercam AND TARGET lasercam-sim AND TARGET lasercamd))
  return()
endif()
set(e2e_out "${PROJECT_BINARY_DIR}/e2e")
# Skips (77, leaving only pipeline/SKIPPED with the reason) when a log fixture skipped.
add_test(NAME pipeline_outputs
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_process.sh" "${PROJECT_SOURCE_DIR}"
          "${PROJECT_BINARY_DIR}" "${e2e_out}/pipeline" "${e2e_out}")
set_tests_properties(pipeline_outputs PROPERTIES
  FIXTURES_SETUP pipeline_outputs FIXTURES_REQUIRED "log_calibration_room;log_corridor_loop"
  SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS "e2e")

add_executable(test_pipeline test_pipeline.cpp)
target_include_directories(test_pipeline SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(test_pipeline PRIVATE lasercam::ws_report ${OpenCV_LIBS} GTest::gtest_main
                                            lasercam::warnings)
target_compile_definitions(test_pipeline PRIVATE PIPELINE_DIR="${e2e_out}/pipeline"
                           E2E_DIR="${e2e_out}")
gtest_discover_tests(test_pipeline DISCOVERY_TIMEOUT 60
                     PROPERTIES FIXTURES_REQUIRED pipeline_outputs LABELS "e2e")

# The report's 3D viewer on the real map, in headless Chromium with software WebGL (the same
# checks as tests/report's report_viewer_browser, on this run's report; skips, 77, when the
# pipeline skipped or chromium or libjs-three is missing).
find_program(LASERCAM_PYTHON3 python3)
if(LASERCAM_PYTHON3)
  add_test(NAME pipeline_report_viewer
           COMMAND ${LASERCAM_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/report/test_viewer_browser.py
                   --report "${e2e_out}/pipeline/report.html" --work "${CMAKE_CURRENT_BINARY_DIR}/viewer")
  set_tests_properties(pipeline_report_viewer PROPERTIES
    FIXTURES_REQUIRED pipeline_outputs SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS "e2e")
endif()
