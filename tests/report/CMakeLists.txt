if(TARGET lasercam_ws_report)
  lasercam_add_gtest(test_report SOURCES test_render.cpp test_report_html.cpp
                     LIBS lasercam::ws_report)
endif()
if(TARGET lasercam_ws_core)
  lasercam_add_gtest(test_trajectory SOURCES test_trajectory.cpp LIBS lasercam::ws_core)
endif()
