# bench_capture_smoke: runs the capture benchmark briefly; fails unless it exits 0 AND prints
# its ratio line (a PASS_REGULAR_EXPRESSION alone would ignore the exit status).
#   cmake -DBENCH=path/to/lasercam_bench_capture -P smoke.cmake
execute_process(COMMAND "${BENCH}" --frames 10 RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc STREQUAL "0")
  message(FATAL_ERROR "lasercam_bench_capture exited with status ${rc}")
endif()
if(NOT out MATCHES "ratio encode/copy")
  message(FATAL_ERROR "lasercam_bench_capture printed no 'ratio encode/copy' line")
endif()
