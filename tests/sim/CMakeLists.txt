lasercam_add_gtest(test_camera_socket
  SOURCES test_camera_socket.cpp
  LIBS lasercam::common)
if(TARGET lasercam::sim)
  lasercam_add_gtest(test_sim
    SOURCES test_scene.cpp test_raycast.cpp test_motion.cpp test_emulators.cpp
    LIBS lasercam::sim)
  lasercam_add_gtest(test_sim_devices
    SOURCES test_sim_devices.cpp
    LIBS lasercam::sim)
  lasercam_add_gtest(test_sim_cli
    SOURCES test_sim_cli.cpp
    LIBS lasercam::common lasercam::lcmtypes PkgConfig::LCM)
  target_compile_definitions(test_sim_cli PRIVATE LASERCAM_SIM_EXE="$<TARGET_FILE:lasercam-sim>")
  add_dependencies(test_sim_cli lasercam-sim)
endif()
if(TARGET lasercam::sim AND OpenCV_FOUND)
  lasercam_add_gtest(test_sim_chessboard
    SOURCES test_chessboard.cpp
    LIBS lasercam::sim ${OpenCV_LIBS})
  target_include_directories(test_sim_chessboard SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
if(TARGET lasercam::sim AND OpenCV_FOUND)
  # The simulator's own beam geometry and common/'s against a hand-worked example; the rig
  # errors of [rig_error] (issue 16), recorded and read back, live camera stamps.
  lasercam_add_gtest(test_sim_rig
    SOURCES test_beam_geometry.cpp test_rig_errors.cpp
    LIBS lasercam::sim lasercam::lcmtypes PkgConfig::LCM ${OpenCV_LIBS})
  target_include_directories(test_sim_rig SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
if(TARGET lasercam::sim)
  # Every scene of sim/scenes/ parses and its poses stand in free space; the odometry model.
  lasercam_add_gtest(test_sim_scenes
    SOURCES test_scenes_all.cpp test_odometry.cpp
    LIBS lasercam::sim)
endif()
# The offline recorder, read back with lcm::LogFile and by the workstation's reader and sweep
# assembler (lasercam::ws_core, linked here only).
if(TARGET lasercam::sim AND TARGET lasercam::ws_core)
  lasercam_add_gtest(test_sim_record
    SOURCES test_record.cpp
    LIBS lasercam::sim lasercam::ws_core lasercam::lcmtypes PkgConfig::LCM)
endif()
# The generated scenes are what their generator writes (edit the script, then rerun it).
find_program(LASERCAM_PYTHON3 python3)
if(LASERCAM_PYTHON3)
  add_test(NAME SimScenes.GeneratedFilesMatchTheGenerator
           COMMAND ${LASERCAM_PYTHON3} ${PROJECT_SOURCE_DIR}/sim/scenes/gen/gen_scenes.py --check)
endif()
