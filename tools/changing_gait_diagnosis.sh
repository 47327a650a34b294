#!/bin/sh
# The changing-gait diagnosis of docs/changing-gait.md: the kinematic human's cadence ramps,
# steps and stop-go through the whole chain (phasesync-sim human), and the TUM walks
# (phasesync-real-eval), each split by tools/phase_error_breakdown.py into fallback, lag after a
# change, offset with cadence and residual. Extra arguments go to both programs (estimator
# overrides, e.g. --set coupling_gain=4).
#   tools/changing_gait_diagnosis.sh BUILD_DIR OUT_DIR [real-eval args...]
set -eu
build=$1
out=$2
shift 2
here=$(dirname "$0")
sim=$build/sim/phasesync-sim
mkdir -p "$out"
# name | cadences | segment s | ramp s | amplitude variants (empty: variant 0)
for spec in "ramp5|0.6,1.4|25|5|" "ramp10|0.6,1.4|30|10|" "ramp20|0.6,1.4|40|20|" \
  "ramp_down10|1.4,0.6|30|10|" "steps|1.0,1.3,1.0,0.8,1.0|20|0.5|" \
  "amplitude|1,1,1,1|20|2|0,16,0,8"; do
  IFS='|' read -r name cadences segment ramp variants <<SPEC
$spec
SPEC
  "$sim" human --quiet --overwrite --repeats 1 --cadences "$cadences" --segment-s "$segment" \
    --cadence-ramp-s "$ramp" ${variants:+--variants "$variants"} --out "$out/$name" "$@"
  echo "## $name (cadences $cadences, segments $segment s, changes over $ramp s, then a 5 s standstill)"
  sed -n '7,9p' "$out/$name/table.md"
  python3 "$here/phase_error_breakdown.py" "$out/$name/series_repeat0.csv" --skip-s 5 \
    --json "$out/$name/breakdown.json"
done
"$build/sim/phasesync-real-eval" --quiet --overwrite --no-chain "$here"/../data/real/walk_*.csv \
  --out "$out/real" "$@"
echo "## TUM walks (recorded hip, fitted offset)"
grep -E 'pooled|walk_mix' "$out/real/table.md"
python3 "$here/phase_error_breakdown.py" "$out/real/samples.csv" --json "$out/real/breakdown.json"
