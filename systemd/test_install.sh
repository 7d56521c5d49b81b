#!/bin/sh
# `cmake --install --component lasercamd` into a staging root (DESTDIR) puts the binary, both
# units (paths rewritten to the prefix), the logger script, sysusers/tmpfiles entries and the
# config in place.
#   test_install.sh BUILD_DIR STAGE_DIR
set -eu
build=$1 stage=$2
rm -rf "$stage"
DESTDIR="$stage" cmake --install "$build" --component lasercamd >/dev/null
prefix=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$build/CMakeCache.txt")
fail() { echo "FAIL: $*"; find "$stage" -type f; exit 1; }
for f in sbin/lasercamd lib/systemd/system/lasercamd.service lib/systemd/system/lasercam-logger.service \
         libexec/lasercam/lasercam-logger-run lib/sysusers.d/lasercam.conf lib/tmpfiles.d/lasercam.conf; do
  [ -e "$stage$prefix/$f" ] || fail "missing $prefix/$f"
done
grep -q "ExecStart=$prefix/sbin/lasercamd " "$stage$prefix/lib/systemd/system/lasercamd.service" ||
  fail "ExecStart not rewritten to the prefix"
cfg=$(find "$stage" -name lasercamd.toml | head -n 1)
[ -n "$cfg" ] || fail "no lasercamd.toml installed"
"$stage$prefix/sbin/lasercamd" --check-config "$cfg" || fail "installed config does not check"
echo "install: OK ($prefix)"
