# libFuzzer target for the log reader (and sweep assembly on what it decodes), built and run
# by the fuzz preset (docs/fuzzing.md) over the checked-in corpus in corpus/.
# fuzz_log_seeds (every preset) regenerates that corpus's synthetic logs:
#   build/release/tests/fuzz_log/fuzz_log_seeds tests/fuzz_log/corpus
include("${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz.cmake")
add_executable(fuzz_log_seeds make_seeds.cpp)
target_link_libraries(fuzz_log_seeds PRIVATE lasercam_ws_synthetic lasercam::warnings)

lasercam_add_fuzz(fuzz_log SOURCES fuzz_log.cpp LIBS lasercam::ws_core)
lasercam_fuzz_test(fuzz_log BINARY fuzz_log CORPUS "${CMAKE_CURRENT_SOURCE_DIR}/corpus"
                   ARGS -max_len=65536 LABELS ws_core)
