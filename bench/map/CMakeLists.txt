# `lasercam map` on a 100-sweep simulated building: wall time per stage and peak memory
# against the recording's length (issue 19). `ninja bench_map`; not a ctest test (minutes).
if(TARGET lasercam AND TARGET lasercam-sim)
  add_custom_target(bench_map
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_map_bench.sh" "${PROJECT_SOURCE_DIR}"
            "$<TARGET_FILE:lasercam-sim>" "$<TARGET_FILE:lasercam>" "${CMAKE_CURRENT_BINARY_DIR}/work" 1
    DEPENDS lasercam lasercam-sim USES_TERMINAL
    COMMENT "lasercam map on a 100-sweep building (records the log once)")
endif()
