# Registration: lasercam's planes, planes+icp and icp beside PCL's ICP and GICP and small_gicp's
# GICP (peers/gicp_pairs.py), same pairs, one run. PCL stays in pcl_baselines.cpp.
add_executable(bench_registration bench_registration.cpp pcl_baselines.cpp)
target_include_directories(bench_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# GCC 12 reports a false -Warray-bounds inside Eigen templates that PCL instantiates.
set_source_files_properties(pcl_baselines.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
target_link_libraries(bench_registration PRIVATE lasercam::ws_registration ${PCL_LIBRARIES}
                                                 lasercam::warnings)
target_compile_definitions(bench_registration PRIVATE
  LASERCAM_SHARED_DATA_DIR="${LASERCAM_SHARED_DATA_DIR}"
  LASERCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(LASERCAM_BUILD_TESTS)
  # Accuracy only (planes+icp against the truth); no timing is asserted.
  add_test(NAME bench_registration_accuracy COMMAND bench_registration --check)
  # Exit 77 (skipped, with the reason) when the shared real pairs are missing.
  set_tests_properties(bench_registration_accuracy PROPERTIES LABELS "registration;bench" TIMEOUT 600
                       SKIP_RETURN_CODE 77)
endif()
