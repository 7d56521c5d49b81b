#!/usr/bin/env bash
# Records the mapping scenes with the simulator's offline recorder (no real time), once per
# test run, for the map-graph tests: BINARY_DIR/offline/SCENE/{lasercam.lcmlog,truth/}.
#   record_scenes.sh SOURCE_DIR LASERCAM_SIM OUT_DIR SCENE...
# The tilt nods as the daemon's simulator config makes the real chain nod (40 deg/s^2).
set -euo pipefail
src="$1"; sim="$2"; out="$3"; shift 3
for scene in "$@"; do
  rm -rf "${out:?}/$scene"
  mkdir -p "$out/$scene"
  "$sim" record --scene "$src/sim/scenes/$scene.toml" --out "$out/$scene/lasercam.lcmlog" \
    --truth "$out/$scene/truth" --tilt-accel 40 --quiet
done
