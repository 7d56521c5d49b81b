#!/bin/bash
# Where lasercamd's time goes while streaming in the full configuration (SICK at 500000 baud,
# PowerCube at 50 Hz, camera at 10 fps; the simulator, as run_bench.sh runs it): `perf record`
# of the daemon for SECONDS, then `strace -c` of it for SECONDS / 2 (separately: strace slows
# every system call and would distort the profile). Prints perf's top symbols (kernel ones
# included) and strace's system-call table; keeps perf.data in OUT.
# Needs root (ip netns), perf and strace.
#   profile.sh SOURCE_DIR SIM_BIN DAEMON_BIN OUT [SECONDS]
set -u
if [ $# -lt 4 ]; then
  sed -n '2,9p' "$0" >&2
  exit 2
fi
src=$1 sim=$2 daemon=$3 out=$4 secs=${5:-20}
for t in perf strace lcm-logger; do
  command -v "$t" >/dev/null || { echo "profile.sh: needs $t"; exit 77; }
done
mkdir -p "$out" || exit 1
# shellcheck source=daemon_bench.sh
source "$(dirname "${BASH_SOURCE[0]}")/daemon_bench.sh"
bench_netns profile "$src"
sed -e "s|/run/lasercam-sim|$run|g" "$src/sim/lasercamd-sim.toml" > "$run/stream.toml"
start_sim "$ns" "$sim" "$src" "$run" $((secs * 2 + 20)) || exit 1
pids+=("$sim_pid")
ip netns exec "$ns" "$daemon" --config "$run/stream.toml" 2> "$run/daemon.log" &
pid=$!
pids+=("$pid")
ip netns exec "$ns" lcm-logger --quiet -c LASER_SCAN "$run/scans.lcmlog" > /dev/null 2>&1 &
pids+=("$!")
sleep 3  # bring-up (probing, baud switch, homing) is not the steady state
perf record -q -o "$out/perf.data" -p "$pid" -- sleep "$secs" 2>&1 | grep -v "^\[ perf record"
echo "perf: the daemon's top symbols over $secs s ($out/perf.data)"
perf report -i "$out/perf.data" --stdio --sort dso,sym 2>/dev/null | grep -v '^#' | grep -v '^$' | head -25
strace -c -f -p "$pid" -o "$out/strace.txt" &
st=$!
sleep $((secs / 2))
kill -INT "$st"
wait "$st"
echo "strace -c: the daemon's system calls over $((secs / 2)) s"
cat "$out/strace.txt"
