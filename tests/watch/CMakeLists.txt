# `lasercam watch` in tmux against the real chain (lasercam-sim -> lasercamd) in a private
# network namespace, with the SICK unplugged for 10 s and the camera stalled for 6 s
# (run_watch.sh says what is checked).
# Needs root, ip(8) and tmux; skips (77) with the reason otherwise.
if(TARGET lasercam AND TARGET lasercamd AND TARGET lasercam-sim)
  add_test(NAME watch_tmux
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_watch.sh" "${PROJECT_SOURCE_DIR}"
            "$<TARGET_FILE:lasercam-sim>" "$<TARGET_FILE:lasercamd>" "$<TARGET_FILE:lasercam>"
            "${PROJECT_BINARY_DIR}/watch")
  set_tests_properties(watch_tmux PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE
                       LABELS "e2e;watch")
endif()

# The core (ws/watch.hpp) on synthetic messages and a fake clock.
lasercam_add_gtest(test_ws_watch SOURCES test_watch.cpp
                   LIBS lasercam::ws_core lasercam_ws_synthetic LABELS watch)
