# Sweep assembly speed, points per second, against a straightforward baseline in the same run.
if(TARGET lasercam_ws_synthetic)
  add_executable(bench_sweeps bench_sweeps.cpp)
  target_link_libraries(bench_sweeps PRIVATE lasercam::ws_core lasercam_ws_synthetic lasercam::warnings)
endif()
