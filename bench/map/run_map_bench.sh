#!/usr/bin/env bash
# `lasercam map` on a building-sized log: a simulated floor walked in 100 sweeps
# (sim/scenes/building.toml), recorded once by the offline recorder into WORK and reused by
# later runs. Prints the recording's length, the map's wall time per stage (map.json's
# stage_seconds), its peak memory (GNU time and map.json's peak_rss_bytes), the trajectory's
# error against the simulator's truth, and the two aims of issue 19: the whole map within the
# recording time, and within 2 GB.
#
#   bench/map/run_map_bench.sh SRC SIM LASERCAM WORK [RUNS] [--check] [--true-rig]
#     SRC       the source tree (for sim/scenes/building.toml)
#     SIM       lasercam-sim;  LASERCAM  the workstation tool
#     WORK      folder for the log (kept) and each run's map (run1, run2, ...)
#     RUNS      how many times to map the same log (default 1)
#     --check   exit 1 when an aim is missed in any run
#     --true-rig  map with the simulator's true rig (truth/rig.toml) instead of the log's
#               nominal one: registration alone, without the shipped robot's rig errors
#
# Not a ctest test (minutes per run): figures, the aims reported beside them.
set -euo pipefail

if [ $# -lt 4 ]; then
  sed -n '2,17p' "$0" >&2
  exit 2
fi
src=$1 sim=$2 lasercam=$3 work=$4
runs=1
check=0
true_rig=0
shift 4
for a in "$@"; do
  case "$a" in
    --check) check=1 ;;
    --true-rig) true_rig=1 ;;
    ''|*[!0-9]*) echo "run_map_bench.sh: RUNS must be a number, got '$a'" >&2; exit 2 ;;
    *) runs=$a ;;
  esac
done
scene="$src/sim/scenes/building.toml"
[ -f "$scene" ] || { echo "run_map_bench.sh: $scene: no such scene" >&2; exit 2; }
for b in "$sim" "$lasercam"; do
  [ -x "$b" ] || { echo "run_map_bench.sh: $b: not an executable" >&2; exit 2; }
done
[ -x /usr/bin/time ] || { echo "run_map_bench.sh: needs GNU time (/usr/bin/time, Debian's time)" >&2; exit 2; }
python=python3
[ -x "$src/.venv/bin/python" ] && python="$src/.venv/bin/python"

mkdir -p "$work"
log="$work/building.lcmlog"
truth="$work/truth"
if [ ! -s "$log" ] || [ ! -s "$truth/poses.tum" ]; then
  echo "recording $scene (once; later runs reuse $log)"
  rm -f "$log"
  rm -rf "$truth"
  start=$SECONDS
  "$sim" record --scene "$scene" --out "$log.part" --truth "$truth" --quiet
  mv "$log.part" "$log"
  echo "recorded in $((SECONDS - start)) s (offline: faster than the robot)"
fi

status=0
for r in $(seq 1 "$runs"); do
  out="$work/run$r"
  rm -rf "$out"
  rc=0
  load_before=$(cut -d' ' -f1 /proc/loadavg)
  # The simulator's rig.yaml is a calibration the map command takes (the truth's camera).
  rig_args=()
  if [ "$true_rig" -eq 1 ]; then
    rig_args=(--rig "$truth/rig.toml")
    echo "run $r: mapping with the true rig ($truth/rig.toml)"
  else
    echo "run $r: mapping with the log's rig (the nominal one; the robot has the shipped errors)"
  fi
  /usr/bin/time -v -o "$work/time$r.txt" "$lasercam" map -q "$log" --calib "$truth/rig.yaml" "${rig_args[@]}" --out "$out" || rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 6 ]; then
    echo "run $r: lasercam map exited $rc" >&2
    status=1
    continue
  fi
  "$lasercam" inspect --json "$log" > "$work/inspect.json" || { echo "run $r: lasercam inspect failed" >&2; status=1; continue; }
  "$python" - "$work/inspect.json" "$out/map.json" "$out/trajectory.tum" "$truth/poses.tum" "$work/time$r.txt" "$r" "$rc" "$load_before" <<'EOF' || status=1
import json, math, sys
inspect_json, map_json, est_file, truth_file, time_file, run, rc, load_before = sys.argv[1:]

def log_span(inspect_json):
    """The recording's length, seconds: first to last message over every channel, as
    `lasercam inspect --json` counts them."""
    channels = json.load(open(inspect_json))["channels"].values()
    if not channels:
        raise SystemExit("%s: no channels" % inspect_json)
    return max(c["last_s"] for c in channels) - min(c["first_s"] for c in channels)

def tum(path):
    rows = []
    for n, line in enumerate(open(path), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        v = [float(x) for x in line.split()]
        if len(v) != 8:
            raise SystemExit("%s:%d: expected 8 numbers" % (path, n))
        rows.append(v)
    return rows

def to_matrix(v):
    x, y, z, w = v[4], v[5], v[6], v[7]
    R = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return R, v[1:4]

def relative(a, b):
    """Position of pose b in pose a's frame."""
    Ra, ta = a
    _, tb = b
    d = [tb[i] - ta[i] for i in range(3)]
    return [sum(Ra[i][j] * d[i] for i in range(3)) for j in range(3)]

m = json.load(open(map_json))
span = log_span(inspect_json)
est, ref = tum(est_file), tum(truth_file)
# Each estimated pose against the truth's nearest in time; both in their first pose's frame.
pairs = []
for e in est:
    r = min(ref, key=lambda q: abs(q[0] - e[0]))
    if abs(r[0] - e[0]) < 0.5:
        pairs.append((to_matrix(e), to_matrix(r)))
errs = []
if pairs:
    e0, r0 = pairs[0]
    for e, r in pairs:
        pe, pr = relative(e0, e), relative(r0, r)
        errs.append(math.dist(pe, pr))
ate = math.sqrt(sum(x * x for x in errs) / len(errs)) if errs else float("nan")
gnu_rss = None
for line in open(time_file):
    if "Maximum resident set size" in line:
        gnu_rss = int(line.split(":")[1]) * 1024
total = m["total_seconds"]
stages = m["stage_seconds"]
flagged = m["graph"]["poses_flagged"]
print("run %s: %d sweeps, recording %.1f s, map %.1f s (%.2f of the recording), peak memory %.0f MB "
      "(GNU time %.0f MB), exit %s (%d poses flagged), ATE %.1f cm over %d poses (first-pose frame, no alignment)" % (
          run, len(m["sweeps"]), span, total, total / span, m["peak_rss_bytes"] / 1e6,
          (gnu_rss or 0) / 1e6, rc, flagged, ate * 100, len(errs)))
cpu = m.get("stage_cpu_seconds", {})
print("  stages, wall (CPU) s: " + ", ".join("%s %.1f (%.1f)" % (k, v, cpu.get(k, float("nan")))
                                            for k, v in stages.items()))
print("  CPU %.1f s in all, %.2f cores busy on average; load average before %s, after %s" % (
    m.get("total_cpu_seconds", float("nan")), m.get("total_cpu_seconds", float("nan")) / total,
    load_before, open("/proc/loadavg").read().split()[0]))
ok_time = total < span
ok_mem = (gnu_rss or m["peak_rss_bytes"]) < 2e9
print("  aims: within the recording time %s; within 2 GB %s" % (
    "met" if ok_time else "NOT MET", "met" if ok_mem else "NOT MET"))
sys.exit(0 if ok_time and ok_mem else 3)
EOF
done
if [ "$check" = 1 ]; then exit "$status"; fi
exit 0
