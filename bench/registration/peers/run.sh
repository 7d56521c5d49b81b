#!/usr/bin/env bash
# One run of the registration peers benchmark on one log: lasercam's map beside KISS-ICP and
# small_gicp, all on the sweeps of this log, all scored by peers.py against the truth.
#
#   bench/registration/peers/run.sh LOG TRUTH_DIR OUT_DIR [LASERCAM]
#
# LOG        an lcm-logger file (tests/e2e/run_chain.sh or lasercam-sim record writes one)
# TRUTH_DIR  the simulator's truth folder for that log (rig.yaml, poses.tum)
# OUT_DIR    written anew: sweeps/ (lasercam sweeps --frame base), map/ (lasercam map;
#            map-no-odometry/ too when the log's ODOMETRY was used, which the peers never get),
#            trajectories/ (each peer's TUM), peers.json, table.md, run.txt
# LASERCAM   the lasercam binary (default: build/release/workstation/lasercam of this tree)
#
# Exit status: 0 the table was made (a row that could not be scored, e.g. a map that placed
# one sweep, says so in the table); 1 a step failed (the message says which); 2 usage.
# `lasercam map` exiting 6 (poses flagged) is a result, not a failure: it is recorded.
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../../.." && pwd)
if [ $# -lt 3 ] || [ $# -gt 4 ]; then
  sed -n '4,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
log=$1 truth=$2 out=$3
lasercam=${4:-$root/build/release/workstation/lasercam}
python=$root/.venv/bin/python

fail() { echo "run.sh: $*" >&2; exit 1; }
[ -f "$log" ] || fail "no log $log"
[ -f "$truth/poses.tum" ] || fail "no $truth/poses.tum"
[ -f "$truth/rig.yaml" ] || fail "no $truth/rig.yaml"
[ -x "$lasercam" ] || fail "no lasercam binary at $lasercam (build it, or pass it as the 4th argument)"
[ -x "$python" ] || fail "no $python: run scripts/setup (it makes .venv with the pinned peers)"

rm -rf "$out/sweeps" "$out/map" "$out/trajectories"
mkdir -p "$out" || fail "cannot create $out"
record="$out/run.txt"
{
  echo "date_utc: $(date -u '+%Y-%m-%d %H:%M:%S')"
  echo "machine: $(nproc) cores, $(uname -srm), load average $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "log: $log ($(stat -c %s "$log") bytes)"
  echo "truth: $truth"
  echo "lasercam: $lasercam (modified $(date -u -r "$lasercam" '+%Y-%m-%d %H:%M:%S'), sha256 $(sha256sum "$lasercam" | cut -c1-12))"
  echo "commit: $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
} > "$record"

# 1. The sweeps every peer gets: the ones lasercam map registers (base frame, same rig).
cmd=("$lasercam" sweeps "$log" --out "$out/sweeps" --frame base --no-images)
echo "+ ${cmd[*]}" | tee -a "$record" >&2
"${cmd[@]}" > "$out/sweeps.log" 2>&1
rc=$?
echo "exit: $rc" >> "$record"
case $rc in
  0) ;;
  4) echo "run.sh: lasercam sweeps exit 4 (damaged log, the valid part written); going on" >&2 ;;
  *) cat "$out/sweeps.log" >&2; fail "lasercam sweeps failed (exit $rc)" ;;
esac

# 2. Ours: the whole chain, timed. map_run NAME [OPTION...] maps into OUT_DIR/NAME and sets
# map_rc and map_s (its exit status and wall seconds); exit 6 (poses flagged) is a result.
map_run() {
  local name=$1
  shift
  local cmd=("$lasercam" map "$log" --calib "$truth/rig.yaml" "$@" --out "$out/$name")
  echo "+ ${cmd[*]}" | tee -a "$record" >&2
  local t0 t1 ms
  t0=$(date +%s%N)
  "${cmd[@]}" > "$out/$name.log" 2>&1
  map_rc=$?
  t1=$(date +%s%N)
  ms=$(( (t1 - t0) / 1000000 ))
  map_s=$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))
  echo "exit: $map_rc, wall $map_s s" >> "$record"
  case $map_rc in
    0) ;;
    6) echo "run.sh: lasercam map $* exit 6 (it flagged poses; see $out/$name.log): recorded, going on" >&2 ;;
    *) cat "$out/$name.log" >&2; fail "lasercam map $* failed (exit $map_rc)" ;;
  esac
  [ -f "$out/$name/trajectory.tum" ] || fail "lasercam map wrote no $out/$name/trajectory.tum"
}
rm -rf "$out/map-no-odometry"
map_run map
ours=(--ours "lasercam map=$out/map/trajectory.tum:$out/map/pairs.jsonl" --ours-seconds "lasercam map=$map_s")
first_rc=$map_rc first_s=$map_s

# 2b. The peers never see the log's ODOMETRY; when ours used it, ours again without it (the
# row that compares like with like).
if "$python" -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1])).get("odometry_used") else 1)' \
    "$out/map/map.json" 2>/dev/null; then
  map_run map-no-odometry --no-odometry
  ours+=(--ours "lasercam map, no odometry=$out/map-no-odometry/trajectory.tum:$out/map-no-odometry/pairs.jsonl"
         --ours-seconds "lasercam map, no odometry=$map_s")
fi

# 3. The peers, and every trajectory scored by the same code.
cmd=("$python" "$here/peers.py" "$out/sweeps" "$truth/poses.tum" --json "$out/peers.json"
     --tum-dir "$out/trajectories"
     "${ours[@]}")
echo "+ ${cmd[*]}" | tee -a "$record" >&2
"${cmd[@]}" > "$out/table.md" 2> "$out/peers.log"
peers_rc=$?
echo "exit: $peers_rc" >> "$record"
cat "$out/peers.log" >&2
[ $peers_rc -eq 0 ] || [ $peers_rc -eq 1 ] || fail "peers.py failed (exit $peers_rc)"

echo
cat "$record"
echo "lasercam map: exit $first_rc, $first_s s for the whole chain (sweeps, colour, registration, fusion, map)"
echo
cat "$out/table.md"
if [ $peers_rc -eq 1 ]; then
  echo
  echo "run.sh: some rows could not be scored (they say why above)"
fi
exit 0
