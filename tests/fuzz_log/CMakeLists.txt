# libFuzzer target for the log reader (and sweep assembly on what it decodes), built with
# clang++ outside the main build and run briefly by ctest; SKIPPED without clang/libFuzzer.
set(LASERCAM_FUZZ_LOG_SECONDS 20 CACHE STRING "Seconds the log fuzz target runs under ctest")
add_executable(fuzz_log_seeds make_seeds.cpp)
target_link_libraries(fuzz_log_seeds PRIVATE lasercam_ws_synthetic lasercam::warnings)
set(seeds "${CMAKE_CURRENT_BINARY_DIR}/seeds")
add_test(NAME fuzz_log_make_seeds COMMAND fuzz_log_seeds "${seeds}")
set_tests_properties(fuzz_log_make_seeds PROPERTIES FIXTURES_SETUP fuzz_log_seeds LABELS "fuzz;ws_core")
set(src "${PROJECT_SOURCE_DIR}")
add_test(NAME fuzz_log
  COMMAND sh "${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzz.sh" fuzz_log "${CMAKE_CURRENT_BINARY_DIR}"
          ${LASERCAM_FUZZ_LOG_SECONDS} "${seeds}"
          "-DTOML_HEADER_ONLY=0 -DTOML_SHARED_LIB=1 -I${src}/workstation/include -I${src}/common/include -isystem ${PROJECT_BINARY_DIR}/lcmtypes/include -isystem /usr/include/eigen3 -ltomlplusplus --run -max_len=65536"
          "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_log.cpp" "${src}/workstation/src/core/log.cpp"
          "${src}/workstation/src/core/sweeps.cpp" "${src}/workstation/src/core/cloud.cpp"
          "${src}/common/src/rig.cpp" "${src}/common/src/config.cpp")
set_tests_properties(fuzz_log PROPERTIES FIXTURES_REQUIRED fuzz_log_seeds
  SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS "fuzz;ws_core")
