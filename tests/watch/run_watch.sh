#!/bin/bash
# `lasercam watch` in tmux against the real chain (lasercam-sim -> lasercamd) in a private
# network namespace (LCM multicast stays inside), with a fault at a known time:
#   sim t = 16 s: the SICK vanishes (pty unplugged) for 10 s (`--fault vanish:sick:16:10`);
#   sim t = 30 s: the camera stalls for 6 s (`--fault camera-stall:30:6`).
# The pane (120 x 40) is captured four times and checked:
#   healthy   (t = 9..15 s, the first capture with the SICK streaming and a sweep drawn):
#             every daemon channel listed with a plausible rate (LASER_SCAN near the
#             mirror's 37.5 Hz, TILT_STATE near the 50 Hz poll, LASERCAMD_STATUS 1 Hz), sick
#             streaming, tilt nodding, no LOST / DEVICE error, sweep progress, a top view;
#   fault     (t = 21 s): "LOST LASER_SCAN" and "DEVICE sick absent" in red, the scan rate
#             down, the daemon's sick state absent;
#   stall     (t = 34 s): "DEVICE camera stalled" (the daemon's state after 1 s without a
#             frame);
#   recovered (t = 40..52 s, the first capture with the SICK and the camera streaming):
#             LASER_SCAN back above 80 % of 37.5 Hz, no LOST, the SICK's reconnect counted.
# And the watcher's own CPU share over the run, from /proc/PID/stat, below 5 % of a core.
# Everything started here is stopped by pid; the namespace is deleted on exit, also on
# failure. Exit 77 (ctest SKIP) with the reason when not root or without ip(8) / tmux.
#   run_watch.sh SOURCE_DIR SIM_BIN DAEMON_BIN LASERCAM_BIN OUT
set -u
src=$1 sim=$2 daemon=$3 tool=$4 out=$5
[ -n "$out" ] && [ "$out" != / ] || { echo "bad output folder '$out'"; exit 2; }
rm -rf "$out"
mkdir -p "$out" || exit 1
skip() { echo "SKIPPED: $*"; echo "$*" > "$out/SKIPPED"; exit 77; }
for b in "$sim" "$daemon" "$tool"; do [ -x "$b" ] || skip "$b not built"; done
[ "$(id -u)" = 0 ] || skip "needs root (ip netns)"
command -v ip >/dev/null || skip "no ip(8)"
command -v tmux >/dev/null || skip "no tmux"

. "$src/tests/e2e/netns.sh"
ns="lasercam-watch-$$"
sock="lasercam-watch-$$"     # a tmux server of our own (-L), never the user's
run=$(mktemp -d /tmp/lasercam-watch.XXXXXX)
pids=()
tmux_pid=""
cleanup() {
  stop_pids "${pids[@]}" $tmux_pid
  ip netns del "$ns" 2>/dev/null
  rm -rf "$run"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

failures=0
check() {  # check WHAT CONDITION-RESULT(0/1)
  if [ "$2" = 0 ]; then echo "ok:   $1"; else echo "FAIL: $1"; failures=$((failures + 1)); fi
}
has() { grep -qE -- "$2" "$out/$1.txt"; echo $?; }
hasnt() { grep -qE -- "$2" "$out/$1.txt" && echo 1 || echo 0; }
# A channel row's rate (second column) in capture $1.
rate() { awk -v ch="$2" '$1 == ch { print $2; exit }' "$out/$1.txt"; }
between() { awk -v v="$1" -v lo="$2" -v hi="$3" 'BEGIN { exit !(v != "" && v >= lo && v <= hi) }'; echo $?; }

netns_up "$ns"
case $? in 0) ;; 2) skip "cannot create a network namespace (needs root)" ;; *) exit 1 ;; esac

sed -e "s|/run/lasercam-sim|$run|g" "$src/sim/lasercamd-sim.toml" > "$run/lasercamd.toml"
t0=$(date +%s%N)
ip netns exec "$ns" "$sim" --scene "$src/sim/scenes/calibration-room.toml" --sick "$run/sick" \
  --powercube "$run/powercube" --camera "$run/camera.sock" --duration 70 \
  --fault vanish:sick:16:10 --fault camera-stall:30:6 > "$out/sim.out" 2> "$out/sim.log" &
