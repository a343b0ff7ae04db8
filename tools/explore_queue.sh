#!/usr/bin/env bash
# From-scratch exploration study (docs/results/exploration/README.md): MR-SAC and CEMRRL on
# shaped.pbtxt, seeds 1-8, 20,000 episodes, one run at a time, niced; resumable.
set -u
cd "$(dirname "$0")/.."
BIN=${BIN:-build/bin/cemrrl}
for seed in 1 2 3 4 5 6 7 8; do
  for algo in mr-sac cemrrl; do
    out=runs/explore/shaped-$algo-s$seed
    [ -f "$out/DONE" ] && continue
    args=(train --inproc --config deploy/configs/shaped.pbtxt --algo $algo --set seed=$seed
          --keep-checkpoints 1)
    if [ -f "$out/checkpoints/latest.ckpt" ]; then
      args+=(--resume "$out/checkpoints/latest.ckpt")
    else
      args+=(--out "$out")
    fi
    echo "$(date -u +%FT%TZ) start $out" >> runs/explore/queue.log
    nice -n 19 "$BIN" "${args[@]}" > "$out.log" 2>&1
    rc=$?
    echo "$(date -u +%FT%TZ) end $out rc=$rc" >> runs/explore/queue.log
    [ $rc -eq 0 ] && touch "$out/DONE" || exit $rc
  done
done
