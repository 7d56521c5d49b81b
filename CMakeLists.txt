cmake_minimum_required(VERSION 3.25)
project(lasercam VERSION 0.1.0 DESCRIPTION "Tilting-laser and camera 3D colour mapping"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(LASERCAM_BUILD_TESTS "Build the tests" ON)
option(LASERCAM_BUILD_BENCH "Build the benchmarks" ON)
option(LASERCAM_BUILD_WORKSTATION "Build the workstation tool (needs OpenCV and PCL)" ON)
option(LASERCAM_SANITIZE "Build with ASan and UBSan" OFF)
option(LASERCAM_FUZZ "Build the libFuzzer targets (clang; the fuzz preset, docs/fuzzing.md)" OFF)

# ccache when present: PCL and OpenCV translation units dominate rebuilds.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)

# Warnings for the project's own targets only (link lasercam::warnings), never for
# third-party headers, which are included as SYSTEM.
add_library(lasercam_warnings INTERFACE)
add_library(lasercam::warnings ALIAS lasercam_warnings)
target_compile_options(lasercam_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)

if(LASERCAM_SANITIZE)
  # -O1: ASan's own advice for usable speed. At -O0 the simulator-driven unit tests took
  # over 15 minutes each (docs/figures.md, "Sanitizers in CI"); -O1 keeps every check.
  # EIGEN_MALLOC_ALREADY_ALIGNED=1: under ASan Eigen switches to its own aligned allocator,
  # which stores an offset before each block, while Debian's static libceres.a (built
  # without ASan) carries template copies that use plain malloc. The linker keeps one copy
  # of each, so a matrix allocated by Ceres' copy was freed by ours: ASan reported a
  # heap-buffer-overflow in Eigen's handmade_aligned_free (calibrate_pnp's SVD). glibc's
  # malloc on x86-64 is 16-byte aligned, what Eigen needs here, and Eigen asserts it.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()
# Fuzzing: every library gets coverage instrumentation and the sanitizers; the fuzz targets
# (tests/fuzz/fuzz.cmake) add libFuzzer's main with -fsanitize=fuzzer. A UBSan report stops
# the run, so that libFuzzer counts it as a crash.
if(LASERCAM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LASERCAM_FUZZ needs clang (cmake --preset fuzz)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies, found once.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(tl-expected REQUIRED)
# lcm-gen of the same LCM as the library (.venv/bin has LCM 1.5.3's, for an activated venv).
find_program(LCM_GEN lcm-gen HINTS "${LCM_PREFIX}/bin" REQUIRED)
if(LASERCAM_BUILD_WORKSTATION)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d)
  find_package(PCL REQUIRED COMPONENTS common io kdtree search filters features registration
               segmentation sample_consensus)
  find_package(CLI11 REQUIRED)
  find_package(Ceres 2.1 REQUIRED)  # pose graphs and self-calibration
endif()
if(LASERCAM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()

# Real recorded data (../shared/data beside the checkout), read in place, never copied.
# A clone elsewhere finds it at the workplace's fixed location, or set it by hand.
set(LASERCAM_SHARED_DATA_DIR "" CACHE PATH "Folder of the shared real data (README.md inside)")
if(NOT LASERCAM_SHARED_DATA_DIR)
  foreach(candidate "${PROJECT_SOURCE_DIR}/../shared/data" "/work/shared/data")
    if(EXISTS "${candidate}/README.md")
      get_filename_component(LASERCAM_SHARED_DATA_DIR "${candidate}" ABSOLUTE)
      break()
    endif()
  endforeach()
endif()
if(NOT LASERCAM_SHARED_DATA_DIR)
  message(STATUS "lasercam: no shared real data found; tests that need it will be skipped")
endif()

# Folders: each holds one library target with a namespaced alias. The later ones are added
# as they land.
add_subdirectory(lcmtypes)
add_subdirectory(common)
foreach(dir daemon sim workstation)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    if(dir STREQUAL "workstation" AND NOT LASERCAM_BUILD_WORKSTATION)
      continue()
    endif()
    add_subdirectory(${dir})
  endif()
endforeach()
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/systemd/CMakeLists.txt")
  add_subdirectory(systemd)
endif()
# Last: CPack takes the install rules of every folder above (Debian packages).
add_subdirectory(packaging)
if(LASERCAM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LASERCAM_BUILD_BENCH AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
