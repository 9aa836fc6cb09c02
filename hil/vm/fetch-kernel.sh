#!/usr/bin/env bash
# fetch-kernel.sh OUT_DIR
#
# Fetches Debian's current amd64 kernel package (the one `apt-cache depends
# linux-image-amd64` names) with `apt-get download` (no installation, no root needed beyond
# apt's cache being readable) and extracts into OUT_DIR:
#   OUT_DIR/vmlinuz                   the kernel image
#   OUT_DIR/modules/{can-dev,can,can-raw,vcan}.ko   the SocketCAN modules (uncompressed)
#   OUT_DIR/kernel-version            e.g. 6.1.0-58-amd64
# The .deb itself is deleted afterwards. Idempotent: does nothing when OUT_DIR already holds
# the same kernel version. Fails (exit 1) with a message when apt cannot name or fetch it.
# The kernel is never committed: this runs in the build/test step (CTest fixture vm_kernel).
set -euo pipefail
out=${1:?usage: fetch-kernel.sh OUT_DIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)

pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
if [[ -z "$pkg" ]]; then
  echo "fetch-kernel: apt-cache does not name a kernel for linux-image-amd64 (run apt-get update?)" >&2
  exit 1
fi
version=${pkg#linux-image-}
if [[ -f "$out/kernel-version" && "$(cat "$out/kernel-version")" == "$version" && -f "$out/vmlinuz" \
      && -f "$out/modules/vcan.ko" ]]; then
  echo "fetch-kernel: $version already in $out"
  exit 0
fi

work=$(mktemp -d "$out/fetch.XXXXXX")
trap 'rm -rf "$work"' EXIT
( cd "$work" && apt-get download -q "$pkg" 2>&1 | grep -v 'unsandboxed' || true )
deb=$(ls "$work"/*.deb 2>/dev/null | head -n1 || true)
if [[ -z "$deb" ]]; then
  echo "fetch-kernel: apt-get download $pkg failed" >&2
  exit 1
fi
dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$work" --wildcards \
  "./boot/vmlinuz-$version" \
  "./lib/modules/$version/kernel/drivers/net/can/dev/can-dev.ko" \
  "./lib/modules/$version/kernel/net/can/can.ko" \
  "./lib/modules/$version/kernel/net/can/can-raw.ko" \
  "./lib/modules/$version/kernel/drivers/net/can/vcan.ko"
mkdir -p "$out/modules"
cp "$work/boot/vmlinuz-$version" "$out/vmlinuz"
find "$work/lib/modules" -name '*.ko' -exec cp {} "$out/modules/" \;
for m in can-dev can can-raw vcan; do
  [[ -f "$out/modules/$m.ko" ]] || { echo "fetch-kernel: $m.ko missing from $pkg" >&2; exit 1; }
done
echo "$version" > "$out/kernel-version"
echo "fetch-kernel: $pkg -> $out"
