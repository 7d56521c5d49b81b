# One binary, a file per module.
lasercam_add_gtest(test_daemon
  SOURCES test_sick_driver.cpp test_scan_clock.cpp test_powercube_driver.cpp
          test_sweep_controller.cpp test_daemon_config.cpp test_rate_meter.cpp
  LIBS lasercam::daemon
  LABELS daemon)
target_include_directories(test_daemon PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
if(TARGET lasercamd)
  add_dependencies(test_daemon lasercamd)
endif()

# The poll loop over the device table, with fake devices (pipes, real time).
lasercam_add_gtest(test_daemon_loop
  SOURCES test_daemon_loop.cpp
  LIBS lasercam::daemon
  LABELS daemon)

# The real lasercamd binary: sd_notify and the watchdog over a socket of the test's own, the
# command line's usage errors.
if(TARGET lasercamd)
  lasercam_add_gtest(test_lasercamd_process SOURCES test_lasercamd_process.cpp LABELS daemon)
  target_compile_definitions(test_lasercamd_process PRIVATE LASERCAMD_BIN="$<TARGET_FILE:lasercamd>")
  add_dependencies(test_lasercamd_process lasercamd)
endif()

# The golden SICK stream (tests/data/sick_stream_golden.bin) through a pty into the real
# lasercamd, its published scans diffed against sick_stream_golden.expected (the pty from the
# simulator's library, the published messages from LCM's file provider).
if(TARGET lasercamd AND TARGET lasercam::sim)
  lasercam_add_gtest(test_lasercamd_replay
    SOURCES test_lasercamd_replay.cpp
    LIBS lasercam::sim lasercam::common lasercam::lcmtypes PkgConfig::LCM
    LABELS daemon)
  target_compile_definitions(test_lasercamd_replay PRIVATE LASERCAMD_BIN="$<TARGET_FILE:lasercamd>")
  add_dependencies(test_lasercamd_replay lasercamd)
endif()
