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
  lasercam_discover_gtests(${name} LABELS ${ARG_LABELS})
endfunction()

# gtest_discover_tests for `target`, with LABELS (a list) and other PROPERTIES (single values)
# on every test it finds. CMake 3.25's gtest_discover_tests flattens a list given in its
# PROPERTIES, so "registration;e2e" became LABELS registration plus a stray property "e2e" and
# `ctest -LE e2e` ran those tests anyway. The labels are set instead by a script that CTest
# includes after the discovered list.
#   lasercam_discover_gtests(target [LABELS l...] [PREFIX p] [PROPERTIES name value ...])
function(lasercam_discover_gtests target)
  cmake_parse_arguments(ARG "" "PREFIX" "LABELS;PROPERTIES" ${ARGN})
  set(prefix_args)
  if(ARG_PREFIX)
    set(prefix_args TEST_PREFIX "${ARG_PREFIX}")
  endif()
  set(property_args)
  if(ARG_PROPERTIES)
    set(property_args PROPERTIES ${ARG_PROPERTIES})
  endif()
  gtest_discover_tests(${target} ${prefix_args} DISCOVERY_TIMEOUT 60 TEST_LIST ${target}_TESTS
                       ${property_args})
  if(ARG_LABELS)
    set(script "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
    string(JOIN ";" labels ${ARG_LABELS})
    file(WRITE "${script}"
         "foreach(t IN LISTS ${target}_TESTS)\n"
         "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\")\n"
         "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
  endif()
endfunction()

# One folder of tests per module; each folder is added once it exists.
file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir ${test_dirs})
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()
