#!/usr/bin/env bash
# The planner rows of docs/results/planner/README.md on the test seeds. Each row is skipped when
# its folder already holds an evaluation over the same number of episodes, so an interrupted
# run picks up where it stopped. Usage:
#   tools/planner_eval.sh table [EPISODES]       5 / 7 / 9 pedestrians
#   tools/planner_eval.sh variations [EPISODES]  sudden stop, reversal, faster, larger (5 peds)
# The oracle always plays 1,000 episodes; the perceived planners (cv, orca) play EPISODES
# (default 1,000), each robot tracking what it perceives as tuned.pbtxt's policies do.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:?usage: tools/planner_eval.sh table|variations [EPISODES]}
episodes=${2:-1000}
BIN=${BIN:-build/bin/cemrrl}
D=docs/results/planner
TRACKER=(--perceived-filter 0.2 --perceived-prediction measured_velocity --perceived-self-along-heading)

# eval OUT EPISODES ARGS...: one evaluation, unless OUT already holds one over EPISODES.
eval_once() {
  local out=$1 n=$2; shift 2
  if grep -q -- "--episodes $n " "$out/eval.md" 2>/dev/null; then
    echo "skip $out (already $n episodes)"; return
  fi
  "$BIN" eval "$@" --episodes "$n" --out "$out" --force
}

case $mode in
  table)
    eval_once $D/eval-oracle 1000 --oracle --humans 5,7,9
    for crowd in cv orca; do
      eval_once $D/eval-planner-$crowd "$episodes" --planner $crowd "${TRACKER[@]}" --humans 5,7,9
    done ;;
  variations)
    for sc in sudden_stop reversal 'circle_crossing(human_v_pref=1.3)' 'circle_crossing(human_radius=0.4)'; do
      d=$(echo "$sc" | tr '()_=.' '  - -' | tr -s ' ' | sed 's/ *$//; s/ /-/g')
      eval_once $D/eval-oracle-$d 1000 --oracle --scenario "$sc" --humans 5
      eval_once $D/eval-planners-$d "$episodes" --planner cv --planner orca "${TRACKER[@]}" \
        --scenario "$sc" --humans 5
    done ;;
  *) echo "tools/planner_eval.sh: unknown mode '$mode' (table or variations)" >&2; exit 2 ;;
esac
