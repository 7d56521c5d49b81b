# The capture path's CPU cost (YUYV 640x480 -> JPEG) against a raw-copy baseline in the same
# run; on synthetic frames on the host, or on vivid in the VM (run_vm_bench.sh).
add_executable(lasercam_bench_capture bench_capture.cpp)
target_link_libraries(lasercam_bench_capture PRIVATE lasercam::daemon lasercam::warnings)
if(LASERCAM_BUILD_TESTS)
  # Smoke run only (it must exit 0 and print figures); timing is never asserted.
  add_test(NAME bench_capture_smoke
           COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:lasercam_bench_capture>
                   -P "${CMAKE_CURRENT_SOURCE_DIR}/smoke.cmake")
  set_tests_properties(bench_capture_smoke PROPERTIES LABELS "bench")
endif()
