#!/usr/bin/env bash
# The planner rows of the README's table (docs/results/planner/README.md) on the test seeds:
# the oracle at 1,000 episodes per density, the perceived planners (cv, orca) at EPISODES,
# each robot tracking what it perceives as tuned.pbtxt's policies do. Usage:
#   tools/planner_table.sh [EPISODES]
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-200}
BIN=${BIN:-build/bin/cemrrl}
D=docs/results/planner
TRACKER=(--perceived-filter 0.2 --perceived-prediction measured_velocity --perceived-self-along-heading)
"$BIN" eval --oracle --humans 5,7,9 --episodes 1000 --out $D/eval-oracle --force
for crowd in cv orca; do
  "$BIN" eval --planner $crowd "${TRACKER[@]}" --humans 5,7,9 --episodes "$episodes" \
    --out $D/eval-planner-$crowd --force
done
