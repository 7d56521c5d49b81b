if(TARGET lasercam_ws_report)
  lasercam_add_gtest(test_report SOURCES test_render.cpp test_report_html.cpp test_viewer.cpp
                     LIBS lasercam::ws_report)
endif()
if(TARGET lasercam_ws_core)
  lasercam_add_gtest(test_trajectory SOURCES test_trajectory.cpp LIBS lasercam::ws_core)
endif()
# The 3D viewer in headless Chromium with software WebGL (skips, 77, without chromium or
# libjs-three): no console error, a canvas that is not blank, a camera move that changes it,
# and the static render in its place without WebGL.
find_program(LASERCAM_PYTHON3 python3)
if(TARGET lasercam AND LASERCAM_PYTHON3)
  add_test(NAME report_viewer_browser
           COMMAND ${LASERCAM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_viewer_browser.py
                   --lasercam $<TARGET_FILE:lasercam> --work ${CMAKE_CURRENT_BINARY_DIR}/viewer_browser)
  set_tests_properties(report_viewer_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
endif()
