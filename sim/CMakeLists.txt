# lasercam-sim: the robot without hardware (scene, ray casting, device emulators, camera).
if(NOT OpenCV_FOUND)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
endif()

file(GLOB LASERCAM_SIM_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(lasercam_sim STATIC ${LASERCAM_SIM_SOURCES})
add_library(lasercam::sim ALIAS lasercam_sim)
target_include_directories(lasercam_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_include_directories(lasercam_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lasercam_sim
  PUBLIC lasercam::common Threads::Threads
  PRIVATE ${OpenCV_LIBS} lasercam::lcmtypes PkgConfig::LCM lasercam::warnings)

add_executable(lasercam-sim app/main.cpp)
target_link_libraries(lasercam-sim PRIVATE lasercam::sim lasercam::warnings)
# In the workstation's Debian package (component lasercam, packaging/), with the scenes and
# the daemon's configuration for the simulator.
install(TARGETS lasercam-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT lasercam)
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lasercam/scenes COMPONENT lasercam
        PATTERN gen EXCLUDE)
install(FILES lasercamd-sim.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/lasercam COMPONENT lasercam)
