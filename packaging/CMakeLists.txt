# Debian packages, made by CPack from the install rules' components (docs/robot-guide.md):
#   lasercamd  component lasercamd: /usr/sbin/lasercamd, the logger wrapper, both units, the
#              sysusers.d and tmpfiles.d entries, /etc/lasercam/lasercamd.toml (a conffile),
#              maintainer scripts of lasercamd/ (they enable nothing).
#   lasercam   component lasercam: the workstation tool, the simulator, its scenes and the
#              daemon's configuration for it (/usr/share/lasercam).
# Both install to /usr whatever prefix the tree was configured with (CPack installs with
# DESTDIR and prefix /usr; the units' paths are rewritten at install time). Runtime Depends
# come from dpkg-shlibdeps. `cmake --build BUILD --target package` (or `cpack` in BUILD)
# writes lasercamd_VERSION_ARCH.deb and lasercam_VERSION_ARCH.deb into BUILD;
# `cmake --workflow --preset package` configures a tree for it, builds and packages.
set(LASERCAM_DEB_MAINTAINER "lasercam maintainers <maintainers@users.noreply.lasercam.example>"
    CACHE STRING "Maintainer field of the Debian packages")
set(home "https://github.com/lasercam/lasercam")

# changelog: Debian's format; its latest entry must be this version (lintian checks it too).
file(STRINGS changelog head LIMIT_COUNT 1)
if(NOT head MATCHES "^lasercam \\(${PROJECT_VERSION}\\) ")
  message(FATAL_ERROR "packaging/changelog: the latest entry is '${head}', but project() says "
                      "version ${PROJECT_VERSION}: add an entry for ${PROJECT_VERSION} at the top")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/changelog")

# gzip -9n: maximum compression, no name or time stamp in the header (lintian's rules).
function(lasercam_gzip in out)
  execute_process(COMMAND gzip -9nc "${in}" OUTPUT_FILE "${out}" RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "packaging: gzip -9n of ${in} failed (${rc})")
  endif()
endfunction()
set(changelog_gz "${CMAKE_CURRENT_BINARY_DIR}/changelog.gz")
lasercam_gzip("${CMAKE_CURRENT_SOURCE_DIR}/changelog" "${changelog_gz}")

# Manual pages (man/), with this version in their title line.
foreach(page lasercamd.8 lasercam.1 lasercam-sim.1)
  configure_file("man/${page}" "${CMAKE_CURRENT_BINARY_DIR}/man/${page}" @ONLY)
  lasercam_gzip("${CMAKE_CURRENT_BINARY_DIR}/man/${page}" "${CMAKE_CURRENT_BINARY_DIR}/man/${page}.gz")
endforeach()
if(TARGET lasercamd)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/man/lasercamd.8.gz" DESTINATION "${CMAKE_INSTALL_MANDIR}/man8"
          COMPONENT lasercamd)
endif()
if(TARGET lasercam)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/man/lasercam.1.gz" DESTINATION "${CMAKE_INSTALL_MANDIR}/man1"
          COMPONENT lasercam)
endif()
if(TARGET lasercam-sim)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/man/lasercam-sim.1.gz" DESTINATION "${CMAKE_INSTALL_MANDIR}/man1"
          COMPONENT lasercam)
endif()

set(components "")
if(TARGET lasercamd)
  list(APPEND components lasercamd)
endif()
if(TARGET lasercam OR TARGET lasercam-sim)
  list(APPEND components lasercam)
endif()
foreach(component ${components})
  install(FILES copyright "${changelog_gz}" DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/${component}"
          COMPONENT ${component})
endforeach()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME lasercam)
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_VENDOR "lasercam")
set(CPACK_PACKAGE_CONTACT "${LASERCAM_DEB_MAINTAINER}")
# Each component's description has its own summary as its first line. CPackDeb would put any
# summary but its default one in front of every component's description: keep its default.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${CMAKE_PROJECT_NAME} built using CMake")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_PREFIX /usr)
# DESTDIR staging: the absolute /etc/lasercam of install_units.cmake goes into the package,
# and the prefix seen at install time is /usr itself.
set(CPACK_SET_DESTDIR ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_COMPONENTS_ALL ${components})
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${LASERCAM_DEB_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "${home}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)

set(CPACK_DEBIAN_LASERCAMD_PACKAGE_NAME lasercamd)
set(CPACK_DEBIAN_LASERCAMD_PACKAGE_SECTION misc)
# systemd-sysusers for the user (postinst); lcm-logger for lasercam-logger.service.
set(CPACK_DEBIAN_LASERCAMD_PACKAGE_DEPENDS "systemd | systemd-standalone-sysusers, liblcm-bin")
set(CPACK_DEBIAN_LASERCAMD_PACKAGE_CONTROL_EXTRA
    "${CMAKE_CURRENT_SOURCE_DIR}/lasercamd/postinst" "${CMAKE_CURRENT_SOURCE_DIR}/lasercamd/prerm"
    "${CMAKE_CURRENT_SOURCE_DIR}/lasercamd/postrm" "${CMAKE_CURRENT_SOURCE_DIR}/lasercamd/conffiles")
set(CPACK_COMPONENT_LASERCAMD_DESCRIPTION
"acquisition daemon of a tilting SICK laser and a camera
lasercamd drives a SICK LMS 2xx laser scanner on a PowerCube tilt unit and a
V4L2 camera, puts their data on one clock and publishes scans, tilt readings,
images and sweeps over LCM for lcm-logger.

The package holds the daemon, the systemd units lasercamd.service and
lasercam-logger.service (lcm-logger into bounded files under
/var/lib/lasercam/logs), the system user lasercam and its folders, and the
configuration /etc/lasercam/lasercamd.toml. It enables and starts no unit.")

set(CPACK_DEBIAN_LASERCAM_PACKAGE_NAME lasercam)
set(CPACK_COMPONENT_LASERCAM_DESCRIPTION
"calibrated, coloured 3D maps from a tilting laser and a camera
lasercam reads the logs of lasercamd: it calibrates the camera against the
laser with reflective targets, colours the laser points, registers the sweeps
into a map and writes clouds, trajectories and an HTML report.

The package also holds lasercam-sim, the robot without hardware (SICK and
PowerCube emulators and a camera, driven by a scene, with ground truth), and
its scenes in /usr/share/lasercam.")

# package_source: the checkout without build trees, the venv or git's data.
set(CPACK_SOURCE_GENERATOR TXZ)
set(CPACK_SOURCE_IGNORE_FILES "/build/" "/\\\\.git/" "/\\\\.venv/" "/out/")

include(CPack)

if(LASERCAM_BUILD_TESTS)
  add_test(NAME packaging_deb
    COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/test_packages.sh" "${PROJECT_BINARY_DIR}"
            "${CMAKE_CURRENT_BINARY_DIR}/test" ${components})
  set_tests_properties(packaging_deb PROPERTIES SKIP_RETURN_CODE 77 LABELS "packaging" TIMEOUT 300)
endif()
