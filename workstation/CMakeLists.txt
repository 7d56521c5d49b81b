# lasercam, the workstation tool. One folder, one public target (lasercam::workstation),
# built from one static library per stage so that a stage's heavy headers (PCL, OpenCV)
# stay in its own few translation units:
#   src/core          logs, sweeps, clouds, images and their files, calibration and camera
#                     files (the *_io.cpp: the I/O edge), the parallel loop
#   src/calib         calibration (paper's homography, 6-DoF PnP), intrinsics
#   src/colour        occlusion-aware colouring, colour fusion
#   src/registration  planar patches, plane-based egomotion, ICP, mapping
#   src/report        renders and the HTML report
#   src/session       what the commands share: a log with its rig and sweeps, decoded images,
#                     colour with a calibration, a log's summary (lasercam/ws/session.hpp)
set(ws_stage_deps_core "")
set(ws_stages "")
foreach(stage core calib colour registration report session)
  file(GLOB_RECURSE stage_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/${stage}/*.cpp")
  if(NOT stage_sources)
    continue()
  endif()
  set(target lasercam_ws_${stage})
  add_library(${target} STATIC ${stage_sources})
  add_library(lasercam::ws_${stage} ALIAS ${target})
  target_include_directories(${target} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                       PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
  target_link_libraries(${target} PUBLIC lasercam::common lasercam::lcmtypes Eigen3::Eigen
                                  PRIVATE lasercam::warnings)
  # The session layer includes neither PCL nor OpenCV: what it needs of them comes with the
  # stages it links.
  if(NOT stage STREQUAL "session")
    target_include_directories(${target} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(${target} PUBLIC ${PCL_LIBRARIES} ${OpenCV_LIBS} Threads::Threads)
  endif()
  if(NOT stage STREQUAL "core")
    target_link_libraries(${target} PUBLIC lasercam_ws_core)
  endif()
  list(APPEND ws_stages ${target})
endforeach()
# Ceres only where the pose graph is solved (one translation unit includes it).
if(TARGET lasercam_ws_registration)
  target_link_libraries(lasercam_ws_registration PRIVATE Ceres::ceres)
endif()
# Stages that use other stages (mapping uses colouring; the report uses everything).
if(TARGET lasercam_ws_registration AND TARGET lasercam_ws_colour)
  target_link_libraries(lasercam_ws_registration PUBLIC lasercam_ws_colour)
endif()
if(TARGET lasercam_ws_report)
  foreach(dep calib colour registration)
    if(TARGET lasercam_ws_${dep})
      target_link_libraries(lasercam_ws_report PUBLIC lasercam_ws_${dep})
    endif()
  endforeach()
endif()

# The session layer sits on the stages it opens logs and colours with (core, above, and
# colour, whose types are in its interface); calibrating is not its business.
if(TARGET lasercam_ws_session)
  target_link_libraries(lasercam_ws_session PUBLIC lasercam_ws_colour)
endif()

add_library(lasercam_workstation INTERFACE)
add_library(lasercam::workstation ALIAS lasercam_workstation)
target_link_libraries(lasercam_workstation INTERFACE ${ws_stages})

# The command-line tool: one file per command, each registering itself (app/commands.hpp).
file(GLOB app_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp")
add_executable(lasercam ${app_sources})
target_include_directories(lasercam PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/app"
                                            "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(lasercam PRIVATE lasercam::workstation CLI11::CLI11 lasercam::warnings)
install(TARGETS lasercam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT lasercam)
