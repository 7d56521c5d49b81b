#!/bin/sh
# `cmake --install --component lasercamd` into a staging root (DESTDIR) puts the binary, both
# units (paths rewritten to the prefix), the logger script, sysusers/tmpfiles entries and the
# config in place, and leaves an edited config alone on a second install.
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
if [ "$prefix" = /usr ]; then etc=/etc/lasercam; else etc=$prefix/etc/lasercam; fi
grep -q -- "--config $etc/lasercamd.toml" "$stage$prefix/lib/systemd/system/lasercamd.service" ||
  fail "ExecStart's --config is not $etc/lasercamd.toml"
cfg=$stage$etc/lasercamd.toml
[ -f "$cfg" ] || fail "no $etc/lasercamd.toml installed (under DESTDIR exactly once)"
"$stage$prefix/sbin/lasercamd" --check-config "$cfg" || fail "installed config does not check"
# A second install keeps an edited configuration.
echo "# edited" >> "$cfg"
DESTDIR="$stage" cmake --install "$build" --component lasercamd >/dev/null
tail -n 1 "$cfg" | grep -q '^# edited$' || fail "a second install overwrote the edited $cfg"
echo "install: OK ($prefix)"
