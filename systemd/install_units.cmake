# Run at install time (install(CODE) in CMakeLists.txt), so that the paths in the units follow
# the prefix of this install, not the one the tree was configured with: `cmake --install
# --prefix /usr` and CPack (which installs with prefix /usr) give units that name /usr/sbin
# and /etc, a tree configured for /usr/local gives /usr/local/sbin and /usr/local/etc.
# In: LASERCAM_UNIT_SRC (folder of the units and of the example config),
#     LASERCAM_UNIT_TMP (a folder of the build tree for the rewritten units),
#     LASERCAM_UNITDIR, LASERCAM_SBINDIR, LASERCAM_LIBEXECDIR, LASERCAM_SYSCONFDIR (relative
#     to the prefix, or absolute), LASERCAM_EXAMPLE_CONFIG (file).
# file(INSTALL) puts $ENV{DESTDIR} in front of the absolute destinations itself.

# An absolute directory under the install prefix, as GNUInstallDirs computes it (its one
# special case that matters here: with prefix /usr the configuration goes to /etc).
function(lasercam_full_dir out rel)
  set(prefix "${CMAKE_INSTALL_PREFIX}")
  string(REGEX REPLACE "/+$" "" prefix "${prefix}")
  if(IS_ABSOLUTE "${rel}")
    set(dir "${rel}")
  elseif(rel STREQUAL "etc" AND prefix STREQUAL "/usr")
    set(dir "/etc")
  else()
    set(dir "${prefix}/${rel}")
  endif()
  set(${out} "${dir}" PARENT_SCOPE)
endfunction()

lasercam_full_dir(unitdir "${LASERCAM_UNITDIR}")
lasercam_full_dir(sbin "${LASERCAM_SBINDIR}")
lasercam_full_dir(libexec "${LASERCAM_LIBEXECDIR}")
lasercam_full_dir(etc "${LASERCAM_SYSCONFDIR}")
set(libexec "${libexec}/lasercam")
set(etc "${etc}/lasercam")

# A folder of its own for the rewritten units: two installs of one tree may run at once (the
# install test and the packaging test under ctest -j) with different prefixes.
string(RANDOM LENGTH 16 tag)
set(tmp "${LASERCAM_UNIT_TMP}/units-${tag}")
file(MAKE_DIRECTORY "${tmp}")
foreach(unit lasercamd.service lasercam-logger.service)
  file(READ "${LASERCAM_UNIT_SRC}/${unit}" text)
  string(REPLACE "/usr/sbin/lasercamd" "${sbin}/lasercamd" text "${text}")
  string(REPLACE "/usr/libexec/lasercam" "${libexec}" text "${text}")
  string(REPLACE "/etc/lasercam" "${etc}" text "${text}")
  file(WRITE "${tmp}/${unit}" "${text}")
endforeach()
file(INSTALL "${tmp}/lasercamd.service" "${tmp}/lasercam-logger.service" DESTINATION "${unitdir}"
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
file(REMOVE_RECURSE "${tmp}")

# The live configuration, only when there is none: an edited one is never overwritten.
if(NOT EXISTS "$ENV{DESTDIR}${etc}/lasercamd.toml")
  file(INSTALL "${LASERCAM_EXAMPLE_CONFIG}" DESTINATION "${etc}" RENAME lasercamd.toml
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
endif()