pids+=($!)
for _ in $(seq 100); do grep -q ready "$out/sim.out" 2>/dev/null && break; sleep 0.1; done
grep -q ready "$out/sim.out" || { echo "lasercam-sim did not get ready"; cat "$out/sim.log"; exit 1; }
ip netns exec "$ns" "$daemon" --config "$run/lasercamd.toml" > "$out/lasercamd.out" 2> "$out/lasercamd.log" &
daemon_pid=$!
pids+=($daemon_pid)

# The watcher in a detached tmux pane of a fixed size; ip netns exec execs it, so the pane's
# pid is the watcher's.
LANG=C.UTF-8 tmux -L "$sock" -f /dev/null new-session -d -s watch -x 120 -y 40 \
  "exec ip netns exec $ns $tool watch" || { echo "tmux new-session failed"; exit 1; }
tmux_pid=$(tmux -L "$sock" display-message -p '#{pid}')
watch_pid=$(tmux -L "$sock" display-message -p -t watch '#{pane_pid}')
sleep 0.5
[ "$(cat /proc/"$watch_pid"/comm 2>/dev/null)" = lasercam ] ||
  { echo "the pane does not run lasercam (pid $watch_pid)"; tmux -L "$sock" capture-pane -p -t watch; exit 1; }
ticks=$(getconf CLK_TCK)
cpu_ticks() { awk '{ print $14 + $15 }' "/proc/$watch_pid/stat"; }
cpu_start=$(cpu_ticks) cpu_start_ns=$(date +%s%N)

until_t() {  # sleeps until $1 seconds after the simulator's start
  local now_ms=$(( ($(date +%s%N) - t0) / 1000000 )) target_ms=$(( $1 * 1000 ))
  [ "$now_ms" -lt "$target_ms" ] && sleep "$(awk -v d=$((target_ms - now_ms)) 'BEGIN { print d / 1000 }')"
}
capture() {
  tmux -L "$sock" capture-pane -p -t watch > "$out/$1.txt"
  tmux -L "$sock" capture-pane -p -e -t watch > "$out/$1.ansi"
  echo "--- $1 (t = $(( ($(date +%s%N) - t0) / 1000000 )) ms) ---"; cat "$out/$1.txt"
}

# Waits, capturing every 0.5 s, until the pane passes `cond` or until $2 s after the start;
# the last capture is the one checked. (The chain's start-up is not the watcher's: a SICK
# that takes longer to stream on a loaded machine must not fail the watcher's test.)
wait_for() {  # wait_for NAME DEADLINE_S COND
  local name=$1 deadline_ms=$(( $2 * 1000 )) cond=$3
  while :; do
    tmux -L "$sock" capture-pane -p -t watch > "$out/$name.txt"
    $cond "$name" && break
    [ $(( ($(date +%s%N) - t0) / 1000000 )) -ge "$deadline_ms" ] && break
    sleep 0.5
  done
  capture "$name"
}
streaming() {  # the SICK streaming at 80 % of its rate or more, and a sweep drawn
  grep -qE '^  sick +streaming' "$out/$1.txt" && grep -qE 'top view of sweep' "$out/$1.txt" &&
    [ "$(between "$(rate "$1" LASER_SCAN)" 30 45)" = 0 ]
}
recovered() { streaming "$1" && grep -qE '^  camera +streaming' "$out/$1.txt"; }

until_t 9
wait_for healthy 15 streaming
for ch in LASER_SCAN TILT_STATE CAMERA_IMAGE SWEEP LASERCAMD_STATUS LASERCAM_RIG; do
  check "healthy: $ch listed" "$(has healthy "^$ch ")"
done
check "healthy: LASER_SCAN $(rate healthy LASER_SCAN) Hz within 32..40 (mirror limit 37.5)" \
  "$(between "$(rate healthy LASER_SCAN)" 32 40)"
check "healthy: TILT_STATE $(rate healthy TILT_STATE) Hz within 40..55 (poll_hz 50)" \
  "$(between "$(rate healthy TILT_STATE)" 40 55)"
check "healthy: LASERCAMD_STATUS $(rate healthy LASERCAMD_STATUS) Hz within 0.8..1.2" \
  "$(between "$(rate healthy LASERCAMD_STATUS)" 0.8 1.2)"
