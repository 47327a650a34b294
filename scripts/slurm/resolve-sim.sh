# Sourced by submit-study.sh and parallel-shards.sh: resolve_sim SCRIPT_NAME GIVEN prints the
# absolute path of the phasesync-sim binary (GIVEN, else phasesync-sim on PATH, else this
# checkout's build-release/sim/phasesync-sim), or exits 2 with a one-line message.
resolve_sim() {
  local sim=$2
  if [ -z "$sim" ]; then
    sim=$(command -v phasesync-sim ||
      echo "$(dirname "${BASH_SOURCE[0]}")/../../build-release/sim/phasesync-sim")
  fi
  [ -x "$sim" ] || { echo "$1: no phasesync-sim at $sim (give --sim PATH)" >&2; exit 2; }
  realpath "$sim"
}
