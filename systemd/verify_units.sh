#!/bin/sh
# `systemd-analyze verify` on both units, with their paths pointed at this build (verify
# checks that the executables exist). SKIPPED without systemd-analyze.
#   verify_units.sh SYSTEMD_SRC_DIR LASERCAMD_BIN OUT_DIR
set -eu
src=$1 bin=$2 out=$3
command -v systemd-analyze >/dev/null 2>&1 || { echo "SKIPPED: no systemd-analyze"; exit 77; }
mkdir -p "$out"
sed "s|/usr/sbin/lasercamd|$bin|" "$src/lasercamd.service" > "$out/lasercamd.service"
sed "s|/usr/libexec/lasercam/lasercam-logger-run|$src/lasercam-logger-run|" \
  "$src/lasercam-logger.service" > "$out/lasercam-logger.service"
cd "$out"
systemd-analyze verify lasercamd.service lasercam-logger.service
echo "verify: OK"
systemd-analyze security --offline=yes ./lasercamd.service 2>/dev/null | tail -1 || true
