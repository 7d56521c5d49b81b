# Benchmarks: each compares against a baseline run in the same process (or the same command)
# and reports ratios. One folder per subject; each folder is added once it exists.
find_package(benchmark QUIET)
file(GLOB bench_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir ${bench_dirs})
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()

# bench/figures' parser and table on captured benchmark output (runs no benchmark; seconds).
find_program(LASERCAM_PYTHON3 python3)
if(LASERCAM_PYTHON3)
  add_test(NAME bench_figures_table
           COMMAND ${LASERCAM_PYTHON3} -m unittest -v test_figures_table
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endif()
