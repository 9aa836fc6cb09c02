#!/usr/bin/env bash
# run-vm.sh --kernel DIR --work DIR --script FILE [--bin PATH]... [--file SRC=DEST]...
#           [--timeout SECONDS] [--memory MIB]
#
# Boots Debian's kernel (from fetch-kernel.sh's DIR) in QEMU (TCG; KVM hangs on these
# machines) with a freshly built initramfs and runs FILE (a busybox sh script) inside it
# with vcan0 up. The initramfs holds busybox-static, the four CAN modules, every --bin
# (installed as /opt/bin/NAME, its shared libraries copied at the paths ldd names, so
# dynamically linked programs work), every --file (copied to DEST inside the VM) and
# can-utils' cansend, candump and cangen.
#
# The script's exit status decides the result: /init prints "GRANULAR-VM-RESULT: PASS" or
# "GRANULAR-VM-RESULT: FAIL rc=N" on the serial console and powers off. This script prints
# the console and exits 0 on PASS, 1 on FAIL, 2 on a bad invocation, 3 when the VM never
# reported (boot failure or timeout, default 90 s). The console is also kept in
# WORK/console.log; files the guest prints between "GRANULAR-VM-FILE-BEGIN NAME" and
# "GRANULAR-VM-FILE-END NAME" lines are extracted to WORK/out/NAME.
set -euo pipefail

kernel="" work="" script="" timeout_s=90 memory_mib=256
bins=() files=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --kernel) kernel=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --script) script=$2; shift 2 ;;
    --bin) bins+=("$2"); shift 2 ;;
    --file) files+=("$2"); shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --memory) memory_mib=$2; shift 2 ;;
    *) echo "run-vm: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -n "$kernel" && -n "$work" && -n "$script" ]] || { echo "run-vm: --kernel, --work and --script are required" >&2; exit 2; }
[[ -f "$kernel/vmlinuz" ]] || { echo "run-vm: no $kernel/vmlinuz (run fetch-kernel.sh first)" >&2; exit 2; }
[[ -f "$script" ]] || { echo "run-vm: no script $script" >&2; exit 2; }
busybox=$(command -v busybox || true)
[[ -n "$busybox" ]] && file -L "$busybox" 2>/dev/null | grep -q 'statically linked' \
  || busybox=/bin/busybox
[[ -x "$busybox" ]] || { echo "run-vm: busybox-static is not installed" >&2; exit 2; }

rm -rf "$work/root" "$work/out"
mkdir -p "$work/root"/{bin,sbin,dev,proc,sys,tmp,etc,opt/bin,modules} "$work/out"
root="$work/root"
cp "$busybox" "$root/bin/busybox"
cp "$kernel"/modules/{can-dev,can,can-raw,vcan}.ko "$root/modules/"

# Copies a program and the shared libraries ldd names (at the same absolute paths), without
# their debug sections: the initramfs lives in the VM's RAM, and the RelWithDebInfo host
# binary alone is ~90 MB with them (it no longer unpacked into 256 MiB).
install_program() {
  local src=$1 dest=$2
  strip --strip-debug -o "$root$dest" "$src" 2>/dev/null || cp "$src" "$root$dest"
  chmod +x "$root$dest"
  local lib
  for lib in $(ldd "$src" 2>/dev/null | awk '/=> \// {print $3} /^\t\/[^ ]+/ {print $1}'); do
    if [[ ! -e "$root$lib" ]]; then
      mkdir -p "$root$(dirname "$lib")"
      strip --strip-debug -o "$root$lib" "$(readlink -f "$lib")" 2>/dev/null || cp -L "$lib" "$root$lib"
    fi
  done
}
for tool in cansend candump cangen; do
  path=$(command -v "$tool" || true)
  [[ -n "$path" ]] || { echo "run-vm: can-utils ($tool) is not installed" >&2; exit 2; }
  install_program "$path" "/opt/bin/$tool"
done
for b in "${bins[@]}"; do
  [[ -x "$b" ]] || { echo "run-vm: --bin $b is not an executable" >&2; exit 2; }
  install_program "$b" "/opt/bin/$(basename "$b")"
done
for f in "${files[@]}"; do
  src=${f%%=*} dest=${f#*=}
  [[ -e "$src" ]] || { echo "run-vm: --file $src does not exist" >&2; exit 2; }
  mkdir -p "$root$(dirname "$dest")"
  cp -r "$src" "$root$dest"
done
cp "$script" "$root/tests.sh"

cat > "$root/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/opt/bin:/bin:/sbin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
for m in can-dev can can-raw vcan; do
  insmod /modules/$m.ko || echo "GRANULAR-VM: insmod $m failed"
done
ip link set lo up
ip link add dev vcan0 type vcan && ip link set up vcan0
echo "GRANULAR-VM: booted, running tests"
cd /tmp
sh /tests.sh
rc=$?
if [ "$rc" = 0 ]; then echo "GRANULAR-VM-RESULT: PASS"; else echo "GRANULAR-VM-RESULT: FAIL rc=$rc"; fi
sync
poweroff -f
INIT
chmod +x "$root/init"

( cd "$root" && find . | cpio -o -H newc --quiet | gzip -1 ) > "$work/initramfs.cpio.gz"

console="$work/console.log"
set +e
timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 -accel tcg -m "$memory_mib" -nographic \
  -no-reboot -kernel "$kernel/vmlinuz" -initrd "$work/initramfs.cpio.gz" \
  -append "console=ttyS0 panic=-1 loglevel=3 quiet" </dev/null >"$console" 2>&1
qemu_rc=$?
set -e
tr -d '\r' < "$console" > "$console.tmp" && mv "$console.tmp" "$console"
cat "$console"

# Extract files the guest printed.
awk -v out="$work/out" '
  /^GRANULAR-VM-FILE-BEGIN / { name = $2; file = out "/" name; printf "" > file; next }
  /^GRANULAR-VM-FILE-END / { close(file); name = ""; next }
  name != "" { print >> file }
' "$console"

if grep -q '^GRANULAR-VM-RESULT: PASS' "$console"; then
  exit 0
elif grep -q '^GRANULAR-VM-RESULT: FAIL' "$console"; then
  exit 1
fi
echo "run-vm: the VM did not report a result (qemu exit $qemu_rc; timeout ${timeout_s}s)" >&2
exit 3
