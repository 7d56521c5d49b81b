# libFuzzer targets for the protocol codecs: SICK framer and decoders, PowerCube decoder, the
# simulator camera socket's frame header and reader. Built and run by the fuzz preset only
# (cmake --preset fuzz; docs/fuzzing.md); in other presets this folder adds nothing.
include("${CMAKE_CURRENT_SOURCE_DIR}/fuzz.cmake")
set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")

lasercam_add_fuzz(fuzz_sick SOURCES fuzz_sick.cpp LIBS lasercam::common)
lasercam_fuzz_test(fuzz_sick BINARY fuzz_sick CORPUS "${corpus}/sick" LABELS protocols)

lasercam_add_fuzz(fuzz_powercube SOURCES fuzz_powercube.cpp LIBS lasercam::common)
lasercam_fuzz_test(fuzz_powercube BINARY fuzz_powercube CORPUS "${corpus}/powercube"
                   LABELS protocols)

lasercam_add_fuzz(fuzz_camera_socket SOURCES fuzz_camera_socket.cpp LIBS lasercam::common)
lasercam_fuzz_test(fuzz_camera_socket BINARY fuzz_camera_socket CORPUS "${corpus}/camera_socket"
                   LABELS protocols)
