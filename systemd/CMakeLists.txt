# systemd units for lasercamd and the LCM logger, the logger's free-disk-floor script, the
# sysusers/tmpfiles entries, and the example config: `cmake --install <build> --component
# lasercamd` puts them in place with paths rewritten to the install prefix.
set(LASERCAM_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING "systemd unit directory (relative to the prefix)")
set(unit_out "${CMAKE_CURRENT_BINARY_DIR}/install")
file(MAKE_DIRECTORY "${unit_out}")
set(sbin "${CMAKE_INSTALL_FULL_SBINDIR}")
set(libexec "${CMAKE_INSTALL_FULL_LIBEXECDIR}/lasercam")
set(etc "${CMAKE_INSTALL_FULL_SYSCONFDIR}/lasercam")
foreach(unit lasercamd.service lasercam-logger.service)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/${unit}" text)
  string(REPLACE "/usr/sbin/lasercamd" "${sbin}/lasercamd" text "${text}")
  string(REPLACE "/usr/libexec/lasercam" "${libexec}" text "${text}")
  string(REPLACE "/etc/lasercam" "${etc}" text "${text}")
  file(WRITE "${unit_out}/${unit}" "${text}")
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/lasercamd.service" "${CMAKE_CURRENT_SOURCE_DIR}/lasercam-logger.service")

install(FILES "${unit_out}/lasercamd.service" "${unit_out}/lasercam-logger.service"
        DESTINATION "${LASERCAM_SYSTEMD_UNITDIR}" COMPONENT lasercamd)
install(PROGRAMS lasercam-logger-run DESTINATION "${CMAKE_INSTALL_LIBEXECDIR}/lasercam" COMPONENT lasercamd)
install(FILES lasercam.sysusers.conf DESTINATION "lib/sysusers.d" RENAME lasercam.conf COMPONENT lasercamd)
install(FILES lasercam.tmpfiles.conf DESTINATION "lib/tmpfiles.d" RENAME lasercam.conf COMPONENT lasercamd)
install(FILES "${PROJECT_SOURCE_DIR}/daemon/lasercamd.example.toml"
        DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/lasercam" COMPONENT lasercamd)
# The live config is installed only when there is none (never overwrites an edited one).
install(CODE "
  set(cfg \"\$ENV{DESTDIR}${etc}/lasercamd.toml\")
  if(NOT EXISTS \"\${cfg}\")
    file(INSTALL \"${PROJECT_SOURCE_DIR}/daemon/lasercamd.example.toml\" DESTINATION \"\$ENV{DESTDIR}${etc}\"
         RENAME lasercamd.toml)
  endif()" COMPONENT lasercamd)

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
