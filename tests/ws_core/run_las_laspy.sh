#!/usr/bin/env bash
# Runs las_laspy.py with the project venv's Python on the real chain's calibration-room log.
#   run_las_laspy.sh SOURCE_DIR TOOL SCENE_DIR OUT_DIR
# Exit 77 (ctest SKIP, with the reason) only when the log fixture itself skipped; a missing
# venv or laspy is a FAILURE (scripts/setup makes the venv; scripts/test runs it first).
set -uo pipefail
src=$1 tool=$2 scene=$3 out=$4
if [ -f "$scene/SKIPPED" ]; then
  echo "SKIPPED: fixture log_calibration_room skipped: $(cat "$scene/SKIPPED")"
  exit 77
fi
log=$scene/lasercam.lcmlog
[ -f "$log" ] || { echo "FAILED: no $log (the log_calibration_room fixture did not record it)"; exit 1; }
python=$src/.venv/bin/python
if [ ! -x "$python" ]; then
  echo "FAILED: no $python: run scripts/setup (it makes .venv with laspy, pinned in" \
       "bench/registration/peers/requirements.txt)"
  exit 1
fi
if ! "$python" -c 'import laspy, numpy' 2>/dev/null; then
  echo "FAILED: $python cannot import laspy and numpy: rerun scripts/setup"
  exit 1
fi
rm -rf "$out"
exec "$python" "$src/tests/ws_core/las_laspy.py" --tool "$tool" --log "$log" \
  --calib "$scene/truth/rig.yaml" --out "$out"
