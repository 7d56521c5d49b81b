# lasercamd: the acquisition daemon. Links LCM, libc/POSIX and libjpeg-turbo only
# (no PCL, no OpenCV). Everything but main.cpp goes into lasercam::daemon so that tests and
# benchmarks drive the same code.
file(GLOB daemon_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
list(FILTER daemon_sources EXCLUDE REGEX ".*/main\\.cpp$")
if(daemon_sources)
  add_library(lasercam_daemon STATIC ${daemon_sources})
else()
  add_library(lasercam_daemon INTERFACE)
endif()
add_library(lasercam::daemon ALIAS lasercam_daemon)
if(daemon_sources)
  target_include_directories(lasercam_daemon PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
  target_link_libraries(lasercam_daemon
    PUBLIC lasercam::common lasercam::lcmtypes PkgConfig::LCM PkgConfig::TURBOJPEG Threads::Threads
    PRIVATE lasercam::warnings)
else()
  target_include_directories(lasercam_daemon INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/src")
endif()

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp")
  add_executable(lasercamd src/main.cpp)
  target_link_libraries(lasercamd PRIVATE lasercam::daemon lasercam::warnings)
  install(TARGETS lasercamd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR} COMPONENT lasercamd)
endif()
