# Benchmarks: each compares against a baseline run in the same process (or the same command)
# and reports ratios. One folder per subject; each folder is added once it exists.
find_package(benchmark QUIET)
file(GLOB bench_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir ${bench_dirs})
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()
