#!/usr/bin/env bash
# Runs every bench whose results docs/results/ holds, from the current commit, and
# regenerates the tables of README.md and docs/results.md from them (`granular results`).
#
#   bash docs/results/reproduce.sh [--jobs N] [--only NAME[,NAME]] [--with-sweep]
#
# Needs a built tree (build/host/bin/granular) and a clean work tree: each run's command.txt
# names the commit, and the tables name each run's commit. Took 100 minutes here
# on two cores (--jobs 2: two benches at a time; each bench itself runs its strategies on
# one thread so the two share the cores). The stores the benches train in are not kept.
# The baseline's threshold sweep (baseline-sweep, about 20 minutes more) runs only with
# --with-sweep: its result is written into the code, so it is run when the baseline changes.
set -euo pipefail
cd "$(dirname "$0")/../.."
granular=build/host/bin/granular
jobs=2
only=""
sweep=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --jobs) jobs="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --with-sweep) sweep=1; shift ;;
    -h|--help) sed -n 2,13p "$0"; exit 0 ;;
    *) echo "reproduce.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ -x $granular ]] || { echo "reproduce.sh: build first ($granular is missing)" >&2; exit 2; }
if [[ -n $(git status --porcelain --untracked-files=no) ]]; then
  echo "reproduce.sh: the work tree has changes: commit them first (runs name their commit)" >&2
  exit 2
fi
commit=$(git rev-parse --short=12 HEAD)
subject=$(git log -1 --format=%s)

# name | arguments of `granular bench` (all write DIR with --out)
runs=()
[[ $sweep == 1 ]] && runs+=("baseline-sweep|--suite tuning:40 --scores 2:9:1 --jobs 2")
runs+=(
  "transfer-20|--suite transfer:20 --jobs 2"
  "heldout-200|--suite heldout:200 --strategy all --jobs 2"
  "paper|--suite paper --strategy all"
  "thin-50|--suite thin:50 --strategy all --jobs 2"
  "queue-20|--suite queue:20 --cell host/supervisor/cells/simulated-rack.yaml --train-trials 40"
  "queue-20-filled|--suite queue:20 --cell host/supervisor/cells/simulated-rack.yaml --train-trials 40 --source-mg 7500"
  "tol05-paper|--suite paper --strategy gpr --tolerance-mg 0.5"
  "tol05-heldout-200|--suite heldout:200 --strategy gpr --tolerance-mg 0.5"
  "small-100|--suite small:100 --strategy gpr --tolerance-mg 0.5"
  "paper-scoop-paper|--suite paper --strategy gpr --scoop-model paper"
)
for m in coarse_salt fine_powder_cohesive light_flakes heldout/glass_beads_fine heldout/granulated_sugar; do
  runs+=("material-${m#heldout/}|--suite paper --strategy all --material $m")
done
for m in $($granular bench --list-mismatches) all; do
  runs+=("mismatch-$m|--suite paper --strategy gpr --mismatch $m")
done

run_one() {
  # A bench that fails (or is stopped) leaves the committed run as it was.
  set -euo pipefail
  local name="$1" args="$2" dir="docs/results/$1"
  local tmp="$dir.tmp" cmd=bench
  [[ $name == baseline-sweep ]] && cmd=sweep-baseline
  rm -rf "$tmp" && mkdir -p "$tmp"
  echo "reproduce.sh: $name: granular $cmd $args" >&2
  local start=$SECONDS
  local command files
  if [[ $name == queue-* ]]; then
    # The queue runs through the dosing server and prints its JSON (no --out).
    # shellcheck disable=SC2086
    $granular $cmd $args --store "$tmp/store.sqlite" --json > "$tmp/queue.json"
    rm -rf "$tmp/store.sqlite"*
    command="granular $cmd $args --store STORE --json > docs/results/$name/queue.json"
    files="queue.json as the command printed it (the store not kept)"
  else
    # shellcheck disable=SC2086
    $granular $cmd $args --json --out "$tmp" > /dev/null
    rm -rf "$tmp/bench-store.sqlite"* "$tmp/lanes"
    command="granular $cmd $args --json --out docs/results/$name"
    files="bench.json, report.html and suite.csv as the command wrote them (the stores not kept)"
    [[ $name == transfer-* ]] && files="transfer.json and report.html as the command wrote them (its stores are scratch)"
  fi
  cat > "$tmp/command.txt" <<TXT
commit:  $commit ($subject)
date:    $(date -u +%Y-%m-%d)
command: $command
seconds: $((SECONDS - start)) (wall clock of this run; simulated times do not depend on it)
files:   $files
TXT
  rm -rf "$dir" && mv "$tmp" "$dir"
  echo "reproduce.sh: $name done in $((SECONDS - start)) s" >&2
}
export -f run_one
export granular commit subject

selected=()
for r in "${runs[@]}"; do
  name="${r%%|*}"
  if [[ -z $only || ",$only," == *",$name,"* ]]; then selected+=("$r"); fi
done
printf '%s\n' "${selected[@]}" | xargs -d '\n' -P "$jobs" -I{} bash -c 'r="$1"; run_one "${r%%|*}" "${r#*|}"' _ {}
$granular results
