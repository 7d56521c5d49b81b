if(TARGET lasercam_ws_report)
  lasercam_add_gtest(test_report SOURCES test_render.cpp LIBS lasercam::ws_report)
endif()
