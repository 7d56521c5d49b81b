#!/bin/bash
# lasercamd's cost while streaming at 500000 baud against the simulator (calibration-room,
# 180 deg at 0.5 deg, 37.5 scans/s, tilt polled at 50 Hz, camera at 10 fps), in a private
# network namespace with LCM's default udpm, against a baseline in the same run: the same
# daemon with no devices (its idle poll loop). Reports CPU seconds per 1000 scans, % of one
# core, peak RSS (VmHWM). Needs root (ip netns).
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
ip netns add "$ns" || { echo "needs root (ip netns)"; exit 77; }
ip netns exec "$ns" ip link set lo up
ip netns exec "$ns" ip route add 224.0.0.0/4 dev lo

# CPU seconds (user+system) and peak RSS (kB) of a pid.
# On-CPU time in ns (schedstat), not the stat file's 10 ms ticks: the daemon runs for a
# few ms a second, so tick counts would be too coarse to compare runs.
cpu_s() { cat /proc/"$1"/task/*/schedstat | awk '{s += $1} END {print s / 1e9}'; }
hwm_kb() { awk '/VmHWM/ {print $2}' "/proc/$1/status"; }

measure() {  # name config -> "cpu_s hwm_kb scans"
  local name=$1 cfg=$2
  ip netns exec "$ns" "$daemon" --config "$cfg" 2> "$run/$name.log" &
  local pid=$!
  sleep 3   # bring-up (probing, baud switch, homing) is not the steady state
  local c0 n0
  c0=$(cpu_s $pid)
  n0=$(date +%s%N)
  sleep "$secs"
  local c1 hwm n1
  c1=$(cpu_s $pid)
  n1=$(date +%s%N)
  hwm=$(hwm_kb $pid)
  kill -TERM $pid
  wait $pid
  local scans
  scans=$(awk '/stopped:/ {print $2}' "$run/$name.log" | tr -d ,)
  echo "$(awk -v a="$c0" -v b="$c1" 'BEGIN {print b - a}') $hwm ${scans:-0} $(( (n1 - n0) / 1000000 ))"
}

sed -e "s|/run/lasercam-sim|$run|g" "$src/sim/lasercamd-sim.toml" > "$run/stream.toml"
sed -e "s|/run/lasercam-sim|$run/none|g" "$src/sim/lasercamd-sim.toml" > "$run/idle.toml"

ip netns exec "$ns" "$sim" --scene "$src/sim/scenes/calibration-room.toml" --sick "$run/sick" \
  --powercube "$run/powercube" --camera "$run/camera.sock" --duration $((secs + 30)) --quiet \
  > "$run/sim.out" 2> "$run/sim.log" &
pids+=($!)
for _ in $(seq 100); do grep -q ready "$run/sim.out" 2>/dev/null && break; sleep 0.1; done

read -r s_cpu s_hwm s_scans s_ms < <(measure stream "$run/stream.toml")
read -r i_cpu i_hwm _ i_ms < <(measure idle "$run/idle.toml")
# Scans in the measured window: the rate times the window (the total includes bring-up).
python3 - "$s_cpu" "$s_hwm" "$s_scans" "$s_ms" "$i_cpu" "$i_hwm" "$i_ms" "$secs" <<'PY'
import sys
s_cpu, s_hwm, s_scans, s_ms, i_cpu, i_hwm, i_ms, secs = map(float, sys.argv[1:])
scans_window = 37.5 * s_ms / 1000.0
print(f"lasercamd streaming at 500000 baud for {s_ms/1000:.1f} s ({s_scans:.0f} scans published in all)")
print(f"  CPU {s_cpu:.3f} s = {100*s_cpu/(s_ms/1000):.2f} % of one core; "
      f"{1000*s_cpu/scans_window:.3f} CPU s per 1000 scans; peak RSS {s_hwm/1024:.1f} MB")
print(f"baseline (same daemon, no devices, idle loop) for {i_ms/1000:.1f} s:")
print(f"  CPU {i_cpu:.3f} s = {100*i_cpu/(i_ms/1000):.2f} % of one core; peak RSS {i_hwm/1024:.1f} MB")
print(f"ratio streaming/idle CPU: {s_cpu/max(i_cpu,1e-3):.1f}x; targets: < 1 % of a core, < 10 MB")
PY
