# systemd units for lasercamd and the LCM logger, the logger's free-disk-floor script, the
# sysusers/tmpfiles entries, and the example config: `cmake --install <build> --component
# lasercamd` puts them in place with the units' paths rewritten to the prefix of that install
# (install_units.cmake, at install time, so that `--prefix` and CPack's /usr are followed).
# The Debian package of the same files: packaging/.
set(LASERCAM_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING "systemd unit directory (relative to the prefix)")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/install_units.cmake")
install(CODE "
  set(LASERCAM_UNIT_SRC \"${CMAKE_CURRENT_SOURCE_DIR}\")
  set(LASERCAM_UNIT_TMP \"${CMAKE_CURRENT_BINARY_DIR}\")
  set(LASERCAM_UNITDIR \"${LASERCAM_SYSTEMD_UNITDIR}\")
  set(LASERCAM_SBINDIR \"${CMAKE_INSTALL_SBINDIR}\")
  set(LASERCAM_LIBEXECDIR \"${CMAKE_INSTALL_LIBEXECDIR}\")
  set(LASERCAM_SYSCONFDIR \"${CMAKE_INSTALL_SYSCONFDIR}\")
  set(LASERCAM_EXAMPLE_CONFIG \"${PROJECT_SOURCE_DIR}/daemon/lasercamd.example.toml\")
  include(\"${CMAKE_CURRENT_SOURCE_DIR}/install_units.cmake\")" COMPONENT lasercamd)
install(PROGRAMS lasercam-logger-run DESTINATION "${CMAKE_INSTALL_LIBEXECDIR}/lasercam" COMPONENT lasercamd)
install(FILES lasercam.sysusers.conf DESTINATION "lib/sysusers.d" RENAME lasercam.conf COMPONENT lasercamd)
install(FILES lasercam.tmpfiles.conf DESTINATION "lib/tmpfiles.d" RENAME lasercam.conf COMPONENT lasercamd)
install(FILES "${PROJECT_SOURCE_DIR}/daemon/lasercamd.example.toml"
        DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/lasercamd" COMPONENT lasercamd)

if(LASERCAM_BUILD_TESTS)
  add_test(NAME systemd_units_verify
    COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/verify_units.sh" "${CMAKE_CURRENT_SOURCE_DIR}"
            "$<TARGET_FILE:lasercamd>" "${CMAKE_CURRENT_BINARY_DIR}/verify")
  add_test(NAME systemd_logger_prune
    COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/test_logger_prune.sh" "${CMAKE_CURRENT_SOURCE_DIR}/lasercam-logger-run"
            "${CMAKE_CURRENT_BINARY_DIR}/prune")
  add_test(NAME lasercamd_install
    COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh" "${PROJECT_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/stage")
  set_tests_properties(systemd_units_verify systemd_logger_prune lasercamd_install PROPERTIES
    SKIP_RETURN_CODE 77 LABELS "systemd" TIMEOUT 120)
endif()
