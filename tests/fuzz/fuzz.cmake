# libFuzzer targets as CMake targets (the `fuzz` preset: clang, LASERCAM_FUZZ=ON, every
# library compiled with -fsanitize=fuzzer-no-link,address,undefined by the root CMakeLists).
#
#   lasercam_add_fuzz(NAME SOURCES a.cpp ... LIBS lib ... [DEFINES d ...])
#     builds the target NAME, linked with -fsanitize=fuzzer,address,undefined, and adds it
#     to the `lasercam_fuzz` target (what the fuzz build preset builds).
#   lasercam_fuzz_test(TEST NAME BINARY CORPUS DIR [RUNS N] [ARGS libFuzzer options ...])
#     registers the ctest TEST: BINARY run for N runs (-runs=N, after the corpus) over the
#     checked-in corpus DIR, minus its crash-* reproducers (tests/fuzz/run_fuzz.sh).
#
# Without LASERCAM_FUZZ both do nothing: the fuzz targets exist only in the fuzz preset.
set(LASERCAM_FUZZ_RUNS 20000 CACHE STRING "libFuzzer -runs= for each fuzz test under ctest")

if(LASERCAM_FUZZ AND NOT TARGET lasercam_fuzz)
  add_custom_target(lasercam_fuzz)
endif()

function(lasercam_add_fuzz name)
  if(NOT LASERCAM_FUZZ)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} lasercam::warnings)
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(lasercam_fuzz ${name})
endfunction()

function(lasercam_fuzz_test test)
  if(NOT LASERCAM_FUZZ)
    return()
  endif()
  cmake_parse_arguments(ARG "" "BINARY;CORPUS;RUNS" "ARGS;LABELS" ${ARGN})
  if(NOT ARG_RUNS)
    set(ARG_RUNS ${LASERCAM_FUZZ_RUNS})
  endif()
  add_test(NAME ${test}
    COMMAND sh "${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzz.sh" "$<TARGET_FILE:${ARG_BINARY}>"
            "${ARG_CORPUS}" "${CMAKE_CURRENT_BINARY_DIR}/${test}.work" ${ARG_RUNS} ${ARG_ARGS})
  set_tests_properties(${test} PROPERTIES TIMEOUT 1800 LABELS "fuzz;${ARG_LABELS}")
endfunction()
