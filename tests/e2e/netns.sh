# Sourced by the tests that run the real chain in a private network namespace, so that LCM's
# multicast never leaves it (run_chain.sh, tests/watch/run_watch.sh).
#   netns_up NS       creates NS, brings lo up and routes multicast (224.0.0.0/4) to lo;
#                     status 2 when NS cannot be created (needs root), 1 when it cannot be set up
#   stop_pids PID...  SIGTERM to each, then up to 5 s each to exit, then SIGKILL
netns_up() {
  ip netns add "$1" 2>/dev/null || return 2
  ip netns exec "$1" ip link set lo up || return 1
  ip netns exec "$1" ip route add 224.0.0.0/4 dev lo || return 1
}
stop_pids() {
  local p
  for p in "$@"; do kill -TERM "$p" 2>/dev/null; done
  for p in "$@"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
  done
}
