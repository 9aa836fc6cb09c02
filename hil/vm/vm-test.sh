#!/usr/bin/env bash
# vm-test.sh RUN-VM-ARGS... [--check CMD ARGS...]
# CTest driver: runs run-vm.sh with the arguments before --check; when the guest passed and a
# --check command is given, runs it with the VM's work dir appended (host-side checks of
# what the guest printed, e.g. decoding a candump capture with the DBC).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
vm_args=() check=() work=""
while [[ $# -gt 0 ]]; do
  if [[ "$1" == --check ]]; then shift; check=("$@"); break; fi
  [[ "$1" == --work ]] && work=$2
  vm_args+=("$1"); shift
done
"$here/run-vm.sh" "${vm_args[@]}"
if [[ ${#check[@]} -gt 0 ]]; then
  echo "== host-side check: ${check[*]} $work"
  "${check[@]}" "$work"
fi
