# Pure code both sides share: clock, transforms, value-or-error, config, protocol codecs.
file(GLOB LASERCAM_COMMON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(lasercam_common STATIC ${LASERCAM_COMMON_SOURCES})
add_library(lasercam::common ALIAS lasercam_common)
target_include_directories(lasercam_common PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(lasercam_common
  PUBLIC Eigen3::Eigen tl::expected
  PRIVATE PkgConfig::TOMLPP lasercam::warnings)
set_target_properties(lasercam_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
