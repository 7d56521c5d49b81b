include(GoogleTest)


# lasercam_add_gtest(NAME SOURCES a.cpp ... LIBS lib ... [LABELS l ...])
function(lasercam_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock
                                        lasercam::warnings)
  target_compile_definitions(${name} PRIVATE
    LASERCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    LASERCAM_BINARY_DIR="${PROJECT_BINARY_DIR}"
    LASERCAM_SHARED_DATA_DIR="${LASERCAM_SHARED_DATA_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

# One folder of tests per module; each folder is added once it exists.
file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir ${test_dirs})
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()
