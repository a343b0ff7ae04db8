#!/usr/bin/env bash
# The oracle's ceiling sweep (docs/results/planner/README.md): horizon x samples on
# validation seeds at 9 pedestrians, until success stops rising. Usage:
#   tools/planner_sweep.sh OUT_CSV [EPISODES]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: tools/planner_sweep.sh OUT_CSV [EPISODES]}
episodes=${2:-100}
BIN=${BIN:-build/bin/cemrrl}
echo "horizon,samples,success_pct,collision_pct,timeout_pct,nav_time_s,afe_m,seconds" > "$out"
for h in 8 12 20 28; do
  for n in 64 256 1024; do
    start=$(date +%s)
    row=$("$BIN" eval --oracle --humans 9 --episodes "$episodes" --seed 2000000000 \
      --planner-horizon "$h" --planner-samples "$n" --planner-formation-cost 0.3 \
      --out "$(dirname "$out")/sweep-h$h-n$n" --force 2>/dev/null | grep '^| Oracle')
    end=$(date +%s)
    # | method | peds | episodes | success | collision | timeout | nav | afe |
    echo "$row" | awk -F'|' -v h="$h" -v n="$n" -v s="$((end - start))" '{
      split($5,a," "); split($6,b," "); split($7,c," "); split($8,d," "); split($9,e," ");
      printf "%s,%s,%s,%s,%s,%s,%s,%.1f\n", h, n, a[1], b[1], c[1], d[1], e[1], s }' >> "$out"
  done
done
