#!/usr/bin/env bash
# Data-parallel PPO on 127.0.0.1 (docs/scale-out.md): two ranks of 4 environments against one
# process of 8, same seeds.
#  - the two ranks finish: the trainer itself checks after every update that both hold
#    bit-identical parameters, normalizers and random generator states (else it stops with an
#    error);
#  - their log.csv equals the one-process run's within a relative 1e-4 (float reduction order;
#    measured about 2e-5 on these 3 iterations);
#  - a checkpoint written at world size 2 resumes at 1 and one written at 1 resumes at 2, and the
#    two resumed iterations agree within the same bound;
#  - ranks configured differently, and a peer killed mid-run: a one-line error and a non-zero
#    exit within the Gloo timeout, and nothing half-written.
# Every second rank is started here and stopped by its pid in an EXIT trap, on failure too.
#   distributed_test.sh <phasesync-train> <work dir>
set -euo pipefail
train="$1" work="$2"
rm -rf "$work"
mkdir -p "$work"
started=()
cleanup() {
  local rc=$? pid
  for pid in "${started[@]}"; do kill -9 "$pid" 2> /dev/null || true; done
  for pid in "${started[@]}"; do wait "$pid" 2> /dev/null || true; done
  [ "$rc" -eq 0 ] && rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# Tiny runs: 8 environments in all, GRU 32 (--hidden, given apart), MLP 64-32, one thread each (2 cores, 2 ranks).
small=(--envs 8 --mlp 64,32 --steps 24 --curriculum-iterations 3 --checkpoint-every 1
  --threads 1 --torch-threads 1 --quiet --dist-timeout 20)
free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
# two_ranks NAME ARGS...: rank 1 in the background, rank 0 here; both must succeed.
two_ranks() {
  local name=$1 port pid rc0=0 rc1=0
  shift
  port=$(free_port)
  MASTER_ADDR=127.0.0.1 MASTER_PORT=$port WORLD_SIZE=2 RANK=1 \
    "$train" --distributed "$@" > "$work/$name.rank1.txt" 2>&1 &
  pid=$!
  started+=("$pid")
  MASTER_ADDR=127.0.0.1 MASTER_PORT=$port WORLD_SIZE=2 RANK=0 \
    "$train" --distributed "$@" > "$work/$name.rank0.txt" 2>&1 || rc0=$?
  wait "$pid" || rc1=$?
  [ "$rc0" -eq 0 ] && [ "$rc1" -eq 0 ] || {
    cat "$work/$name".rank*.txt >&2
    fail "$name: the ranks exited with $rc0 and $rc1"
  }
}
# same_losses A B FIRST_ROW: log.csv rows from FIRST_ROW on, the figures that do not depend on the
# machine, within the asserted bound.
same_losses() {
  python3 - "$1" "$2" "$3" << 'PY'
import csv, sys
a, b, first = list(csv.DictReader(open(sys.argv[1]))), list(csv.DictReader(open(sys.argv[2]))), int(sys.argv[3])
cols = ["samples", "mean_reward", "episodes", "policy_loss", "value_loss", "entropy", "kl", "action_std"]
ra = [r for r in a if int(r["iteration"]) >= first]
rb = [r for r in b if int(r["iteration"]) >= first]
assert ra and len(ra) == len(rb), f"{len(ra)} rows against {len(rb)}"
worst = 0.0
for x, y in zip(ra, rb):
    assert x["iteration"] == y["iteration"]
    for c in cols:
        u, v = float(x[c]), float(y[c])
        rel = abs(u - v) / max(abs(u), abs(v), 1e-6)
        worst = max(worst, rel)
        assert rel <= 1e-4, f"iteration {x['iteration']} {c}: {u} against {v}"
print(f"{len(ra)} iterations, largest relative difference {worst:.1e} (bound 1e-4)")
PY
}

"$train" "${small[@]}" --hidden 32 --iterations 3 --out "$work/one" > "$work/one.txt" 2>&1
two_ranks two "${small[@]}" --hidden 32 --iterations 3 --out "$work/two"
[ -f "$work/two/checkpoint/current/model.pt" ] || fail "rank 0 wrote no checkpoint"
[ "$(ls "$work")" = "$(printf '%s\n' one one.txt two two.rank0.txt two.rank1.txt)" ] \
  || fail "a rank other than 0 wrote files: $(ls "$work")"
# (An assignment, not inside echo's arguments: a failed comparison must stop the test.)
result=$(same_losses "$work/one/log.csv" "$work/two/log.csv" 1)
echo "world 2 against world 1: $result"

# Resume across world sizes: both from a 2-iteration checkpoint, to iteration 3.
"$train" "${small[@]}" --hidden 32 --iterations 2 --out "$work/from1" > /dev/null 2>&1
two_ranks from2 "${small[@]}" --hidden 32 --iterations 2 --out "$work/from2"
two_ranks resume_at2 "${small[@]}" --hidden 32 --iterations 3 --resume --out "$work/from1"
"$train" "${small[@]}" --hidden 32 --iterations 3 --resume --out "$work/from2" > "$work/resume_at1.txt" 2>&1
[ "$(tail -n 1 "$work/from2/log.csv" | cut -d, -f1)" = 3 ] || fail "the resume at world 1 did not reach iteration 3"
[ "$(tail -n 1 "$work/from1/log.csv" | cut -d, -f1)" = 3 ] || fail "the resume at world 2 did not reach iteration 3"
result=$(same_losses "$work/from1/log.csv" "$work/from2/log.csv" 3)
echo "resumed 1 -> 2 against 2 -> 1: $result"

# Ranks with different network sizes: both refuse at start-up, and write nothing.
port=$(free_port)
MASTER_ADDR=127.0.0.1 MASTER_PORT=$port WORLD_SIZE=2 RANK=1 \
  "$train" --distributed "${small[@]}" --hidden 16 --out "$work/mismatch" 2> "$work/mismatch1.txt" &
pid=$!
started+=("$pid")
rc0=0 rc1=0
MASTER_ADDR=127.0.0.1 MASTER_PORT=$port WORLD_SIZE=2 RANK=0 \
  "$train" --distributed "${small[@]}" --hidden 32 --out "$work/mismatch" 2> "$work/mismatch0.txt" || rc0=$?
wait "$pid" || rc1=$?
[ "$rc0" -ne 0 ] && [ "$rc1" -ne 0 ] || fail "mismatched ranks exited with $rc0 and $rc1"
for k in 0 1; do
  [ "$(wc -l < "$work/mismatch$k.txt")" -eq 1 ] || fail "rank $k: not one line: $(cat "$work/mismatch$k.txt")"
  grep -q "the ranks differ in their configuration" "$work/mismatch$k.txt" \
    || fail "rank $k: $(cat "$work/mismatch$k.txt")"
done
[ ! -e "$work/mismatch" ] || fail "the refused ranks wrote $work/mismatch"
echo "mismatched ranks refused: $(cat "$work/mismatch0.txt")"

# A peer killed mid-run: rank 0 stops with one line within the timeout (--dist-timeout 20; a
# closed connection is seen at once), and its last checkpoint resumes.
port=$(free_port)
MASTER_ADDR=127.0.0.1 MASTER_PORT=$port WORLD_SIZE=2 RANK=1 \
  "$train" --distributed "${small[@]}" --hidden 32 --iterations 1000 --out "$work/dead" > /dev/null 2>&1 &
peer=$!
started+=("$peer")
MASTER_ADDR=127.0.0.1 MASTER_PORT=$port WORLD_SIZE=2 RANK=0 \
  "$train" --distributed "${small[@]}" --hidden 32 --iterations 1000 --out "$work/dead" 2> "$work/dead0.txt" &
rank0=$!
started+=("$rank0")
for _ in $(seq 600); do
  [ -f "$work/dead/log.csv" ] && [ "$(wc -l < "$work/dead/log.csv")" -ge 3 ] && break
  sleep 0.05
done
[ "$(wc -l < "$work/dead/log.csv")" -ge 3 ] || fail "the run logged no 2 iterations in 30 s"
kill -9 "$peer"
killed_at=$SECONDS
rc=0
wait "$rank0" || rc=$?
waited=$((SECONDS - killed_at))
[ "$rc" -ne 0 ] || fail "rank 0 exited 0 after its peer was killed"
[ "$waited" -le 25 ] || fail "rank 0 took $waited s to stop (timeout 20 s)"
[ "$(wc -l < "$work/dead0.txt")" -eq 1 ] || fail "not one line: $(cat "$work/dead0.txt")"
grep -q "phasesync-train: rank 0: " "$work/dead0.txt" || fail "$(cat "$work/dead0.txt")"
at=$(tail -n 1 "$work/dead/log.csv" | cut -d, -f1)
"$train" "${small[@]}" --hidden 32 --iterations $((at + 1)) --resume --out "$work/dead" > "$work/dead_resume.txt" 2>&1 \
  || fail "the checkpoint left by the stopped run does not resume: $(cat "$work/dead_resume.txt")"
echo "peer killed: rank 0 stopped after $waited s: $(cat "$work/dead0.txt")"
echo "distributed PPO: all checks passed"
