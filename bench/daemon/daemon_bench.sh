# Sourced by the daemon's benchmarks (run_bench.sh, soak.sh, profile.sh): what /proc says of a
# pid, the private network namespace they run in, and the simulator they run the daemon against.
#   cpu_s PID    on-CPU seconds over all threads, from schedstat (nanoseconds; the stat file's
#                10 ms ticks are too coarse for a daemon that runs a few ms a second)
#   ctx_n PID    context switches (voluntary + involuntary) over all threads: a thread asleep
#                in poll counts one voluntary switch per wake-up; involuntary ones are
#                preemptions (another task, such as the LCM logger the daemon just woke)
#   vctx_n PID   the voluntary ones alone: the daemon's own wake-ups
#   hwm_kb PID   peak RSS (VmHWM), kB
#   rss_kb PID   RSS now (VmRSS), kB
#   fd_n PID     open file descriptors
cpu_s() { cat /proc/"$1"/task/*/schedstat | awk '{s += $1} END {printf "%.6f\n", s / 1e9}'; }
ctx_n() { cat /proc/"$1"/task/*/status | awk '/^(non)?voluntary_ctxt_switches/ {s += $2} END {print s}'; }
vctx_n() { cat /proc/"$1"/task/*/status | awk '/^voluntary_ctxt_switches/ {s += $2} END {print s}'; }
hwm_kb() { awk '/VmHWM/ {print $2}' "/proc/$1/status"; }
rss_kb() { awk '/VmRSS/ {print $2}' "/proc/$1/status"; }
fd_n() { ls /proc/"$1"/fd | wc -l; }

# start_sim NS SIM SRC RUN SECONDS: lasercam-sim (calibration-room) in the namespace NS, its
# devices under RUN (sick, powercube, camera.sock) as sim/lasercamd-sim.toml expects them
# after /run/lasercam-sim -> RUN; sets sim_pid; status 1 when it is not ready within 10 s.
start_sim() {
  local ns=$1 sim=$2 src=$3 run=$4 secs=$5
  ip netns exec "$ns" "$sim" --scene "$src/sim/scenes/calibration-room.toml" --sick "$run/sick" \
    --powercube "$run/powercube" --camera "$run/camera.sock" --duration "$secs" --quiet \
    > "$run/sim.out" 2> "$run/sim.log" &
  sim_pid=$!
  for _ in $(seq 100); do grep -q ready "$run/sim.out" 2>/dev/null && return 0; sleep 0.1; done
  echo "the simulator did not start: $(tail -3 "$run/sim.log")"
  return 1
}

# bench_netns NAME SRC: the private namespace lasercam-NAME-PID (sets ns; lo up, multicast
# routed to it, by tests/e2e/netns.sh), a scratch folder (sets run) and pids=(), the processes
# to stop; on exit they are stopped and the namespace and the folder removed. Exits 77 without
# root, 1 when the namespace cannot be set up.
bench_netns() {
  # shellcheck source=../../tests/e2e/netns.sh
  source "$2/tests/e2e/netns.sh"
  ns="lasercam-$1-$$"
  run=$(mktemp -d "/tmp/lasercam-$1.XXXXXX")
  pids=()
  trap bench_netns_cleanup EXIT
  netns_up "$ns"
  case $? in
    0) ;;
    2) echo "$1: needs root (ip netns)"; exit 77 ;;
    *) echo "$1: cannot set up the network namespace $ns"; exit 1 ;;
  esac
}
bench_netns_cleanup() {
  [ ${#pids[@]} -gt 0 ] && stop_pids "${pids[@]}"
  ip netns del "$ns" 2>/dev/null
  rm -rf "$run"
}
