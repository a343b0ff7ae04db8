#!/bin/bash
# Test-seed evaluation of the ablations on tuned.pbtxt (tracker_self_along_heading), at 5
# pedestrians: each variant's best.ckpt (of 500 and 1,000 episodes, by validation), and
# CEMRRL-Att's own 1,000-episode checkpoints (its best of the two on every seed) for its row.
# Run from anywhere; run folders are read from runs/ at the repository's root.
#   tools/eval_ablations.sh "1 2 3"
set -e
cd "$(dirname "$0")/.."
B=build/bin/cemrrl
D=docs/results/ablations
SEEDS=${1:-1 2}
ev() { local name=$1; shift; nice $B eval "$@" --humans 5 --out $D/$name --force 2>&1 | grep '^| ' | grep -v '^| method\|^|---' ; }
for n in 1000 5000; do
  for a in eb-pe nf-pe nf-eb; do
    R=""; for s in $SEEDS; do R="$R --runs runs/abl-ah-$a-s$s"; done
    ev ah-$a-$n $R --episodes $n
  done
  C=""; for s in $SEEDS; do C="$C --checkpoint runs/ah-cemrrl-s$s/kept/ckpt-1000.ckpt"; done
  ev ah-cemrrl-att-$n $C --episodes $n
done
