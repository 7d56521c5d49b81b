#!/bin/sh
# Runs one libFuzzer target (built by the fuzz preset) for a fixed number of runs over a copy
# of its checked-in corpus. Reproducers of known crashes (crash-* in the corpus folder) are
# left out: they are reported, not fed to every run. A crash, a leak, a timeout, a broken
# invariant (abort) or a sanitizer report fails the test (exit status 1).
#   run_fuzz.sh BINARY CORPUS_DIR WORK_DIR RUNS [libFuzzer options...]
# New inputs the run finds go to WORK_DIR/new, never into the source tree.
set -eu
bin=$1 corpus=$2 work=$3 runs=$4
shift 4
case $bin in /*) ;; *) bin=$(pwd)/$bin ;; esac
case $work in /*) ;; *) work=$(pwd)/$work ;; esac
rm -rf "$work"
mkdir -p "$work/seeds" "$work/new"
n=0
for f in "$corpus"/*; do
  [ -f "$f" ] || continue
  case "${f##*/}" in crash-*) echo "left out (known crash, reported): $f"; continue ;; esac
  cp "$f" "$work/seeds/"
  n=$((n + 1))
done
if [ "$n" = 0 ]; then
  echo "no seeds in $corpus"; exit 1
fi
cd "$work"
# Exit codes 1: libFuzzer's default error code (77) is what ctest takes for a skip.
exec "$bin" -runs="$runs" -error_exitcode=1 -timeout_exitcode=1 -timeout=20 -rss_limit_mb=2048 -print_final_stats=1 \
  "$@" "$work/new" "$work/seeds"
