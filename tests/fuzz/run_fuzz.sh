#!/bin/sh
# Builds one libFuzzer target with clang++ (ASan + UBSan) into the build tree and runs it
# for a bounded time on a copy of its seed corpus. Exit 77 (ctest SKIP) without clang++ or
# libFuzzer; a crash or sanitizer report fails the test.
#   run_fuzz.sh NAME SOURCE_DIR OUT_DIR SECONDS SRC...
set -eu
name=$1 src=$2 out=$3 secs=$4
shift 4
CXX=${LASERCAM_FUZZ_CXX:-clang++}
if ! command -v "$CXX" >/dev/null 2>&1; then
  echo "SKIPPED: $CXX not found (libFuzzer targets need clang)"; exit 77
fi
mkdir -p "$out"
bin="$out/$name"
sources="$src/tests/fuzz/$name.cpp"
for s in "$@"; do sources="$sources $src/$s"; done
stale=1
if [ -x "$bin" ]; then
  stale=0
  for s in $sources "$src"/common/include/lasercam/*.hpp; do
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
    -I"$src/common/include" $sources -o "$bin"
fi
corpus="$out/$name.corpus"
mkdir -p "$corpus"
cp "$src/tests/fuzz/corpus/${name#fuzz_}"/* "$corpus"/
exec "$bin" -max_total_time="$secs" -rss_limit_mb=1024 -print_final_stats=1 "$corpus"
