# The daemon's V4L2 backend and JPEG encoder: host unit tests, and the VM test (issue 10)
# that runs the same code against Linux's vivid driver inside qemu.

lasercam_add_gtest(test_v4l2_host
  SOURCES test_v4l2_host.cpp
  LIBS lasercam::daemon)

# The program run inside the VM: plain main (no gtest), prints CHECK lines and a verdict.
add_executable(lasercam_v4l2_vm_test vm_test.cpp)
target_link_libraries(lasercam_v4l2_vm_test PRIVATE lasercam::daemon lasercam::warnings)

add_test(NAME v4l2_vivid_vm
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_vm_test.sh"
    --work "${CMAKE_CURRENT_BINARY_DIR}/vm"
    --timeout 55
    --program "$<TARGET_FILE:lasercam_v4l2_vm_test>"
    --phase "n_devs=1 node_types=0x1|lasercam_v4l2_vm_test capture /dev/video0"
    --phase "n_devs=1 node_types=0x100|lasercam_v4l2_vm_test not-capture /dev/video0")
set_tests_properties(v4l2_vivid_vm PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 60
  LABELS "vm;v4l2"
  RUN_SERIAL TRUE)
