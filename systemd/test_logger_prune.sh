#!/bin/sh
# The logger's free-disk floor: oldest logs go first, the one being written never.
#   test_logger_prune.sh LOGGER_RUN_SCRIPT WORK_DIR
set -eu
run=$1 dir=$2
rm -rf "$dir"; mkdir -p "$dir"
for i in 1 2 3 4 5; do
  echo "log $i" > "$dir/lasercam-2026010$i.lcmlog"
  touch -d "2026-01-0$i 12:00" "$dir/lasercam-2026010$i.lcmlog"
done
echo other > "$dir/notes.txt"
# 0 MB free, each deletion frees 100 MB, floor 250 MB: the three oldest go.
LASERCAM_FAKE_FREE_MB=0 LASERCAM_FAKE_FILE_MB=100 sh "$run" --prune "$dir" 250 2>/dev/null
left=$(ls "$dir" | tr '\n' ' ')
[ "$left" = "lasercam-20260104.lcmlog lasercam-20260105.lcmlog notes.txt " ] ||
  { echo "FAIL after the first prune: $left"; exit 1; }
# A floor that cannot be reached: everything but the newest goes, the newest stays.
LASERCAM_FAKE_FREE_MB=0 LASERCAM_FAKE_FILE_MB=0 sh "$run" --prune "$dir" 100000 2>/dev/null
left=$(ls "$dir" | tr '\n' ' ')
[ "$left" = "lasercam-20260105.lcmlog notes.txt " ] || { echo "FAIL: $left"; exit 1; }
# Enough space: nothing goes.
sh "$run" --prune "$dir" 0
[ -f "$dir/lasercam-20260105.lcmlog" ] || { echo "FAIL: newest deleted"; exit 1; }
echo "prune: OK"
