#!/usr/bin/env bash
# The Slurm scripts (scripts/slurm/, docs/scale-out.md) on a real single-node Slurm started here:
#  - munged, slurmctld and slurmd of our own, every path and socket in a temporary directory and
#    ports away from Slurm's defaults, so nothing touches a Slurm or munge already on the machine;
#  - a 4-shard grid sweep plus its merge (submit-study.sh): the merged summary.json equals a
#    single-process run's byte for byte, the wall-time lines and the merge's shard count aside;
#  - one shard re-run alone and cancelled mid-run: its merge job never runs, a merge refuses the
#    sweep with one line and writes nothing, and submitting that shard alone again completes it.
# The daemons are stopped by their process ids in an EXIT trap, so a failing test stops them too.
# Exit 77 (a skip) when slurm-wlm or munge is not installed.
#   slurm_test.sh <phasesync-sim> <scripts/slurm dir> <work dir>
set -euo pipefail
sim=$(realpath "$1") slurm_scripts=$(realpath "$2") work=$3
for tool in munged slurmctld slurmd sbatch squeue sinfo scancel; do
  if ! command -v "$tool" > /dev/null; then
    echo "PHASESYNC_TEST_SKIPPED: $tool not found (./scripts/install-deps.sh --cluster)"
    exit 77
  fi
