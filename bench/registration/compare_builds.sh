#!/usr/bin/env bash
# Before/after of planes+icp on the synthetic 80k-point pairs: two builds of
# bench_registration run alternately, ROUNDS times each, in one command, so that both see the
# same machine load. Prints each run's rows (ms min / median / max of --repeat runs, CPU ms).
#
#   bench/registration/compare_builds.sh BEFORE_BINARY AFTER_BINARY [ROUNDS] [REPEAT]
set -euo pipefail
if [ $# -lt 2 ]; then
  sed -n '2,7p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
before=$1 after=$2 rounds=${3:-3} repeat=${4:-7}
for b in "$before" "$after"; do [ -x "$b" ] || { echo "compare_builds.sh: no binary $b" >&2; exit 2; }; done
echo "date_utc: $(date -u '+%Y-%m-%d %H:%M:%S'); $(nproc) CPUs; load average at the start $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$rounds"); do
  for label in before after; do
    bin=$before
    [ "$label" = after ] && bin=$after
    "$bin" --pairs synth --methods planes+icp --inputs full --threads 2,1 --repeat "$repeat" |
      awk -v l="$label" -v r="$r" '$3 == "planes+icp" && $2 ~ /^full\// {print l, "round", r, $1, $2, "ms", $5, $6, $7, "cpu_ms", $8, "err", $9, $10}'
  done
done
echo "load average at the end $(cut -d' ' -f1-3 /proc/loadavg)"
