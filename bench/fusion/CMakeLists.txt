# Colour fusion: lasercam's sorted-grid fusion against a PCL KdTreeFLANN::radiusSearch baseline,
# and the voxel variant beside pcl::VoxelGrid, on the same synthetic map, in one run.
add_executable(bench_fusion bench_fusion.cpp)
target_include_directories(bench_fusion SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(bench_fusion PRIVATE lasercam::ws_colour ${PCL_LIBRARIES} lasercam::warnings)
if(LASERCAM_BUILD_TESTS)
  # Agreement only, on a small map: no timing is asserted.
  add_test(NAME bench_fusion_agreement COMMAND bench_fusion --points 60000 --repeat 1)
  set_tests_properties(bench_fusion_agreement PROPERTIES LABELS "colour;bench" TIMEOUT 300)
endif()
