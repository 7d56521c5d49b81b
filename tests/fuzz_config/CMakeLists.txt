# libFuzzer targets for the TOML files from outside: lasercamd's configuration, the
# simulator's scenes, rigs (common's parse_rig and the workstation's --rig reader).
# Built and run by the fuzz preset only (docs/fuzzing.md).
include("${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz.cmake")
set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
set(fuzz_inc "${PROJECT_SOURCE_DIR}/tests/fuzz")

lasercam_add_fuzz(fuzz_daemon_config SOURCES fuzz_daemon_config.cpp LIBS lasercam::daemon)
lasercam_fuzz_test(fuzz_daemon_config BINARY fuzz_daemon_config CORPUS "${corpus}/daemon_config"
                   ARGS -max_len=16384 -dict=${CMAKE_CURRENT_SOURCE_DIR}/toml.dict LABELS daemon)

if(TARGET lasercam_sim)
  lasercam_add_fuzz(fuzz_scene SOURCES fuzz_scene.cpp LIBS lasercam::sim
                    DEFINES LASERCAM_SCENE_DIR="${PROJECT_SOURCE_DIR}/sim/scenes")
  lasercam_fuzz_test(fuzz_scene BINARY fuzz_scene CORPUS "${corpus}/scene"
                     ARGS -max_len=16384 -dict=${CMAKE_CURRENT_SOURCE_DIR}/toml.dict LABELS sim)
endif()

if(TARGET lasercam_ws_core)
  lasercam_add_fuzz(fuzz_rig SOURCES fuzz_rig.cpp LIBS lasercam::ws_core)
  if(LASERCAM_FUZZ)
    target_include_directories(fuzz_rig PRIVATE "${fuzz_inc}")
  endif()
  lasercam_fuzz_test(fuzz_rig BINARY fuzz_rig CORPUS "${corpus}/rig"
                     ARGS -max_len=8192 -dict=${CMAKE_CURRENT_SOURCE_DIR}/toml.dict LABELS ws_core)
endif()
