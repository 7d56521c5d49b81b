# LCM message types, generated with lcm-gen at build time into a header-only target.
file(GLOB LASERCAM_LCM_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.lcm")
set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/include")
set(gen_headers "")
foreach(lcm_file ${LASERCAM_LCM_FILES})
  get_filename_component(type_name "${lcm_file}" NAME_WE)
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
