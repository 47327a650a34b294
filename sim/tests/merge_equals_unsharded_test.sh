#!/usr/bin/env bash
# A study run as three shards and merged equals the same study run whole, every number: the
# summary.json by value, table.md and trials.csv as text (tools/compare_summaries.py; the wall
# times and the shard bookkeeping, which differ by design, are masked).
#   merge_equals_unsharded_test.sh <phasesync-sim> <python3> <compare_summaries.py> <work dir>
set -euo pipefail
sim="$1" python="$2" compare="$3" work="$4"
rm -rf "$work"
mkdir -p "$work"
run=(consistency --harness --quiet --duration 2 --trials-limit 3)
"$sim" "${run[@]}" --out "$work/whole"
for k in 1 2 3; do
  "$sim" "${run[@]}" --shard "$k/3" --out "$work/shard$k"
done
"$sim" merge --quiet "$work/shard1" "$work/shard2" "$work/shard3" --out "$work/merged"
"$python" "$compare" "$work/whole" "$work/merged" --ignore-key shards_merged \
  | tee "$work/compare.txt"
# The comparison must have covered the summary and the trials, not an empty tree.
for f in summary.json table.md trials.csv; do
  grep -q "$f" "$work/compare.txt" || { echo "FAIL: $f was not compared" >&2; exit 1; }
done
grep -Eq '"phase_mae_deg": [0-9]' "$work/merged/summary.json" \
  || { echo "FAIL: the merged summary holds no phase MAE" >&2; exit 1; }
rm -rf "$work"
echo "merge of 3 shards equals the unsharded run"
