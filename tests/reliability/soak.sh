#!/usr/bin/env bash
# Soak: N requests (default 500) of a random suite on the in-process simulated cell under
# AddressSanitizer + UndefinedBehaviorSanitizer (the host-asan preset, LeakSanitizer on).
# Fails on any sanitizer report, a failed run, or a drift in accuracy (the within-tolerance
# rate of the last fifth of the runs below that of the first fifth by more than 5 points).
# Too slow for CI here (a simulated dispense takes tens of wall seconds, more under ASan):
# run it by hand:  tests/reliability/soak.sh [N] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
n="${1:-500}"
out="${2:-build/soak}"
mkdir -p "$out"
cmake --preset host-asan >/dev/null
cmake --build --preset host-asan --target granular
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
build/host-asan/bin/granular bench --suite "random:${n}:7" --strategy gpr --json \
  --store "$out/soak-store.sqlite" --out "$out" >"$out/soak.json" 2>"$out/soak.err" || {
  echo "soak: granular bench failed; see $out/soak.err" >&2
  tail -n 30 "$out/soak.err" >&2
  exit 1
}
if grep -qE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:" "$out/soak.err"; then
  echo "soak: sanitizer report in $out/soak.err" >&2
  exit 1
fi
python3 - "$out/soak.json" <<'PY'
import json, sys
rows = json.load(open(sys.argv[1]))["requests"]
failed = [r for r in rows if not r["completed"]]
fifth = max(1, len(rows) // 5)
rate = lambda rs: sum(r["within_tolerance"] for r in rs) / len(rs)
first, last = rate(rows[:fifth]), rate(rows[-fifth:])
print(f"soak: {len(rows)} runs, {len(failed)} failed, within tolerance {rate(rows):.3f} "
      f"(first fifth {first:.3f}, last fifth {last:.3f})")
sys.exit(1 if failed or last < first - 0.05 else 0)
PY
