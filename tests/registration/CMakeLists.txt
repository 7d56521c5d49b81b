lasercam_add_gtest(test_registration SOURCES test_registration.cpp
                   LIBS lasercam::ws_registration LABELS registration)
lasercam_add_gtest(test_icp_target SOURCES test_icp_target.cpp
                   LIBS lasercam::ws_registration LABELS registration)
# It checks the private voxel_key.hpp too.
target_include_directories(test_icp_target PRIVATE ${PROJECT_SOURCE_DIR}/workstation/src)
lasercam_add_gtest(test_mapping SOURCES test_mapping.cpp
                   LIBS lasercam::ws_registration LABELS registration)
lasercam_add_gtest(test_visibility SOURCES test_visibility.cpp
                   LIBS lasercam::ws_registration LABELS registration)
lasercam_add_gtest(test_rig_calibration SOURCES test_rig_calibration.cpp
                   LIBS lasercam::ws_registration LABELS registration)
# The rig calibration's residual: its closed-form Jacobian against autodiff (the private
# registration/rig_cost.hpp).
lasercam_add_gtest(test_rig_cost SOURCES test_rig_cost.cpp
                   LIBS lasercam::ws_registration LABELS registration)
target_include_directories(test_rig_cost PRIVATE ${PROJECT_SOURCE_DIR}/workstation/src)

# The corridor-loop scene through the real chain (tests/e2e fixture log_corridor_loop): poses
# against the truth, the map against the scene's surfaces, and `lasercam map`.
if(TARGET lasercam_sim AND TARGET lasercam)
  add_executable(test_corridor_loop test_corridor_loop.cpp)
  target_link_libraries(test_corridor_loop PRIVATE lasercam::ws_registration lasercam::sim
                        GTest::gtest_main lasercam::warnings)
  target_compile_definitions(test_corridor_loop PRIVATE
    LASERCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LASERCAM_BINARY_DIR="${PROJECT_BINARY_DIR}"
    LASERCAM_EXE="$<TARGET_FILE:lasercam>")
  lasercam_discover_gtests(test_corridor_loop LABELS registration e2e
                           PROPERTIES FIXTURES_REQUIRED log_corridor_loop)
endif()

# The corridor-loop scene under eight noise seeds, recorded offline by each case (seconds):
# planes and planes+icp against the truth on every one (docs/registration.md).
if(TARGET lasercam-sim)
  add_executable(test_corridor_seeds test_corridor_seeds.cpp)
  target_link_libraries(test_corridor_seeds PRIVATE lasercam::ws_registration GTest::gtest_main
                        lasercam::warnings)
  target_compile_definitions(test_corridor_seeds PRIVATE
    LASERCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LASERCAM_BINARY_DIR="${PROJECT_BINARY_DIR}"
    LASERCAM_SIM="$<TARGET_FILE:lasercam-sim>")
  gtest_discover_tests(test_corridor_seeds DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "registration")
endif()

# Label `long`: the simulator-driven tests that take minutes (the mapping scenes' fixture and
# cases, calibrate-rig on simulated logs), left out of the sanitizer stage (scripts/test).

# The mapping scenes (repeated hall, long corridor, loop, floor): the map graph against their
# truth, on logs from the simulator's offline recorder. Issue 15's aims on them are not all met
# yet (docs/registration.md, "Maps of new buildings"), so the whole set is an evaluation run by
# hand (the cases that meet them are ctest cases below):
#   tests/registration/record_scenes.sh . build/release/sim/lasercam-sim build/release/offline \
#       repeated-hall long-corridor loop floor
#   build/release/tests/registration/eval_mapping_scenes
if(TARGET lasercam-sim)
  add_executable(eval_mapping_scenes test_mapping_scenes.cpp)
  target_link_libraries(eval_mapping_scenes PRIVATE lasercam::ws_registration GTest::gtest_main
                        lasercam::warnings)
  target_compile_definitions(eval_mapping_scenes PRIVATE LASERCAM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # The cases that meet their aims run in ctest too, on scenes the fixture records (about 10 s
  # each): the hall and the loop without odometry, and the loop with the planes in the ICP
  # (RegistrationOptions::plane_terms), whose window pair 16->19 came out verified on an alias
  # before window edges had to see the sequential choice they overrule ("unconfirmed").
  add_test(NAME record_mapping_scenes
           COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/record_scenes.sh" "${PROJECT_SOURCE_DIR}"
                   "$<TARGET_FILE:lasercam-sim>" "${PROJECT_BINARY_DIR}/offline" repeated-hall loop)
  set_tests_properties(record_mapping_scenes PROPERTIES FIXTURES_SETUP mapping_scenes
                       LABELS "registration;long")
  foreach(scene repeated_hall loop)
    add_test(NAME MappingScene.NoSilentFailure/${scene}
             COMMAND eval_mapping_scenes
                     --gtest_filter=Scenes/MappingScene.WithoutOdometryNoSilentFailureAndAteWithin5cm/${scene})
    set_tests_properties(MappingScene.NoSilentFailure/${scene} PROPERTIES
      FIXTURES_REQUIRED mapping_scenes LABELS "registration;long" SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  endforeach()
  # With 2 % odometry every pair right (issue 15), on the same two logs: the hall passes
  # since an odometry prior resolves within the gate that lets it choose (6 degrees of
  # freedom: a right prior lies beyond 3 sigmas in 17 % of pairs; the hall's pair 3->4 sat at
  # 3.02 with its alias at 72).
  foreach(scene repeated_hall loop)
    add_test(NAME MappingScene.EveryPairRightWithOdometry/${scene}
             COMMAND eval_mapping_scenes --gtest_filter=Scenes/MappingSceneWithOdometry.EveryPairRight/${scene})
    set_tests_properties(MappingScene.EveryPairRightWithOdometry/${scene} PROPERTIES
      FIXTURES_REQUIRED mapping_scenes LABELS "registration;long" SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  endforeach()
  add_test(NAME MappingScene.NoSilentFailureWithPlaneTerms/loop
           COMMAND eval_mapping_scenes
                   --gtest_filter=Scenes/MappingScene.WithoutOdometryNoSilentFailureAndAteWithin5cm/loop)
  set_tests_properties(MappingScene.NoSilentFailureWithPlaneTerms/loop PROPERTIES
    ENVIRONMENT "LASERCAM_EVAL_PLANE_TERMS=1" FIXTURES_REQUIRED mapping_scenes LABELS "registration;long"
    SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()

# One pair of a simulated log against the truth, by each method (run by hand, for tracing):
#   build/release/tests/registration/eval_pair DIR FROM TO [--prior] [--cell M] ...
add_executable(eval_pair eval_pair.cpp)
target_link_libraries(eval_pair PRIVATE lasercam::ws_registration lasercam::warnings)

# calibrate-rig on a simulated log with the shipped robot's errors, against the truth.
if(TARGET lasercam-sim AND TARGET lasercam)
  add_executable(test_rig_calibration_sim test_rig_calibration_sim.cpp)
  target_link_libraries(test_rig_calibration_sim PRIVATE lasercam::ws_registration GTest::gtest_main
                        lasercam::warnings)
  target_include_directories(test_rig_calibration_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(test_rig_calibration_sim PRIVATE
    LASERCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LASERCAM_BINARY_DIR="${PROJECT_BINARY_DIR}"
    LASERCAM_EXE="$<TARGET_FILE:lasercam>" LASERCAM_SIM="$<TARGET_FILE:lasercam-sim>")
  lasercam_discover_gtests(test_rig_calibration_sim LABELS registration long)
endif()
