# LCM message types, generated with lcm-gen at build time into a header-only target.
file(GLOB LASERCAM_LCM_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.lcm")
set(LASERCAM_LCM_TYPES "")
foreach(lcm_file ${LASERCAM_LCM_FILES})
  get_filename_component(type_name "${lcm_file}" NAME_WE)
  list(APPEND LASERCAM_LCM_TYPES ${type_name})
endforeach()

set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/include")
set(gen_headers "")
foreach(type_name ${LASERCAM_LCM_TYPES})
  list(APPEND gen_headers "${gen_dir}/lasercam/${type_name}.hpp")
endforeach()
add_custom_command(
  OUTPUT ${gen_headers}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath "${gen_dir}" ${LASERCAM_LCM_FILES}
  DEPENDS ${LASERCAM_LCM_FILES}
  COMMENT "lcm-gen: lasercam message types"
  VERBATIM)
add_custom_target(lasercam_lcmtypes_gen DEPENDS ${gen_headers})

add_library(lasercam_lcmtypes INTERFACE)
add_library(lasercam::lcmtypes ALIAS lasercam_lcmtypes)
add_dependencies(lasercam_lcmtypes lasercam_lcmtypes_gen)
target_include_directories(lasercam_lcmtypes SYSTEM INTERFACE "${gen_dir}")
target_link_libraries(lasercam_lcmtypes INTERFACE PkgConfig::LCM)

# The same types for LCM's own tools and for scripts (docs/robot-guide.md, "LCM's own tools").
#
# Python: the package `lasercam` (one module per type) in build/<preset>/lcmtypes/python/,
# installed to <prefix>/share/lasercam/python/ (put that folder on PYTHONPATH). It needs
# nothing but lcm-gen; reading logs with it needs the Python `lcm` module (pinned in the
# project's .venv, scripts/setup).
set(LASERCAM_LCMTYPES_PYTHON_DIR "${CMAKE_CURRENT_BINARY_DIR}/python" CACHE INTERNAL
    "Folder holding the generated Python package lasercam")
set(py_out "${LASERCAM_LCMTYPES_PYTHON_DIR}/lasercam")
set(py_files "${py_out}/__init__.py")
foreach(type_name ${LASERCAM_LCM_TYPES})
  list(APPEND py_files "${py_out}/${type_name}.py")
endforeach()
# lcm-gen adds to an existing __init__.py rather than writing it anew: start from nothing,
# so that a removed type does not linger.
add_custom_command(
  OUTPUT ${py_files}
  COMMAND ${CMAKE_COMMAND} -E rm -rf "${py_out}"
  COMMAND ${LCM_GEN} --python --ppath "${LASERCAM_LCMTYPES_PYTHON_DIR}" ${LASERCAM_LCM_FILES}
  DEPENDS ${LASERCAM_LCM_FILES}
  COMMENT "lcm-gen --python: lasercam message types"
  VERBATIM)
add_custom_target(lasercam_lcmtypes_python ALL DEPENDS ${py_files})
install(FILES ${py_files} DESTINATION "${CMAKE_INSTALL_DATADIR}/lasercam/python/lasercam"
        COMPONENT lcmtypes)

# Java: lasercam_lcmtypes.jar (classes lasercam.<type>), compiled against LCM's lcm.jar
# (Debian: liblcm-java) and installed to <prefix>/share/java/. lcm-spy finds the types in the
# jars of CLASSPATH by their fingerprints. Without a JDK or lcm.jar the jar is not built and
# the tests that need it fail, saying what is missing (tests/lcmtypes/CMakeLists.txt); turn
# the option off to leave the jar and those tests out on purpose.
option(LASERCAM_LCMTYPES_JAVA "Build lasercam_lcmtypes.jar for lcm-spy (a JDK and liblcm-java)" ON)
set(LASERCAM_LCMTYPES_JAVA_MISSING "" CACHE INTERNAL "Why lasercam_lcmtypes.jar is not built")
if(NOT LASERCAM_LCMTYPES_JAVA)
  return()
endif()

find_package(Java 1.8 COMPONENTS Development)
# lcm.jar where lcm-java.pc says (liblcm-java ships it), else the usual folders.
pkg_get_variable(lcm_java_classpath lcm-java classpath)
set(lcm_java_dir "")
if(lcm_java_classpath)
  get_filename_component(lcm_java_dir "${lcm_java_classpath}" DIRECTORY)
endif()
find_file(LASERCAM_LCM_JAR lcm.jar
  HINTS ${lcm_java_dir}
  PATHS /usr/share/java /usr/local/share/java
  DOC "LCM's Java library (Debian: liblcm-java)")

set(missing "")
if(NOT Java_JAVAC_EXECUTABLE OR NOT Java_JAR_EXECUTABLE)
  list(APPEND missing "javac and jar (Debian: default-jdk-headless)")
endif()
if(NOT LASERCAM_LCM_JAR)
  list(APPEND missing "lcm.jar (Debian: liblcm-java)")
endif()
if(missing)
  list(JOIN missing ", " missing)
  set(LASERCAM_LCMTYPES_JAVA_MISSING "no ${missing}: run scripts/setup" CACHE INTERNAL "" FORCE)
  message(WARNING "lasercam: lasercam_lcmtypes.jar is not built (${LASERCAM_LCMTYPES_JAVA_MISSING}); "
                  "its tests will fail. -DLASERCAM_LCMTYPES_JAVA=OFF leaves them out.")
  return()
endif()

include(UseJava)
set(java_out "${CMAKE_CURRENT_BINARY_DIR}/java")
set(java_files "")
foreach(type_name ${LASERCAM_LCM_TYPES})
  list(APPEND java_files "${java_out}/lasercam/${type_name}.java")
endforeach()
add_custom_command(
  OUTPUT ${java_files}
  COMMAND ${CMAKE_COMMAND} -E rm -rf "${java_out}"
  COMMAND ${LCM_GEN} --java --jpath "${java_out}" ${LASERCAM_LCM_FILES}
  DEPENDS ${LASERCAM_LCM_FILES}
  COMMENT "lcm-gen --java: lasercam message types"
  VERBATIM)
add_jar(lasercam_lcmtypes_java
  SOURCES ${java_files}
  INCLUDE_JARS "${LASERCAM_LCM_JAR}"
  OUTPUT_NAME lasercam_lcmtypes)
install_jar(lasercam_lcmtypes_java DESTINATION "${CMAKE_INSTALL_DATADIR}/java" COMPONENT lcmtypes)
message(STATUS "lasercam: lasercam_lcmtypes.jar for lcm-spy (against ${LASERCAM_LCM_JAR})")
