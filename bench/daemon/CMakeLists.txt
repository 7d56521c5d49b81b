# lasercamd's CPU per 1000 scans and peak RSS while streaming at 500000 baud against the
# simulator, beside its idle loop (same run). `ninja bench_daemon` (needs root for ip netns);
# not a ctest test: figures, never assertions.
if(TARGET lasercamd AND TARGET lasercam-sim)
  add_custom_target(bench_daemon
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_bench.sh" "${PROJECT_SOURCE_DIR}"
            "$<TARGET_FILE:lasercam-sim>" "$<TARGET_FILE:lasercamd>" 30
    DEPENDS lasercamd lasercam-sim USES_TERMINAL
    COMMENT "lasercamd streaming benchmark (30 s + baseline)")
endif()

# The soak test: 10 minutes streaming from the simulator, RSS, fds and CPU sampled every 30 s
# and checked flat within 5 %. `ninja bench_daemon_soak` (root); not a ctest test.
if(TARGET lasercamd AND TARGET lasercam-sim)
  add_custom_target(bench_daemon_soak
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/soak.sh" "${PROJECT_SOURCE_DIR}"
            "$<TARGET_FILE:lasercam-sim>" "$<TARGET_FILE:lasercamd>" 10
    DEPENDS lasercamd lasercam-sim USES_TERMINAL
    COMMENT "lasercamd soak test (10 min)")
endif()
