#!/bin/bash
# pipeline_outputs: scripts/process on this test run's two real-chain logs, into OUT.
# OUT is emptied first. When either log is missing (its fixture skipped: no root, no ip(8),
# no lcm-logger ...), exits 77 (ctest SKIP) leaving only OUT/SKIPPED with the reason, which
# the tests of test_pipeline.cpp then report; they never look at an older report.
#   run_process.sh SOURCE_DIR BUILD_DIR OUT E2E_DIR
set -u
src=$1 build=$2 out=$3 e2e=$4
[ -n "$out" ] && [ "$out" != / ] || { echo "bad output folder '$out'"; exit 2; }
rm -rf "$out"
mkdir -p "$out" || exit 1
skip() { echo "SKIPPED: $*"; echo "$*" > "$out/SKIPPED"; exit 77; }
for scene in calibration-room corridor-loop; do
  fixture=log_${scene//-/_}
  if [ -f "$e2e/$scene/SKIPPED" ]; then
    skip "fixture $fixture skipped: $(cat "$e2e/$scene/SKIPPED")"
  fi
  [ -f "$e2e/$scene/lasercam.lcmlog" ] || skip "no log at $e2e/$scene/lasercam.lcmlog (fixture $fixture not run)"
done
exec "$src/scripts/process" "$build" "$out" \
  "$e2e/calibration-room/lasercam.lcmlog" "$e2e/calibration-room/truth" \
  "$e2e/corridor-loop/lasercam.lcmlog" "$e2e/corridor-loop/truth"
