# The real chain: lasercam-sim + lasercamd + lcm-logger in a private network namespace.
# Fixtures record one log per scene per test run, shared by every test that needs one:
#   log_calibration_room -> ${PROJECT_BINARY_DIR}/e2e/calibration-room/{lasercam.lcmlog,truth/}
#   log_corridor_loop    -> ${PROJECT_BINARY_DIR}/e2e/corridor-loop/{lasercam.lcmlog,truth/}
#   log_faults (this folder's own) -> ${PROJECT_BINARY_DIR}/e2e/faults/
# (calibration_room and corridor_loop are symlinks to the same folders.)
# Without root, ip netns, the simulator or a scene the fixture is SKIPPED: it leaves only
# <dir>/SKIPPED (its reason), and the tests skip with that reason, never on an older log.
# Cases that do not apply to a run (fault checks on a clean log, rate checks on the fault
# log) are compiled out of that run's binary (E2E_FAULTS), so they are not listed at all.
set(e2e_sim "$<TARGET_FILE_DIR:lasercamd>/../sim/lasercam-sim")
if(TARGET lasercam-sim)
  set(e2e_sim "$<TARGET_FILE:lasercam-sim>")
endif()
set(e2e_daemon "$<TARGET_FILE:lasercamd>")
set(e2e_out "${PROJECT_BINARY_DIR}/e2e")

function(lasercam_e2e_fixture fixture scene seconds dir)
  add_test(NAME ${fixture}
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_chain.sh" "${PROJECT_SOURCE_DIR}" "${e2e_sim}"
            "${e2e_daemon}" ${scene} ${seconds} "${e2e_out}/${dir}" ${ARGN})
  # The nominal robot (--nominal-rig): these logs isolate the chain and the workstation's
  # stages from the shipped robot's rig errors, which tests/registration's
  # test_rig_calibration_sim records and calibrates (docs/rig-calibration.md).
  set_tests_properties(${fixture} PROPERTIES FIXTURES_SETUP ${fixture} SKIP_RETURN_CODE 77
                       TIMEOUT 180 RUN_SERIAL TRUE LABELS "e2e" ENVIRONMENT LASERCAM_SIM_ARGS=--nominal-rig)
endfunction()

# The calibration session nods at 6 deg/s (docs/calibration.md: the scan lines then lie
# 0.16 deg apart on the targets), one sweep per scene pose.
lasercam_e2e_fixture(log_calibration_room calibration-room 34 calibration-room)
set_tests_properties(log_calibration_room PROPERTIES ENVIRONMENT "LASERCAM_TILT_DEG_S=6;LASERCAM_SIM_ARGS=--nominal-rig")
lasercam_e2e_fixture(log_corridor_loop corridor-loop 40 corridor-loop)
# Faults (sim times from its start): byte corruption throughout, a garbage burst every 4 s,
# the SICK gone for 3 s at 12 s, the PowerCube in its error state at 20 s.
lasercam_e2e_fixture(log_faults calibration-room 34 faults
  --fault corrupt:sick:0.0005 --fault garbage:sick:4:40 --fault vanish:sick:12:3
  --fault powercube-error:20)
file(MAKE_DIRECTORY "${e2e_out}")
file(CREATE_LINK calibration-room "${e2e_out}/calibration_room" SYMBOLIC)
file(CREATE_LINK corridor-loop "${e2e_out}/corridor_loop" SYMBOLIC)

function(lasercam_e2e_checks name dir fixture faults)
  add_executable(${name} test_e2e.cpp)
  target_link_libraries(${name} PRIVATE lasercam::lcmtypes PkgConfig::LCM GTest::gtest_main
                                        lasercam::warnings)
  target_compile_definitions(${name} PRIVATE E2E_SCENE_DIR="${e2e_out}/${dir}"
                             E2E_FIXTURE="${fixture}" E2E_FAULTS=${faults} E2E_VANISH_S=3.0
                             E2E_REHOME_S=4.0)
  gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60
                       PROPERTIES FIXTURES_REQUIRED ${fixture} LABELS "e2e")
endfunction()
lasercam_e2e_checks(e2e_calibration_room calibration-room log_calibration_room 0)
lasercam_e2e_checks(e2e_corridor_loop corridor-loop log_corridor_loop 0)
lasercam_e2e_checks(e2e_faults faults log_faults 1)

lasercam_add_gtest(test_rig_agrees SOURCES test_rig_agrees.cpp LIBS lasercam::common LABELS e2e)