done
start=$SECONDS
rm -rf "$work"
mkdir -p "$work"
S=$(realpath "$work")
daemons=()  # "name pidfile" of what this test started
mrun=""
stop_daemons() {
  local rc=$? entry pid file left=()
  # Our jobs first, so that no slurmstepd outlives slurmd; then the daemons, newest first.
  [ -n "${SLURM_CONF:-}" ] && timeout 5 scancel --quiet --user "$(id -un)" 2> /dev/null || true
  for ((i = ${#daemons[@]} - 1; i >= 0; i--)); do
    file=${daemons[i]#* }
    pid=$(cat "$file" 2> /dev/null || true)
    [ -n "$pid" ] && kill "$pid" 2> /dev/null && left+=("$pid")
  done
  for pid in "${left[@]}"; do
    for _ in $(seq 100); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2> /dev/null; then
      echo "slurm_test: pid $pid did not stop on SIGTERM; killing it" >&2
      kill -9 "$pid" 2> /dev/null || true
    fi
  done
  if [ "$rc" -ne 0 ]; then
    for log in "$S"/slurmctld.log "$S"/slurmd.log "$S"/*run/logs/*.out; do
      [ -f "$log" ] && { echo "--- $log (last lines)"; tail -n 15 "$log"; }
    done
  else
    rm -rf "$S"
  fi
  [ -n "${mrun:-}" ] && rm -rf "$mrun"
  exit "$rc"
}
trap stop_daemons EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# munge with a fresh key and its own socket (never /etc/munge or /run/munge).
# The socket in a short temporary path: a Unix socket's path has at most 107 bytes, and the build
# tree's may be longer.
mrun=$(mktemp -d "${TMPDIR:-/tmp}/phasesync-munge.XXXXXX")
chmod 700 "$mrun"
mkdir -m 700 "$S/munge"
dd if=/dev/urandom of="$S/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$S/munge/munge.key"
munged --key-file="$S/munge/munge.key" --socket="$mrun/munge.socket" \
  --pid-file="$mrun/munged.pid" --log-file="$S/munge/munged.log" \
  --seed-file="$S/munge/munged.seed" --force
daemons+=("munged $mrun/munged.pid")

# Two free TCP ports, so that runs of this test (or another Slurm) side by side do not collide.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')
host=$(hostname -s)
user=$(id -un)
mkdir -p "$S/state" "$S/spool"
cat > "$S/slurm.conf" << CONF
ClusterName=phasesynctest
SlurmctldHost=$host
SlurmUser=$user
SlurmdUser=$user
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$mrun/munge.socket
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$S/slurm.conf
slurmctld -f "$SLURM_CONF"
daemons+=("slurmctld $S/slurmctld.pid")
slurmd -f "$SLURM_CONF"
daemons+=("slurmd $S/slurmd.pid")
for _ in $(seq 150); do
  [ "$(sinfo -h -o %t 2> /dev/null)" = idle ] && break
  sleep 0.2
done
[ "$(sinfo -h -o %t)" = idle ] || fail "the node is not idle after 30 s: $(sinfo -h -o %t)"
echo "slurm up after $((SECONDS - start)) s (ports $ctld_port, $slurmd_port)"

# wait_jobs ID...: until none of the jobs is in the queue (at most 60 s).
wait_jobs() {
  for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$(IFS=,; echo "$*")" 2> /dev/null)" ] && return 0
    sleep 0.1
  done
  fail "jobs $* still queued after 60 s: $(squeue -j "$(IFS=,; echo "$*")")"
}
# job_ids OUTPUT: the two ids submit-study.sh printed.
job_ids() {
  shard_job=$(sed -n 's/^shards: job \([0-9]*\) .*/\1/p' <<< "$1")
  merge_job=$(sed -n 's/^merge: job \([0-9]*\) .*/\1/p' <<< "$1")
  [ -n "$shard_job" ] && [ -n "$merge_job" ] || fail "no job ids in: $1"
}
# summary DIR: summary.json without its wall times and the merge's shard count.
summary() {
  grep -v -e '"wall_time_s"' -e '"shards_merged"' "$1/summary.json"
}

# Long enough walks (about 1.5 s a shard) that shard 3 is reliably cancelled while it runs.
study=(grid --harness --duration 60 --trials-limit 8 --no-csv --seed 3)
# One worker thread, as each shard (study-shards.sbatch: its --cpus-per-task): summary.json records it.
"$sim" "${study[@]}" --quiet --threads 1 --out "$S/whole"

out=$("$slurm_scripts/submit-study.sh" --shards 4 --time 5 --sim "$sim" "$S/run" "${study[@]}")
echo "$out"
job_ids "$out"
wait_jobs "$shard_job" "$merge_job"
[ -f "$S/run/merged/COMPLETE" ] || fail "the merge job wrote no complete $S/run/merged"
diff <(summary "$S/whole") <(summary "$S/run/merged") \
  || fail "the merged summary.json differs from the single-process run's"
grep -q '"shards_merged": 4' "$S/run/merged/summary.json" || fail "the merge did not count 4 shards"
[ "$(grep -c . <(summary "$S/whole"))" -gt 20 ] || fail "the compared summary is nearly empty"
echo "4 shards + merge on Slurm = the single-process run ($((SECONDS - start)) s)"

# Shard 3 fails: the others are done, shard 3 is re-run alone and cancelled while it runs.
mkdir -p "$S/rerun"
cp -r "$S/run"/shard-{1,2,4} "$S/rerun/"
out=$("$slurm_scripts/submit-study.sh" --shards 4 --only 3 --sim "$sim" "$S/rerun" "${study[@]}")
job_ids "$out"
for _ in $(seq 3000); do  # its staging directory appears as it starts (at most 30 s)
  [ -d "$S/rerun/shard-3.incomplete" ] || [ -d "$S/rerun/shard-3" ] && break
  sleep 0.01
done
[ -d "$S/rerun/shard-3.incomplete" ] || fail "shard 3 was not seen running"
scancel --signal=KILL "$shard_job"
wait_jobs "$shard_job" "$merge_job"
[ ! -e "$S/rerun/shard-3" ] || fail "shard 3 finished before it was cancelled (too short a shard?)"
[ -d "$S/rerun/shard-3.incomplete" ] || fail "the cancelled shard 3 left no staging directory"
[ ! -e "$S/rerun/merged" ] || fail "a merge ran after a cancelled shard"
if "$sim" merge --quiet "$S"/rerun/shard-{1,2,3,4} --out "$S/rerun/merged" 2> "$S/refused.txt"; then
  fail "merge accepted a sweep whose shard 3 was killed"
fi
[ "$(wc -l < "$S/refused.txt")" -eq 1 ] || fail "the refusal is not one line: $(cat "$S/refused.txt")"
grep -q "shard-3" "$S/refused.txt" || fail "the refusal does not name shard 3: $(cat "$S/refused.txt")"
[ ! -e "$S/rerun/merged" ] || fail "the refused merge left $S/rerun/merged"
echo "killed shard refused: $(cat "$S/refused.txt")"
out=$("$slurm_scripts/submit-study.sh" --shards 4 --only 3 --sim "$sim" "$S/rerun" "${study[@]}")
job_ids "$out"
wait_jobs "$shard_job" "$merge_job"
[ -f "$S/rerun/merged/COMPLETE" ] || fail "resubmitting shard 3 did not complete the sweep"
diff <(summary "$S/whole") <(summary "$S/rerun/merged") \
  || fail "the sweep completed by the re-run shard differs from the single-process run"
echo "shard 3 resubmitted alone: the sweep completes and equals the single-process run"
echo "slurm test passed in $((SECONDS - start)) s"
