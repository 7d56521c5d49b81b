#!/bin/bash
# lasercamd's soak test (issue 19; a benchmark, not a ctest test): the daemon streaming from
# the simulator (SICK at 500000 baud, PowerCube polled at 50 Hz, camera at 10 fps; the
# configuration sim/lasercamd-sim.toml) for MINUTES (default 10) in a private network
# namespace, sampled every 30 s: RSS (VmRSS), open fds, CPU (% of one core over the 30 s
# before the sample, from schedstat), context switches and of those the wake-ups (voluntary
# switches) per second. The first sample is taken 30 s after the start (bring-up is not the
# steady state). Checks, each printed with its figure:
#   RSS       every sample within 5 % of the first;
#   fds       every sample within 5 % of the first;
#   CPU       the median of the second half of the intervals within 5 % of the first half's
#             (a leak of work shows as growth; medians, so that a burst of load from other
#             processes in one interval does not decide);
#   wake-ups  the same for the voluntary switches (a timer that multiplies shows here first;
#             unlike CPU they do not depend on the machine's load);
# and the run's scans published at the mirror's rate (no silent stop).
# Exit 0 when all hold, 1 otherwise, 77 without root or lcm-logger.
#   soak.sh SOURCE_DIR SIM_BIN DAEMON_BIN [MINUTES]
set -u
src=$1 sim=$2 daemon=$3 minutes=${4:-10}
here=$(dirname "${BASH_SOURCE[0]}")
# shellcheck source=daemon_bench.sh
source "$here/daemon_bench.sh"
bench_netns soak "$src"

secs=$((minutes * 60))
sed -e "s|/run/lasercam-sim|$run|g" "$src/sim/lasercamd-sim.toml" > "$run/stream.toml"
start_sim "$ns" "$sim" "$src" "$run" $((secs + 60)) || exit 1
pids+=("$sim_pid")
ip netns exec "$ns" "$daemon" --config "$run/stream.toml" 2> "$run/daemon.log" &
pid=$!
pids=("$pid" "${pids[@]}")

samples=$((secs / 30))
echo "lasercamd soak: $minutes min against lasercam-sim (calibration-room), a sample every 30 s"
printf '%6s %9s %4s %8s %9s %10s\n' "t_s" "RSS_kB" "fds" "CPU_%" "ctxsw/s" "wakeups/s"
sleep 30
c_prev=$(cpu_s "$pid") x_prev=$(ctx_n "$pid") v_prev=$(vctx_n "$pid") t_prev=$(date +%s%N)
rows=()
for i in $(seq "$samples"); do
  sleep 30
  kill -0 "$pid" 2>/dev/null || { echo "lasercamd exited: $(tail -3 "$run/daemon.log")"; exit 1; }
  c=$(cpu_s "$pid") x=$(ctx_n "$pid") v=$(vctx_n "$pid") t=$(date +%s%N) rss=$(rss_kb "$pid") fds=$(fd_n "$pid")
  row=$(awk -v i="$i" -v c0="$c_prev" -v c1="$c" -v x0="$x_prev" -v x1="$x" -v v0="$v_prev" -v v1="$v" \
    -v t0="$t_prev" -v t1="$t" -v rss="$rss" -v fds="$fds" \
    'BEGIN {s = (t1 - t0) / 1e9; printf "%d %d %d %.4f %.1f %.1f", 30 + 30 * i, rss, fds, 100 * (c1 - c0) / s, (x1 - x0) / s, (v1 - v0) / s}')
  rows+=("$row")
  # shellcheck disable=SC2086
  printf '%6s %9s %4s %8s %9s %10s\n' $row
  c_prev=$c x_prev=$x v_prev=$v t_prev=$t
done
stop_pids "$pid"
pids=("${pids[@]:1}")
scans=$(awk '/stopped:/ {print $2}' "$run/daemon.log" | tr -d ,)
printf '%s\n' "${rows[@]}" | awk -v scans="${scans:-0}" -v secs="$secs" '
  function median(a, lo, hi,    n, i, j, t, b) {
    n = 0
    for (i = lo; i <= hi; i++) b[++n] = a[i]
    for (i = 2; i <= n; i++) { t = b[i]; for (j = i - 1; j >= 1 && b[j] > t; j--) b[j + 1] = b[j]; b[j + 1] = t }
    return n % 2 ? b[(n + 1) / 2] : (b[n / 2] + b[n / 2 + 1]) / 2
  }
  function halves(a, name, unit,    h, x, y, d) {
    h = int(NR / 2); x = median(a, 1, h); y = median(a, NR - h + 1, NR); d = (y - x) / x
    printf "%s: median of the first half %.3f%s, of the second half %.3f%s: %+.1f %% (limit 5 %%): %s\n", name, x, unit, y, unit, 100 * d, (d <= 0.05 && d >= -0.05) ? "flat" : "NOT FLAT"
    return d <= 0.05 && d >= -0.05
  }
  { rss[NR] = $2; fd[NR] = $3; cpu[NR] = $4; wake[NR] = $6 }
  END {
    n = NR; ok = 1; rmax = 0; fmax = 0
    for (i = 1; i <= n; i++) {
      dr = (rss[i] - rss[1]) / rss[1]; if (dr < 0) dr = -dr; if (dr > rmax) rmax = dr
      df = (fd[i] - fd[1]) / fd[1]; if (df < 0) df = -df; if (df > fmax) fmax = df
    }
    printf "RSS: %d .. %d kB, at most %.1f %% from the first sample (limit 5 %%): %s\n", rss[1], rss[n], 100 * rmax, rmax <= 0.05 ? "flat" : "NOT FLAT"
    printf "fds: %d .. %d, at most %.1f %% from the first sample (limit 5 %%): %s\n", fd[1], fd[n], 100 * fmax, fmax <= 0.05 ? "flat" : "NOT FLAT"
    if (rmax > 0.05 || fmax > 0.05) ok = 0
    if (!halves(cpu, "CPU", " % of one core")) ok = 0
    if (!halves(wake, "wake-ups", "/s")) ok = 0
    rate = scans / (secs + 30)
    printf "scans published: %d (%.2f per s over the run, bring-up included)\n", scans, rate
    if (rate < 30) ok = 0
    exit ok ? 0 : 1
  }'
