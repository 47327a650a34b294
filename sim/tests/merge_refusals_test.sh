#!/usr/bin/env bash
# merge reads only complete shards and every number in full (docs/summary-schema.md): each damaged copy of a
# good run is refused with a one-line message, and the refused merge leaves no --out.
#   merge_refusals_test.sh <phasesync-sim> <work dir>
set -euo pipefail
sim="$1" work="$2"
rm -rf "$work"
mkdir -p "$work"
"$sim" rollout --harness --quiet --rule RRC --warmup 1 --length 1 --out "$work/good"

# Rewrites COMPLETE with the files' present sizes, so the check after the mark is the one tested.
remark() {
  local dir="$1" tmp
  tmp="$(mktemp)"
  head -n 1 "$dir/COMPLETE" > "$tmp"
  tail -n +2 "$dir/COMPLETE" | while read -r _ name; do
    echo "$(stat -c %s "$dir/$name") $name" >> "$tmp"
  done
  mv "$tmp" "$dir/COMPLETE"
}

# expect_refusal <name> <expected text> : merges $work/<name> and checks the refusal.
expect_refusal() {
  local name="$1" text="$2"
  if "$sim" merge --quiet "$work/$name" --out "$work/merged_$name" 2> "$work/$name.err"; then
    echo "FAIL: merge accepted $name" >&2
    exit 1
  fi
  grep -qF -- "$text" "$work/$name.err" || {
    echo "FAIL: $name: expected '$text', got: $(cat "$work/$name.err")" >&2
    exit 1
  }
  [ "$(wc -l < "$work/$name.err")" -eq 1 ] || { echo "FAIL: $name: not one line" >&2; exit 1; }
  [ ! -e "$work/merged_$name" ] || { echo "FAIL: $name left an --out" >&2; exit 1; }
  echo "refused $name: $(cat "$work/$name.err")"
}

damage() {  # damage <name> <sed expression> <file> [remark]
  cp -r "$work/good" "$work/$1"
  sed -i "$2" "$work/$1/$3"
  [ "${4:-}" = remark ] && remark "$work/$1"
  return 0
}

# A cell "1.5garbage" read as 1.5 (std::stod): here the cadence column of the trial row.
damage garbage_cell 's/^\(0,0,rollout_RRC,RRC,0,1,0,\)1,/\11.5garbage,/' trials.csv remark
expect_refusal garbage_cell "column cadence: not a valid value: '1.5garbage'"
damage total_abc 's/^# total_trials=.*/# total_trials=abc/' trials.csv remark
expect_refusal total_abc "total_trials: expected an integer in [0, 100000000], got 'abc'"
# A curves.csv cut short: without the mark fixed, the mark catches it; with it, the row count.
cp -r "$work/good" "$work/curves_cut"
head -c -7 "$work/good/curves.csv" > "$work/curves_cut/curves.csv"
expect_refusal curves_cut "not a complete run (curves.csv is"
cp -r "$work/good" "$work/curves_rowless"
grep -v '^0,' "$work/good/curves.csv" > "$work/curves_rowless/curves.csv"
remark "$work/curves_rowless"
expect_refusal curves_rowless "0 curve rows for 1 trials"
# A bad rollouts/*.csv: refused (by its size in the mark), and no summary.json lands in --out.
cp -r "$work/good" "$work/bad_rollout"
echo "garbage" > "$work/bad_rollout/rollouts/rollout_RRC.csv"
expect_refusal bad_rollout "not a complete run (rollouts/rollout_RRC.csv is 8 bytes"
# No mark at all (a run still going or interrupted), and --out equal to the input.
cp -r "$work/good" "$work/unmarked"
rm "$work/unmarked/COMPLETE"
expect_refusal unmarked "not a complete run (no COMPLETE mark"
if "$sim" merge --quiet "$work/good" --out "$work/good" 2> "$work/self.err"; then
  echo "FAIL: merge into its own input was accepted" >&2
  exit 1
fi
grep -q "is one of the inputs" "$work/self.err"
"$sim" merge --quiet "$work/good" --out "$work/merged_good"
[ -f "$work/merged_good/COMPLETE" ]
echo "merge refusals: all refused, the undamaged run merges"
