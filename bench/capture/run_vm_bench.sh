#!/usr/bin/env bash
# The capture benchmark inside the VM against vivid's /dev/video0 (the same VM as the V4L2
# test), then on synthetic frames in the VM and on the host, for comparison.
#   bench/capture/run_vm_bench.sh [BUILD_DIR] [FRAMES]     (default build/release, 100)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build/release}"
frames="${2:-100}"
bench="$build/bench/capture/lasercam_bench_capture"
[ -x "$bench" ] || { echo "build lasercam_bench_capture first ($bench)" >&2; exit 1; }
echo "# host, synthetic frames"
"$bench" --frames 300
echo "# VM (qemu TCG, no KVM): vivid /dev/video0, then synthetic frames"
"$here/../../tests/v4l2/run_vm_test.sh" --work "$build/bench/capture/vm" --timeout 120 \
  --program "$bench" \
  --phase "n_devs=1 node_types=0x1|lasercam_bench_capture --device /dev/video0 --frames $frames" \
  --phase "n_devs=1 node_types=0x1|lasercam_bench_capture --frames $frames"
