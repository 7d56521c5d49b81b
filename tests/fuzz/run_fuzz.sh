#!/bin/sh
# Builds one libFuzzer target with clang++ (ASan + UBSan) into the build tree and runs it
# for a bounded time on a copy of its seed corpus. Exit 77 (ctest SKIP) without clang++ or
# libFuzzer; a crash, a broken invariant or a sanitizer report fails the test.
# Used by every fuzz target (tests/fuzz: protocol codecs; tests/fuzz_log: the log reader).
#   run_fuzz.sh NAME OUT_DIR SECONDS SEED_DIR "FLAGS" SOURCE...
# FLAGS: extra compiler and linker arguments (include paths, defines, libraries, and
# libFuzzer options after "--run", e.g. "-I... -lfoo --run -max_len=65536").
# The first SOURCE holds LLVMFuzzerTestOneInput. The binary is rebuilt when a source or a
# header under the include paths given is newer than it.
set -eu
name=$1 out=$2 secs=$3 seeds=$4 flags=$5
shift 5
CXX=${LASERCAM_FUZZ_CXX:-clang++}
if ! command -v "$CXX" >/dev/null 2>&1; then
  echo "SKIPPED: $CXX not found (libFuzzer targets need clang)"; exit 77
fi
build_flags=${flags%%--run*}
run_flags=""
case "$flags" in *--run*) run_flags=${flags#*--run} ;; esac
mkdir -p "$out"
bin="$out/$name"
stale=1
if [ -x "$bin" ]; then
  stale=0
  headers=""
  for f in $build_flags; do
    case "$f" in -I*) headers="$headers $(find "${f#-I}" -name '*.hpp' 2>/dev/null)" ;; esac
  done
  for s in "$@" $headers; do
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
    "$@" $build_flags -o "$bin"
fi
corpus="$out/$name.corpus"
mkdir -p "$corpus"
cp "$seeds"/* "$corpus"/
# shellcheck disable=SC2086
exec "$bin" -max_total_time="$secs" -rss_limit_mb=2048 -print_final_stats=1 $run_flags "$corpus"
