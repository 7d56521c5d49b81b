#!/bin/bash
# The real chain, end to end, in a private network namespace (LCM multicast stays inside):
# lasercam-sim (a scene, optional faults) + lasercamd (sim/lasercamd-sim.toml, device paths
# moved to a private run dir) + lcm-logger, for DURATION seconds. Writes into OUT:
#   lasercam.lcmlog  truth/  lasercamd.log  sim.log  logger.log  daemon_stop (exit status,
#   stop time in ms)  stop_utime (when SIGTERM was sent, when lasercamd had exited, when the
#   simulator was stopped: microseconds since the epoch, the truth's clock)
# Everything is stopped by pid and the namespace deleted on exit, also on failure.
# Exit 77 (ctest SKIP) when something needed is missing (root for ip netns, the scene, ...).
# OUT is emptied first, whatever happens next: a skip leaves only OUT/SKIPPED (the reason),
# which the dependent tests report (tests/e2e/fixture_state.hpp) instead of an older log.
#   run_chain.sh SOURCE_DIR SIM_BIN DAEMON_BIN SCENE DURATION_S OUT [--fault SPEC]...
# LASERCAM_TILT_DEG_S, when set, is the daemon's tilt speed (ramp_velocity_deg_s) for this
# run: a calibration session nods slowly, so that the scan lines lie close on the targets.
# LASERCAM_SIM_ARGS, when set, are more arguments for lasercam-sim (the test fixtures give
# --nominal-rig: the chain's tests isolate the daemon, the workstation's stages and the
# pipeline from the shipped robot's rig errors; scripts/demo records the robot as shipped).
set -u
src=$1 sim=$2 daemon=$3 scene=$4 duration=$5 out=$6
shift 6
[ -n "$out" ] && [ "$out" != / ] || { echo "bad output folder '$out'"; exit 2; }
rm -rf "$out"
mkdir -p "$out" || exit 1
skip() { echo "SKIPPED: $*"; echo "$*" > "$out/SKIPPED"; exit 77; }
[ -x "$sim" ] || skip "lasercam-sim not built ($sim)"
[ -x "$daemon" ] || skip "lasercamd not built ($daemon)"
scene_file="$src/sim/scenes/$scene.toml"
[ -f "$scene_file" ] || skip "scene $scene_file not there yet"
command -v ip >/dev/null || skip "no ip(8)"
command -v lcm-logger >/dev/null || skip "no lcm-logger"

. "$(dirname "$0")/netns.sh"
ns="lasercam-e2e-$$"
run=$(mktemp -d /tmp/lasercam-e2e.XXXXXX)
pids=()
cleanup() {
  stop_pids "${pids[@]}"
  ip netns del "$ns" 2>/dev/null
  rm -rf "$run"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

netns_up "$ns"
case $? in 0) ;; 2) skip "cannot create a network namespace (needs root)" ;; *) exit 1 ;; esac

mkdir -p "$out/truth"
tilt_speed=()
if [ -n "${LASERCAM_TILT_DEG_S:-}" ]; then
  tilt_speed=(-e "s|^ramp_velocity_deg_s *=.*|ramp_velocity_deg_s = $LASERCAM_TILT_DEG_S|")
fi
sed -e "s|/run/lasercam-sim|$run|g" "${tilt_speed[@]}" "$src/sim/lasercamd-sim.toml" > "$run/lasercamd.toml"
grep -q "^ramp_velocity_deg_s = ${LASERCAM_TILT_DEG_S:-}" "$run/lasercamd.toml" ||
  [ -z "${LASERCAM_TILT_DEG_S:-}" ] || { echo "could not set the tilt speed in $run/lasercamd.toml"; exit 1; }

ip netns exec "$ns" "$sim" --scene "$scene_file" --sick "$run/sick" --powercube "$run/powercube" \
  --camera "$run/camera.sock" --truth "$out/truth" --duration $((duration + 10)) ${LASERCAM_SIM_ARGS:-} "$@" \
  > "$out/sim.out" 2> "$out/sim.log" &
pids+=($!)
for _ in $(seq 100); do grep -q ready "$out/sim.out" 2>/dev/null && break; sleep 0.1; done
grep -q ready "$out/sim.out" || { echo "lasercam-sim did not get ready"; cat "$out/sim.log"; exit 1; }

ip netns exec "$ns" lcm-logger -f "$out/lasercam.lcmlog" > "$out/logger.log" 2>&1 &
logger=$!
pids+=($logger)
sleep 0.5
LASERCAMD_LOG_TIME=1 ip netns exec "$ns" "$daemon" --config "$run/lasercamd.toml" > "$out/lasercamd.out" 2> "$out/lasercamd.log" &
daemon_pid=$!
pids+=($daemon_pid)

sleep "$duration"
kill -0 "$daemon_pid" 2>/dev/null || { echo "lasercamd died early"; tail -20 "$out/lasercamd.log"; exit 1; }
t0=$(date +%s%N)
kill -TERM "$daemon_pid"
wait "$daemon_pid"
rc=$?
t1=$(date +%s%N)
echo "$rc $(( (t1 - t0) / 1000000 ))" > "$out/daemon_stop"
sleep 0.3
kill -INT "$logger"
wait "$logger" 2>/dev/null
# The simulator runs on for 2 s with nobody driving it, so that its truth shows whether the
# stream stopped and the tilt halted (tests/e2e: CleanStopSeenInTheSimulatorsTruth).
sleep 2
t2=$(date +%s%N)
echo "$((t0 / 1000)) $((t1 / 1000)) $((t2 / 1000))" > "$out/stop_utime"
echo "chain done: $(cat "$out/daemon_stop") (exit status, stop ms); log $(stat -c %s "$out/lasercam.lcmlog") bytes"
exit 0
