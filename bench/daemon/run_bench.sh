#!/bin/bash
# lasercamd's cost while streaming at 500000 baud against the simulator (calibration-room,
# 180 deg at 0.5 deg, tilt polled at 50 Hz, camera at 10 fps), in a private network namespace
# with LCM's default udpm, in three configurations in the same run:
#   full       SICK, PowerCube and camera (the robot as it records)
#   sick-only  the SICK alone (camera "", the PowerCube's device absent), to set the daemon
#              beside other drivers of the same scanner
#   idle       no devices (every device path missing, the shipped reopen back-off of
#              0.25 s doubling to 2 s): its poll loop, the baseline
# Reports CPU seconds per 1000 scans, % of one core, context switches per second (voluntary +
# involuntary, summed over the daemon's threads) and of those the voluntary ones (each a
# wake-up from poll), peak RSS (VmHWM). The scans are those
# published inside the measured window: lcm-logger records the window and the LASER_SCAN
# events whose receive time falls inside it are counted (not a nominal 37.5 per second).
# Needs root (ip netns) and lcm-logger.
#   run_bench.sh SOURCE_DIR SIM_BIN DAEMON_BIN [SECONDS]
set -u
src=$1 sim=$2 daemon=$3 secs=${4:-30}
ns="lasercam-bench-$$"
run=$(mktemp -d /tmp/lasercam-bench.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  ip netns del "$ns" 2>/dev/null
  rm -rf "$run"
}
trap cleanup EXIT
command -v lcm-logger >/dev/null || { echo "needs lcm-logger (counts the scans published)"; exit 77; }
ip netns add "$ns" || { echo "needs root (ip netns)"; exit 77; }
ip netns exec "$ns" ip link set lo up
ip netns exec "$ns" ip route add 224.0.0.0/4 dev lo

# shellcheck source=daemon_bench.sh
source "$(dirname "${BASH_SOURCE[0]}")/daemon_bench.sh"

measure() {  # name config -> "cpu_s hwm_kb scans_total window_ms window_start_us window_end_us ctx vctx"
  local name=$1 cfg=$2
  ip netns exec "$ns" "$daemon" --config "$cfg" 2> "$run/$name.log" &
  local pid=$!
  # The logger subscribes before the window opens; only events inside the window count.
  ip netns exec "$ns" lcm-logger --quiet -c LASER_SCAN "$run/$name.lcmlog" > /dev/null 2>&1 &
  local logger=$!
  sleep 3   # bring-up (probing, baud switch, homing) is not the steady state
  local c0 n0 x0 v0
  c0=$(cpu_s $pid)
  x0=$(ctx_n $pid)
  v0=$(vctx_n $pid)
  n0=$(date +%s%N)
  sleep "$secs"
  local c1 hwm n1 x1 v1
  c1=$(cpu_s $pid)
  x1=$(ctx_n $pid)
  v1=$(vctx_n $pid)
  n1=$(date +%s%N)
  hwm=$(hwm_kb $pid)
  sleep 0.5  # scans published just before n1 reach the logger
  kill -INT $logger
  wait $logger
  kill -TERM $pid
  wait $pid
  local scans
  scans=$(awk '/stopped:/ {print $2}' "$run/$name.log" | tr -d ,)
  echo "$(awk -v a="$c0" -v b="$c1" 'BEGIN {print b - a}') $hwm ${scans:-0} $(( (n1 - n0) / 1000000 )) $(( n0 / 1000 )) $(( n1 / 1000 )) $(( x1 - x0 )) $(( v1 - v0 ))"
}

sed -e "s|/run/lasercam-sim|$run|g" "$src/sim/lasercamd-sim.toml" > "$run/stream.toml"
# SICK only: no camera; the PowerCube's device does not exist (retried every 2 s).
sed -e 's|^device = "unix:/run/lasercam-sim/camera.sock"|device = ""|' \
    -e "s|/run/lasercam-sim/powercube|$run/none/powercube|" -e "s|/run/lasercam-sim|$run|g" \
    -e 's|^reopen_min_s = .*|reopen_min_s = 2.0|' -e 's|^reopen_max_s = .*|reopen_max_s = 2.0|' \
    "$src/sim/lasercamd-sim.toml" > "$run/sick-only.toml"
