#!/usr/bin/env bash
# The planners on the held-out variations at 5 pedestrians (docs/results/planner/README.md):
# sudden stop, reversal, faster and larger pedestrians; the oracle on 1,000 test episodes,
# the perceived planners on EPISODES. Usage: tools/planner_variations.sh [EPISODES]
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-200}
BIN=${BIN:-build/bin/cemrrl}
D=docs/results/planner
TRACKER=(--perceived-filter 0.2 --perceived-prediction measured_velocity --perceived-self-along-heading)
for sc in sudden_stop reversal 'circle_crossing(human_v_pref=1.3)' 'circle_crossing(human_radius=0.4)'; do
  d=$(echo "$sc" | tr '()_=.' '  - -' | tr -s ' ' | sed 's/ *$//; s/ /-/g')
  "$BIN" eval --oracle --scenario "$sc" --humans 5 --episodes 1000 --out $D/eval-oracle-$d --force
  "$BIN" eval --planner cv --planner orca "${TRACKER[@]}" --scenario "$sc" --humans 5 \
    --episodes "$episodes" --out $D/eval-planners-$d --force
done
