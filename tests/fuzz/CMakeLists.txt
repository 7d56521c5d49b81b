# libFuzzer targets for the protocol codecs, built with clang++ outside the main (g++) build
# and run briefly by ctest; SKIPPED (not passed) when clang or libFuzzer is missing.
set(LASERCAM_FUZZ_SECONDS 15 CACHE STRING "Seconds each protocol fuzz target runs under ctest")
set(fuzz_dir "${CMAKE_CURRENT_BINARY_DIR}")
set(src "${PROJECT_SOURCE_DIR}")
add_test(NAME fuzz_sick
  COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh" fuzz_sick "${fuzz_dir}"
          ${LASERCAM_FUZZ_SECONDS} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/sick"
          "-I${src}/common/include"
          "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_sick.cpp" "${src}/common/src/sick_framer.cpp"
          "${src}/common/src/sick_messages.cpp")
add_test(NAME fuzz_powercube
  COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh" fuzz_powercube "${fuzz_dir}"
          ${LASERCAM_FUZZ_SECONDS} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/powercube"
          "-I${src}/common/include"
          "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_powercube.cpp" "${src}/common/src/powercube.cpp")
set_tests_properties(fuzz_sick fuzz_powercube PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "fuzz;protocols")