grep -q '^device = ""' "$run/sick-only.toml" || { echo "sick-only config: camera line not found"; exit 1; }
# Idle: no device present (every path missing), retried on the shipped back-off
# (daemon/lasercamd.example.toml: 0.25 s doubling to 2 s), not the simulator's fast 0.1 s.
sed -e "s|/run/lasercam-sim|$run/none|g" \
    -e 's|^reopen_min_s = .*|reopen_min_s = 0.25|' -e 's|^reopen_max_s = .*|reopen_max_s = 2.0|' \
    "$src/sim/lasercamd-sim.toml" > "$run/idle.toml"
grep -q '^reopen_max_s = 2.0' "$run/idle.toml" || { echo "idle config: reopen line not found"; exit 1; }

# Long enough for the three runs (each: 3 s bring-up, the window, 0.5 s, the stop).
start_sim "$ns" "$sim" "$src" "$run" $((3 * (secs + 6) + 10)) || exit 1
pids+=("$sim_pid")

read -r f_cpu f_hwm f_total f_ms f_w0 f_w1 f_ctx f_v < <(measure full "$run/stream.toml")
read -r o_cpu o_hwm o_total o_ms o_w0 o_w1 o_ctx o_v < <(measure sick-only "$run/sick-only.toml")
read -r i_cpu i_hwm _ i_ms _ _ i_ctx i_v < <(measure idle "$run/idle.toml")
python3 - "$run" "$secs" "$f_cpu" "$f_hwm" "$f_total" "$f_ms" "$f_w0" "$f_w1" "$f_ctx" "$f_v" \
  "$o_cpu" "$o_hwm" "$o_total" "$o_ms" "$o_w0" "$o_w1" "$o_ctx" "$o_v" "$i_cpu" "$i_hwm" "$i_ms" \
  "$i_ctx" "$i_v" <<'PY'
import struct
import sys

run = sys.argv[1]
(secs, f_cpu, f_hwm, f_total, f_ms, f_w0, f_w1, f_ctx, f_v, o_cpu, o_hwm, o_total, o_ms, o_w0,
 o_w1, o_ctx, o_v, i_cpu, i_hwm, i_ms, i_ctx, i_v) = map(float, sys.argv[2:])


def scans_in_window(path, w0, w1):
    """LASER_SCAN events of an lcm-logger file received in [w0, w1] (microseconds)."""
    n = 0
    with open(path, "rb") as f:
        data = f.read()
    off = 0
    while off + 28 <= len(data):
        sync, _, utime, clen, dlen = struct.unpack_from(">IqqII", data, off)
        if sync != 0xEDA1DA01:
            raise SystemExit(f"{path}: bad sync word at byte {off}")
        channel = data[off + 28:off + 28 + clen].decode()
        off += 28 + clen + dlen
        if channel == "LASER_SCAN" and w0 <= utime <= w1:
            n += 1
    return n


def report(name, cpu, hwm, total, ms, w0, w1, ctx, vol):
    scans = scans_in_window(f"{run}/{name}.lcmlog", w0, w1)
    s = ms / 1000.0
    print(f"{name}: lasercamd streaming at 500000 baud for {s:.1f} s: {scans} scans published in "
          f"the window ({scans / s:.2f} per s; {total:.0f} in all, bring-up included)")
    per_k = f"{1000 * cpu / scans:.3f} CPU s per 1000 scans" if scans else "no scans: no per-scan figure"
    print(f"  CPU {cpu:.3f} s = {100 * cpu / s:.3f} % of one core; {per_k}; "
          f"{ctx / s:.1f} context switches/s, {vol / s:.1f} of them wake-ups (voluntary); "
          f"peak RSS {hwm / 1024:.1f} MB")
    return scans


full = report("full", f_cpu, f_hwm, f_total, f_ms, f_w0, f_w1, f_ctx, f_v)
sick = report("sick-only", o_cpu, o_hwm, o_total, o_ms, o_w0, o_w1, o_ctx, o_v)
print(f"idle: baseline (same daemon, no devices, poll loop) for {i_ms / 1000:.1f} s:")
print(f"  CPU {i_cpu:.3f} s = {100 * i_cpu / (i_ms / 1000):.3f} % of one core; "
      f"{i_ctx / (i_ms / 1000):.1f} context switches/s, {i_v / (i_ms / 1000):.1f} of them wake-ups "
      f"(voluntary); peak RSS {i_hwm / 1024:.1f} MB")
print(f"ratio CPU full/idle: {f_cpu / max(i_cpu, 1e-3):.1f}x, sick-only/idle: "
      f"{o_cpu / max(i_cpu, 1e-3):.1f}x; targets: < 1 % of a core (full), < 0.05 % (idle), < 10 MB")
if full == 0 or sick == 0:
    raise SystemExit("no scans were published in a measured window")
PY
