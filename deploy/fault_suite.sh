#!/usr/bin/env bash
# Injects the faults a distributed run must survive or report, one short loopback run
# each (deploy/configs/smoke.pbtxt, 2 actors), and prints the table
#   fault | survived | finished episodes produced / ingested / lost | rolled back | exit
# from each run's summary.txt. The quick cases also run in ctest
# (tests/deploy/distributed_restart_test.cc, distributed_loopback_test.cc,
# distributed_security_test.cc); this script adds the slow ones and puts the figures
# side by side.
#
# Usage: bash deploy/fault_suite.sh [BUILD_DIR]   (default build/; the full-disk case
# needs root for a 3 MiB tmpfs and is skipped otherwise, the slow-disk case the tests'
# fsync shim, tests/deploy/slow_fsync.cc). Every run stays on 127.0.0.1,
# DDS domains 200-209, and is bounded by --max-seconds.
set -uo pipefail
cd "$(dirname "$0")/.."
BIN="${1:-build}/bin/cemrrl"
SLOW_FSYNC="${1:-build}/tests/deploy/libcemrrl_slow_fsync.so"  # built with the tests
[ -x "$BIN" ] || { echo "fault_suite: no $BIN (build first: bash deploy/setup.sh)" >&2; exit 2; }
WORK=$(mktemp -d /tmp/cemrrl-faults.XXXXXX)
CONFIG=deploy/configs/smoke.pbtxt
ROWS=()

# run_case NAME DOMAIN RUNS_DIR ACTION [extra launch flags...]
# ACTION runs 4 s into the run with $RUN_DIR set; the launcher gets SIGTERM 10 s later.
# CASE_ENV (VAR=value ...) is the environment of the launcher and its children.
run_case() {
  local name=$1 domain=$2 runs=$3 action=$4
  shift 4
  local run="faults-$domain"
  RUN_DIR="$runs/$run"
  env ${CASE_ENV:-} "$BIN" launch --config "$CONFIG" --actors 2 --episodes 100000 --run-id "$run" \
    --runs-dir "$runs" --domain "$domain" --eval-episodes 0 --max-seconds 60 \
    --set train.checkpoint_every_episodes=5 "$@" >"$WORK/$run.log" 2>&1 &
  local launcher=$!
  sleep 4
  eval "$action"
  sleep 10
  kill -TERM "$launcher" 2>/dev/null
  wait "$launcher"
  local rc=$?
  local s="$RUN_DIR/summary.txt"
  local get
  get() { grep -m1 "^$1=" "$s" 2>/dev/null | cut -d= -f2; }
  local survived="no"
  [ "$rc" -eq 0 ] || [ "$rc" -eq 3 ] && survived="yes"
  [ -f "$s" ] || survived="no (no summary)"
  ROWS+=("| $name | $survived | $(get episodes_produced) / $(get episodes_ingested) / $(get episodes_lost) | $(get episodes_rolled_back) | $rc |")
  echo "fault_suite: $name: exit $rc ($(grep -a -m1 'data lost\|restarting from' "$WORK/$run.log" | cut -c1-160))" >&2
}

pid_of() { awk -v n="$1" '$1==n{print $2}' "$RUN_DIR/processes.txt"; }

run_case "none (SIGTERM to the launcher after 14 s)" 200 "$WORK/runs" ":"
run_case "actor killed (SIGKILL)" 201 "$WORK/runs" 'kill -KILL $(pid_of actor-1)'
run_case "learner killed (SIGKILL)" 202 "$WORK/runs" 'kill -KILL $(pid_of learner-both)'
run_case "learner stopped by a stray SIGTERM" 203 "$WORK/runs" 'kill -TERM $(pid_of learner-both)'
run_case "learner stalled 5 s (SIGSTOP, inside the 10 s lease)" 204 "$WORK/runs" \
  'p=$(pid_of learner-both); kill -STOP $p; sleep 5; kill -CONT $p'
run_case "learner stalled 15 s (SIGSTOP, past the lease)" 205 "$WORK/runs" \
  'p=$(pid_of learner-both); kill -STOP $p; sleep 15; kill -CONT $p'
if [ -f "$SLOW_FSYNC" ]; then
  CASE_ENV="LD_PRELOAD=$(realpath "$SLOW_FSYNC") CEMRRL_SLOW_FSYNC_MS=2000" \
    run_case "slow disk (every fsync 2 s: 6 s per checkpoint)" 207 "$WORK/runs" ":"
fi
if [ "$(id -u)" -eq 0 ]; then
  mkdir -p "$WORK/small"
  if mount -t tmpfs -o size=3m tmpfs "$WORK/small" 2>/dev/null; then
    run_case "full disk (3 MiB tmpfs run folder)" 206 "$WORK/small" ":"
    umount "$WORK/small"
  fi
fi

echo
echo "| fault | survived | finished episodes produced / ingested / lost | rolled back by restarts | exit |"
echo "|---|---|---|---|---|"
printf '%s\n' "${ROWS[@]}"
echo
echo "exit: 0 = nothing lost, 3 = finished but lost (counted above), 1 = failed, 2 = bad input."
echo "logs and run folders: $WORK"
