#!/usr/bin/env bash
# Boots the installed Debian kernel in qemu (no KVM) with an initramfs holding busybox, the
# vivid module and its dependencies, and the given programs with their shared libraries; runs
# each phase inside the VM (load vivid with the phase's parameters, run the command, unload
# vivid) and reads the outcome back from the serial console.
#
#   run_vm_test.sh --work DIR [--timeout S] --program PATH... \
#       --phase 'VIVID PARAMS|COMMAND' [--phase ...]
#
#   e.g. --program build/tests/v4l2/lasercam_v4l2_vm_test \
#        --phase 'n_devs=1 node_types=0x1|lasercam_v4l2_vm_test capture /dev/video0'
#
# Exit: 0 when every phase's command exited 0; 1 on a failure (console log in DIR/console.log);
# 77 (ctest SKIP_RETURN_CODE) with "SKIPPED: <reason>" when qemu, a kernel image, the vivid
# module, busybox-static, cpio or modprobe is missing. LASERCAM_VM_QEMU (the qemu binary) and
# LASERCAM_VM_BOOT_DIR (where vmlinuz-* is, default /boot) override the defaults.
set -euo pipefail

work=""
timeout_s=50
programs=()
phases=()
while [ $# -gt 0 ]; do
  case "$1" in
    --work) work="$2"; shift 2 ;;
    --timeout) timeout_s="$2"; shift 2 ;;
    --program) programs+=("$2"); shift 2 ;;
    --phase) phases+=("$2"); shift 2 ;;
    *) echo "run_vm_test.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
if [ -z "$work" ] || [ ${#programs[@]} -eq 0 ] || [ ${#phases[@]} -eq 0 ]; then
  echo "usage: run_vm_test.sh --work DIR --program PATH... --phase 'PARAMS|COMMAND'..." >&2
  exit 2
fi

skip() {
  echo "SKIPPED: $*"
  exit 77
}

export PATH="$PATH:/usr/sbin:/sbin"
qemu="${LASERCAM_VM_QEMU:-$(command -v qemu-system-x86_64 || true)}"
[ -n "$qemu" ] && [ -x "$qemu" ] || skip "qemu-system-x86_64 not installed (package qemu-system-x86, scripts/setup)"
command -v cpio >/dev/null || skip "cpio not installed"
command -v modprobe >/dev/null || skip "modprobe not installed (package kmod)"
busybox=""
for candidate in /bin/busybox /usr/bin/busybox; do
  if [ -x "$candidate" ] && ! ldd "$candidate" >/dev/null 2>&1; then busybox="$candidate"; break; fi
done
[ -n "$busybox" ] || skip "no static busybox (package busybox-static)"

# The newest installed kernel whose modules hold vivid.
kernel=""
kver=""
boot="${LASERCAM_VM_BOOT_DIR:-/boot}"
for image in $(ls -1 "$boot"/vmlinuz-* 2>/dev/null | sort -rV); do
  v="${image#"$boot"/vmlinuz-}"
  if [ -r "$image" ] && modprobe -S "$v" --show-depends vivid >/dev/null 2>&1; then
    kernel="$image"; kver="$v"; break
  fi
done
if [ -z "$kernel" ]; then
  if ls "$boot"/vmlinuz-* >/dev/null 2>&1; then
    skip "no readable $boot/vmlinuz-* with a vivid module in /lib/modules (package linux-image-amd64)"
  fi
  skip "no kernel image $boot/vmlinuz-* (package linux-image-amd64)"
fi
for p in "${programs[@]}"; do [ -x "$p" ] || { echo "run_vm_test.sh: $p is not an executable" >&2; exit 1; }; done

case "$(cd "$(dirname "$work")" 2>/dev/null && pwd)/$(basename "$work")" in
  / | /. | "$HOME" | //*) echo "run_vm_test.sh: refusing to use $work as the work directory" >&2; exit 2 ;;
esac
rm -rf "$work"
mkdir -p "$work/root"/{bin,dev,proc,sys,tmp,lib/modules}
root="$work/root"
cp "$busybox" "$root/bin/busybox"

# Modules in load order; compressed ones are unpacked (busybox insmod takes plain .ko).
: >"$root/modules.list"
vivid_ko=""
while read -r cmd path _; do
  [ "$cmd" = insmod ] || continue
  name="$(basename "$path")"
  case "$name" in
    *.ko.xz) xz -dc "$path" >"$root/lib/modules/${name%.xz}"; name="${name%.xz}" ;;
    *.ko.zst) zstd -qdc "$path" >"$root/lib/modules/${name%.zst}"; name="${name%.zst}" ;;
    *.ko.gz) gzip -dc "$path" >"$root/lib/modules/${name%.gz}"; name="${name%.gz}" ;;
    *) cp "$path" "$root/lib/modules/$name" ;;
  esac
  if [ "$name" = vivid.ko ]; then vivid_ko="/lib/modules/$name"; else echo "/lib/modules/$name" >>"$root/modules.list"; fi
