#!/usr/bin/env bash
# `granular bench` on the in-process simulated cell with a short suite of each kind: every
# strategy in its own lane, a material preset, the world mismatches, the tuning stream and a
# CSV suite. The long runs of docs/results/ are reproduce.sh's; this checks the same paths
# end to end on a few requests. (The held-out suite and materials are left alone: no test
# runs on them.)
#   bench_short_suites.sh GRANULAR_BINARY
set -euo pipefail
granular="$1"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
check() {  # check FILE PYTHON-EXPRESSION MESSAGE: the expression over the JSON `j` must hold
  python3 - "$1" "$2" "$3" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
if not eval(sys.argv[2]):
    sys.exit(f"bench_short_suites: {sys.argv[3]} ({sys.argv[1]}: {sys.argv[2]})")
PY
}

# Every strategy, two requests, a fresh store trained first.
"$granular" bench --suite random:2:3 --strategy all --train-trials 15 --jobs 2 --out "$work/all" \
  --json > "$work/all.json"
check "$work/all.json" 'len(j["strategies"]) == 5' "five strategies"
check "$work/all.json" 'len({s["store_sha256_before"] for s in j["strategies"].values()}) == 1' \
  "every lane starts from the same trained store"
check "$work/all.json" 'all(s["store_trials_after"] > s["store_trials_before"] for s in j["strategies"].values())' \
  "every lane learned from its own runs"
check "$work/all.json" 'all(s["scored_by"] == "truth" for s in j["strategies"].values())' \
  "accuracy scored by the world's truth"
check "$work/all.json" 'set(j["improvement_vs"]) == {"baseline", "baseline-saturate", "gpr-no-pour"}' \
  "gpr compared with each comparison strategy"
check "$work/all.json" 'j["strongest_baseline"] in j["improvement_vs"]' "the strongest named"
check "$work/all.json" 'all(r["true_dispensed_mg"] is not None for r in j["requests"] if r["completed"])' \
  "every completed run has its true result"
[[ -f $work/all/report.html && -f $work/all/bench.json ]] || { echo "no report"; exit 1; }

# The world mismatches, on the trained store (the bench never writes to it).
content() { sqlite3 "$work/all/bench-store.sqlite" 'SELECT COUNT(*), COALESCE(MAX(id), 0) FROM trials; SELECT COUNT(*) FROM dispenses;' | tr '\n' ' '; }
before=$(content)
"$granular" bench --list-mismatches > "$work/mismatches.txt"
[[ $(wc -l < "$work/mismatches.txt") -ge 8 ]] || { echo "too few mismatches listed"; exit 1; }
"$granular" bench --suite random:1:4 --strategy gpr,oracle --mismatch all \
  --store "$work/all/bench-store.sqlite" --json > "$work/mismatch.json"
check "$work/mismatch.json" 'len(j["inputs"]["mismatches"]) >= 8' "--mismatch all applies every one"
check "$work/mismatch.json" 'j["requests"][0]["completed"]' "a dispense under every mismatch"
"$granular" bench --suite random:1:4 --strategy gpr --mismatch floor-colour,pan-off \
  --store "$work/all/bench-store.sqlite" --json > "$work/two.json"
check "$work/two.json" 'j["inputs"]["mismatches"] == ["floor-colour", "pan-off"]' "two mismatches"
[[ $(content) == "$before" ]] || {
  echo "bench_short_suites: the benches changed the trained store"; exit 1; }

# A material preset, the tuning stream, a CSV suite.
"$granular" bench --suite tuning:1:2 --strategy gpr,baseline --material coarse_salt \
  --train-trials 15 --json > "$work/salt.json"
check "$work/salt.json" 'j["inputs"]["material_name"] == "coarse_salt"' "the material in force"
check "$work/salt.json" 'j["requests"][0]["seed"] >> 56 == 2' "a tuning-stream world"
printf 'target_mg,container_mg,seed\n45,2400,77\n' > "$work/suite.csv"
"$granular" bench --suite "$work/suite.csv" --strategy gpr --store "$work/all/bench-store.sqlite" \
  --json > "$work/csv.json"
check "$work/csv.json" 'j["requests"][0]["seed"] == 77 and j["requests"][0]["within_tolerance"]' \
  "a CSV suite's own seed, landed"
echo "bench_short_suites: ok"
