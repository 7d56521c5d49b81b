# libFuzzer target for the log reader (and sweep assembly on what it decodes), built with
# clang++ outside the main build and run briefly by ctest; SKIPPED without clang/libFuzzer.
set(LASERCAM_FUZZ_LOG_SECONDS 20 CACHE STRING "Seconds the log fuzz target runs under ctest")
add_executable(fuzz_log_seeds make_seeds.cpp)
target_link_libraries(fuzz_log_seeds PRIVATE lasercam_ws_synthetic lasercam::warnings)
set(seeds "${CMAKE_CURRENT_BINARY_DIR}/seeds")
add_test(NAME fuzz_log_make_seeds COMMAND fuzz_log_seeds "${seeds}")
set_tests_properties(fuzz_log_make_seeds PROPERTIES FIXTURES_SETUP fuzz_log_seeds LABELS "fuzz;ws_core")
add_test(NAME fuzz_log
  COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz_log.sh" "${PROJECT_SOURCE_DIR}"
          "${PROJECT_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}" "${seeds}" ${LASERCAM_FUZZ_LOG_SECONDS})
set_tests_properties(fuzz_log PROPERTIES FIXTURES_REQUIRED fuzz_log_seeds
  SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS "fuzz;ws_core")