done < <(modprobe -S "$kver" --show-depends vivid)
[ -n "$vivid_ko" ] || skip "modprobe lists no vivid.ko for $kver"

# Programs and every shared library they load, at the same paths.
copy_with_libs() {
  local bin="$1"
  cp "$bin" "$root/bin/"
  ldd "$bin" | while read -r a b c _; do
    local lib=""
    if [ "$b" = "=>" ] && [ -n "$c" ] && [ "${c#/}" != "$c" ]; then lib="$c";
    elif [ "${a#/}" != "$a" ]; then lib="$a"; fi
    if [ -n "$lib" ] && [ ! -e "$root$lib" ]; then
      mkdir -p "$root$(dirname "$lib")"
      cp -L "$lib" "$root$lib"
    fi
  done
}
for p in "${programs[@]}"; do copy_with_libs "$p"; done
# Merged /usr: the loader is asked for at /lib64; make /lib64 and /usr/lib hold what ldd named.
[ -e "$root/lib64" ] || ln -s lib "$root/lib64"

{
  echo '#!/bin/busybox sh'
  echo '/bin/busybox --install -s /bin'
  echo 'export PATH=/bin'
  echo 'mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev'
  echo 'for m in $(cat /modules.list); do insmod "$m" || echo "LASERCAM-VM insmod $m failed"; done'
  n=0
  for phase in "${phases[@]}"; do
    n=$((n + 1))
    params="${phase%%|*}"
    command="${phase#*|}"
    echo "echo 'LASERCAM-PHASE $n START: vivid $params: $command'"
    echo "insmod $vivid_ko $params || echo 'LASERCAM-VM insmod vivid failed'"
    echo 'i=0; while [ ! -e /dev/video0 ] && [ $i -lt 50 ]; do sleep 0.1; i=$((i+1)); done'
    echo "$command"
    echo "echo \"LASERCAM-PHASE $n EXIT \$?\""
    echo 'rmmod vivid || echo "LASERCAM-VM rmmod vivid failed"'
    echo 'i=0; while [ -e /dev/video0 ] && [ $i -lt 50 ]; do sleep 0.1; i=$((i+1)); done'
  done
  echo 'echo LASERCAM-VM-DONE'
  echo 'poweroff -f'
} >"$root/init"
chmod +x "$root/init"

(cd "$root" && find . | cpio -o -H newc --quiet) >"$work/initramfs.cpio"

console="$work/console.log"
start_ns=$(date +%s%N)
set +e
timeout --kill-after=5 "$timeout_s" "$qemu" -accel tcg -m 512 \
  -nographic -no-reboot -kernel "$kernel" -initrd "$work/initramfs.cpio" \
  -append "console=ttyS0 quiet panic=-1" </dev/null >"$console" 2>&1
qemu_rc=$?
set -e
elapsed_ms=$((($(date +%s%N) - start_ns) / 1000000))
elapsed="$((elapsed_ms / 1000)).$(printf %03d $((elapsed_ms % 1000)))"
tr -d '\r' <"$console" | grep -E '^(CHECK|V4L2-|LASERCAM-|BENCH|#)' || true
echo "vm: kernel $kver, qemu exit $qemu_rc, ${elapsed} s, console log $console"

[ "$qemu_rc" -eq 124 ] && { echo "FAIL: the VM did not finish within ${timeout_s} s"; exit 1; }
grep -q 'LASERCAM-VM-DONE' "$console" || { echo "FAIL: the VM stopped before its last phase"; exit 1; }
failed=0
for n in $(seq 1 ${#phases[@]}); do
  if ! tr -d '\r' <"$console" | grep -q "^LASERCAM-PHASE $n EXIT 0$"; then
    echo "FAIL: phase $n did not exit 0"; failed=1
  fi
done
if grep -q 'LASERCAM-VM .* failed' "$console"; then echo "FAIL: module loading failed"; failed=1; fi
[ "$failed" -eq 0 ] && echo "PASS: ${#phases[@]} phases"
exit "$failed"
