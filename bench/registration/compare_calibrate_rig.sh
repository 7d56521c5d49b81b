#!/usr/bin/env bash
# Before/after of `lasercam calibrate-rig`: two builds' lasercam run alternately, ROUNDS
# times each, in one command (both see the same machine load), on the same logs. Prints each
# run's wall and CPU seconds, the rig the after build found and whether the before build's
# rig.toml is the same, so that a change meant to be faster can be seen to find the same rig.
#
#   bench/registration/compare_calibrate_rig.sh BEFORE_LASERCAM AFTER_LASERCAM ROUNDS LOG...
set -euo pipefail
if [ $# -lt 4 ]; then
  sed -n '2,7p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
before=$1 after=$2 rounds=$3
shift 3
for b in "$before" "$after"; do [ -x "$b" ] || { echo "compare_calibrate_rig.sh: no binary $b" >&2; exit 2; }; done
for log in "$@"; do [ -f "$log" ] || { echo "compare_calibrate_rig.sh: no log $log" >&2; exit 2; }; done
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
echo "date_utc: $(date -u '+%Y-%m-%d %H:%M:%S'); $(nproc) CPUs; load average at the start $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$rounds"); do
  for label in before after; do
    bin=$before
    [ "$label" = after ] && bin=$after
    /usr/bin/time -f '%e %U %S' -o "$scratch/time" "$bin" calibrate-rig "$@" --out "$scratch/$label.toml" \
      >/dev/null 2>"$scratch/$label.err" || { cat "$scratch/$label.err" >&2; exit 1; }
    read -r wall user sys <"$scratch/time"
    awk -v l="$label" -v r="$r" -v w="$wall" -v u="$user" -v s="$sys" 'BEGIN {printf "%s round %s: wall %s s, cpu %.2f s\n", l, r, w, u + s}'
  done
done
echo "-- rig found by after (the last round)"
grep -vE '^ *#|^ *$' "$scratch/after.toml"
if cmp -s "$scratch/before.toml" "$scratch/after.toml"; then
  echo "-- before found the same rig: its rig.toml is byte for byte the same"
else
  echo "-- before found a different rig (diff before after):"
  diff "$scratch/before.toml" "$scratch/after.toml" || true
fi
echo "load average at the end $(cut -d' ' -f1-3 /proc/loadavg)"
