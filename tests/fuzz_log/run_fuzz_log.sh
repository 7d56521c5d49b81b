#!/bin/sh
# Builds the log fuzzer with clang++ (ASan + UBSan, libFuzzer) into the build tree and runs
# it for a bounded time from the seed corpus. Exit 77 (ctest SKIP) without clang++ or
# libFuzzer; a crash, an invariant broken or a sanitizer report fails the test.
#   run_fuzz_log.sh SOURCE_DIR BINARY_DIR OUT_DIR SEEDS_DIR SECONDS
set -eu
src=$1 bin_dir=$2 out=$3 seeds=$4 secs=$5
CXX=${LASERCAM_FUZZ_CXX:-clang++}
if ! command -v "$CXX" >/dev/null 2>&1; then
  echo "SKIPPED: $CXX not found (libFuzzer targets need clang)"; exit 77
fi
mkdir -p "$out"
bin="$out/fuzz_log"
sources="$src/tests/fuzz_log/fuzz_log.cpp $src/workstation/src/core/log.cpp
  $src/workstation/src/core/sweeps.cpp $src/workstation/src/core/cloud.cpp
  $src/common/src/rig.cpp $src/common/src/config.cpp"
stale=1
if [ -x "$bin" ]; then
  stale=0
  for s in $sources "$src"/workstation/include/lasercam/ws/*.hpp "$src"/common/include/lasercam/*.hpp; do
    [ "$s" -nt "$bin" ] && stale=1
  done
fi
if [ "$stale" = 1 ]; then
  if ! echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long){return 0;}' |
      "$CXX" -x c++ -fsanitize=fuzzer - -o "$out/.probe" 2>/dev/null; then
    echo "SKIPPED: $CXX cannot link -fsanitize=fuzzer (no libFuzzer runtime)"; exit 77
  fi
  # shellcheck disable=SC2086
  "$CXX" -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    -DTOML_HEADER_ONLY=0 -DTOML_SHARED_LIB=1 \
    -I"$src/workstation/include" -I"$src/common/include" -isystem "$bin_dir/lcmtypes/include" \
    -isystem /usr/include/eigen3 $sources -ltomlplusplus -o "$bin"
fi
corpus="$out/corpus"
mkdir -p "$corpus"
cp "$seeds"/* "$corpus"/
exec "$bin" -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 -print_final_stats=1 "$corpus"
