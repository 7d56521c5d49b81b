# libFuzzer targets for the workstation's file readers: PLY, PCD (one corpus per encoding:
# ascii, binary, binary_compressed) and calibration YAML. Built and run by the fuzz preset
# only (docs/fuzzing.md).
include("${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz.cmake")
if(NOT TARGET lasercam_ws_core OR NOT LASERCAM_FUZZ)
  return()
endif()
set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")

foreach(format pcd ply)
  string(TOUPPER "${format}" upper)
  lasercam_add_fuzz(fuzz_${format} SOURCES fuzz_cloud.cpp LIBS lasercam::ws_core
                    DEFINES LASERCAM_FUZZ_${upper})
  target_include_directories(fuzz_${format} PRIVATE "${PROJECT_SOURCE_DIR}/tests/fuzz")
endforeach()
foreach(encoding ascii binary binary_compressed)
  lasercam_fuzz_test(fuzz_pcd_${encoding} BINARY fuzz_pcd CORPUS "${corpus}/pcd_${encoding}"
                     ARGS -max_len=65536 LABELS ws_core)
endforeach()
lasercam_fuzz_test(fuzz_ply BINARY fuzz_ply CORPUS "${corpus}/ply" ARGS -max_len=65536
                   LABELS ws_core)

lasercam_add_fuzz(fuzz_calibration SOURCES fuzz_calibration.cpp LIBS lasercam::ws_core)
target_include_directories(fuzz_calibration PRIVATE "${PROJECT_SOURCE_DIR}/tests/fuzz")
lasercam_fuzz_test(fuzz_calibration BINARY fuzz_calibration CORPUS "${corpus}/calibration"
                   ARGS -max_len=16384 LABELS ws_core)