check "healthy: expected 37.5 shown for LASER_SCAN" "$(has healthy '^LASER_SCAN +[0-9.]+ +37\.5 ')"
check "healthy: sick streaming" "$(has healthy '^  sick +streaming')"
check "healthy: tilt nodding" "$(has healthy '^  tilt +nodding')"
check "healthy: no LOST channel" "$(hasnt healthy 'LOST ')"
check "healthy: no DEVICE error" "$(hasnt healthy 'DEVICE ')"
check "healthy: sweep progress shown" "$(has healthy 'SWEEP [0-9]+ \[[#-]+\] +[0-9]+ %')"
check "healthy: image age shown" "$(has healthy 'IMAGE +[0-9.]+ s old +640x480 MJPG')"
check "healthy: top view of a closed sweep" "$(has healthy 'top view of sweep [0-9]+, [0-9]{4,} points')"
check "healthy: the robot marked in the top view" "$(has healthy ' \^ ')"
braille=$(LC_ALL=C grep -o $'\xe2[\xa0-\xa3][\x80-\xbf]' "$out/healthy.txt" | wc -l)
check "healthy: top view drawn ($braille braille cells, want >= 100)" "$([ "$braille" -ge 100 ]; echo $?)"

until_t 21
capture fault
check "fault: LOST LASER_SCAN warning" "$(has fault 'LOST LASER_SCAN: no message for [0-9.]+ s')"
check "fault: DEVICE sick absent warning" "$(has fault 'DEVICE sick absent')"
check "fault: daemon's sick state absent" "$(has fault '^  sick +absent')"
check "fault: LASER_SCAN rate $(rate fault LASER_SCAN) Hz below 5" "$(between "$(rate fault LASER_SCAN)" 0 5)"
check "fault: TILT_STATE still there ($(rate fault TILT_STATE) Hz)" "$(between "$(rate fault TILT_STATE)" 40 55)"
# In colour: the LOST warning line is drawn red (SGR 31), in tmux's own re-encoding.
lost_line=$(grep -a 'LOST LASER_SCAN' "$out/fault.ansi" | head -1)
check "fault: the LOST warning is red" "$(printf '%s' "$lost_line" | grep -qE $'\e\\[([0-9;]*;)?31(;[0-9;]*)?m'; echo $?)"

until_t 34
capture stall
check "stall: DEVICE camera stalled warning" "$(has stall 'DEVICE camera stalled')"
check "stall: daemon's camera state stalled" "$(has stall '^  camera +stalled')"

until_t 40
wait_for recovered 52 recovered
check "recovered: LASER_SCAN $(rate recovered LASER_SCAN) Hz within 30..45" "$(between "$(rate recovered LASER_SCAN)" 30 45)"
check "recovered: sick streaming again" "$(has recovered '^  sick +streaming')"
check "recovered: camera streaming again" "$(has recovered '^  camera +streaming')"
check "recovered: no LOST LASER_SCAN" "$(hasnt recovered 'LOST LASER_SCAN')"
check "recovered: the reconnect counted" "$(has recovered 'reconnect [1-9]')"

cpu_end=$(cpu_ticks) cpu_end_ns=$(date +%s%N)
share=$(awk -v t=$((cpu_end - cpu_start)) -v hz="$ticks" -v ns=$((cpu_end_ns - cpu_start_ns)) \
  'BEGIN { printf "%.2f", 100 * (t / hz) / (ns / 1e9) }')
echo "watch CPU: $((cpu_end - cpu_start)) ticks of 1/$ticks s over $(( (cpu_end_ns - cpu_start_ns) / 1000000 )) ms = $share % of a core"
echo "$share" > "$out/cpu_percent"
check "watch CPU share $share % below 5 %" "$(awk -v s="$share" 'BEGIN { exit !(s < 5) }'; echo $?)"

# SIGTERM ends it cleanly (exit 0): the pane's process is gone within 2 s.
kill -TERM "$watch_pid"
for _ in $(seq 20); do kill -0 "$watch_pid" 2>/dev/null || break; sleep 0.1; done
check "watch exits on SIGTERM" "$(kill -0 "$watch_pid" 2>/dev/null && echo 1 || echo 0)"

kill -0 "$daemon_pid" 2>/dev/null || { echo "lasercamd died"; tail -20 "$out/lasercamd.log"; failures=$((failures + 1)); }
if [ "$failures" != 0 ]; then
  echo "--- lasercamd.log (what the daemon saw) ---"
  tail -40 "$out/lasercamd.log"
fi
echo "$failures failed checks"
[ "$failures" = 0 ]
