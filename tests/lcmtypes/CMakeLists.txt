# The lasercam types in LCM's own tools (lcmtypes/; docs/robot-guide.md, "LCM's own tools"):
#   LcmTypes.Python*   the lcm-gen --python package reads every event of a recorded log with
#                      lcm.EventLog (.venv, scripts/setup), decodes each with its type and
#                      counts as `lasercam inspect --json` does; scripts/lcm_log_summary.py too;
#   LcmTypes.LcmSpy*   lcm-spy's lookup and decoding (tests/lcmtypes/LcmSpyCheck.java) with the
#                      types from lasercam_lcmtypes.jar through CLASSPATH, and its message view
#                      drawn headless, one PNG per channel in build/<preset>/lcmtypes-test/.
# Each on two logs: a short offline recording of loop.toml (this folder's fixture, all seven
# channels with ODOMETRY, no root needed) and the real chain's corridor-loop log (tests/e2e's
# fixture, which has no ODOMETRY; skipped when that fixture skips).
# What they need and the machine lacks (the venv, a JDK, lcm.jar, jchart2d.jar) fails them
# with its name: scripts/setup installs all of it. -DLASERCAM_LCMTYPES_JAVA=OFF leaves the
# LcmSpy tests out.
if(NOT (TARGET lasercam AND TARGET lasercam-sim))
  return()
endif()
set(lt_out "${PROJECT_BINARY_DIR}/lcmtypes-test")
set(offline_log "${lt_out}/loop.lcmlog")
set(chain_dir "${PROJECT_BINARY_DIR}/e2e/corridor-loop")
set(have_chain OFF)
if(TARGET lasercamd)  # tests/e2e records log_corridor_loop
  set(have_chain ON)
endif()

# Two sweeps of loop.toml (about 6 s of log, 600 events), a fixed start: the same bytes each run.
add_test(NAME log_lcmtypes_loop
  COMMAND "$<TARGET_FILE:lasercam-sim>" record --scene "${PROJECT_SOURCE_DIR}/sim/scenes/loop.toml"
          --sweeps 2 --start-utime 1700000000000000 --quiet --out "${offline_log}")
set_tests_properties(log_lcmtypes_loop PROPERTIES FIXTURES_SETUP log_lcmtypes_loop TIMEOUT 120
                     LABELS "lcmtypes")
file(MAKE_DIRECTORY "${lt_out}")

set(all_channels "LASER_SCAN,TILT_STATE,CAMERA_IMAGE,SWEEP,LASERCAMD_STATUS,LASERCAM_RIG,ODOMETRY")
set(chain_channels "LASER_SCAN,TILT_STATE,CAMERA_IMAGE,SWEEP,LASERCAMD_STATUS,LASERCAM_RIG")

# Python: the project's venv, never the system Python. A missing venv fails with its remedy.
set(LASERCAM_VENV_PYTHON "${PROJECT_SOURCE_DIR}/.venv/bin/python" CACHE FILEPATH
    "The project venv's python (scripts/setup makes it)")
function(lasercam_lcmtypes_python name log fixture require skip_file labels)
  add_test(NAME ${name}
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_venv.sh" "${LASERCAM_VENV_PYTHON}"
            "${CMAKE_CURRENT_SOURCE_DIR}/test_lcmtypes_python.py" --log "${log}"
            --lasercam "$<TARGET_FILE:lasercam>" --types "${LASERCAM_LCMTYPES_PYTHON_DIR}"
            --summary "${PROJECT_SOURCE_DIR}/scripts/lcm_log_summary.py" --require "${require}"
            --skip-file "${skip_file}")
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${fixture} SKIP_RETURN_CODE 77
                       TIMEOUT 300 LABELS "${labels}")
endfunction()
lasercam_lcmtypes_python(LcmTypes.PythonDecodesOfflineLog "${offline_log}" log_lcmtypes_loop
                         "${all_channels}" - "lcmtypes")
if(have_chain)
  lasercam_lcmtypes_python(LcmTypes.PythonDecodesRealChainLog "${chain_dir}/lasercam.lcmlog"
                           log_corridor_loop "${chain_channels}" "${chain_dir}/SKIPPED" "lcmtypes;e2e")
endif()

# Java: lasercam_lcmtypes.jar as lcm-spy uses it.
if(NOT LASERCAM_LCMTYPES_JAVA)
  return()
endif()
if(NOT TARGET lasercam_lcmtypes_java)
  # The jar could not be built (lcmtypes/CMakeLists.txt said why at configure time): a
  # failing test, never a silent pass.
  add_test(NAME LcmTypes.LcmSpyJarBuilt
    COMMAND ${CMAKE_COMMAND} -E echo
            "FAIL: lasercam_lcmtypes.jar was not built: ${LASERCAM_LCMTYPES_JAVA_MISSING}")
  # cmake -E echo exits 0: the test fails on its own output.
  set_tests_properties(LcmTypes.LcmSpyJarBuilt PROPERTIES FAIL_REGULAR_EXPRESSION "FAIL:"
                       LABELS "lcmtypes")
  return()
endif()
include(UseJava)
add_jar(lasercam_lcmtypes_spycheck SOURCES LcmSpyCheck.java INCLUDE_JARS "${LASERCAM_LCM_JAR}")
find_file(LASERCAM_JCHART2D_JAR jchart2d.jar PATHS /usr/share/java /usr/local/share/java
          DOC "jchart2d (Debian: libjchart2d-java), which lcm-spy's message view needs")
set(jchart2d "${LASERCAM_JCHART2D_JAR}")
if(NOT jchart2d)
  set(jchart2d "jchart2d.jar-not-found")  # the test names it and fails
endif()
set(channel_classes LASER_SCAN=lasercam.laser_scan_t TILT_STATE=lasercam.tilt_state_t
    CAMERA_IMAGE=lasercam.image_t SWEEP=lasercam.sweep_t LASERCAMD_STATUS=lasercam.status_t
    LASERCAM_RIG=lasercam.rig_t ODOMETRY=lasercam.odometry_t)
function(lasercam_lcmtypes_spy name log fixture require skip_file out labels)
  add_test(NAME ${name}
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_spy_check.sh" "${Java_JAVA_EXECUTABLE}"
            "${LASERCAM_LCM_JAR}" "${jchart2d}"
            "$<TARGET_PROPERTY:lasercam_lcmtypes_spycheck,JAR_FILE>"
            "$<TARGET_PROPERTY:lasercam_lcmtypes_java,JAR_FILE>" "$<TARGET_FILE:lasercam>"
            "${log}" "${out}" "${skip_file}" "${require}" ${channel_classes})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${fixture} SKIP_RETURN_CODE 77
                       TIMEOUT 300 LABELS "${labels}")
endfunction()
lasercam_lcmtypes_spy(LcmTypes.LcmSpyDecodesOfflineLog "${offline_log}" log_lcmtypes_loop
                      "${all_channels}" - "${lt_out}/spy-offline" "lcmtypes")
if(have_chain)
  lasercam_lcmtypes_spy(LcmTypes.LcmSpyDecodesRealChainLog "${chain_dir}/lasercam.lcmlog"
                        log_corridor_loop "${chain_channels}" "${chain_dir}/SKIPPED"
                        "${lt_out}/spy-corridor" "lcmtypes;e2e")
endif()
