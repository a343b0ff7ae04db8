#!/bin/bash
# Test-seed evaluation for journal §18: the four SAC methods on tuned.pbtxt at the same
# budget of 1,500 episodes, seeds 1-3. Each run's checkpoint is the best of its 500, 1,000 and
# 1,500-episode validations (the first on a tie), read from its validation.csv; the attention
# runs (runs/ah-s*, runs/ah-cemrrl-s*) trained on to 3,000, so theirs come from kept/.
# Run from anywhere; run folders are read from runs/ at the repository's root.
#   tools/eval_no_attention.sh
set -e
cd "$(dirname "$0")/.."
B=${B:-build/bin/cemrrl}
D=docs/results/no-attention
SEEDS=${SEEDS:-1 2 3}
best_within() {  # run folder, last episode -> the checkpoint of its best validation up to then
  local ep
  ep=$(awk -F, -v last="$2" 'NR > 1 && $1 <= last && $4 > best { best = $4; ep = $1 } END { print ep }' "$1/validation.csv")
  if [ -f "$1/kept/ckpt-$ep.ckpt" ]; then echo "$1/kept/ckpt-$ep.ckpt"; else echo "$1/checkpoints/ckpt-$ep.ckpt"; fi
}
ev() { local name=$1; shift; nice $B eval "$@" --out $D/$name --force 2>&1 | grep '^| ' | grep -v '^| method\|^|---' ; }
for m in mrsac:mlp-mr-sac-s cemrrl:mlp-cemrrl-s mrsac-att:ah-s cemrrl-att:ah-cemrrl-s; do
  tag=${m%%:*}; pre=${m#*:}
  C=""; for s in $SEEDS; do c=$(best_within runs/${pre}$s 1500); echo "$tag seed $s: $c"; C="$C --checkpoint $c"; done
  ev eval-$tag $C --humans 5,7,9 --episodes 1000
  ev eval5k-$tag $C --humans 5 --episodes 5000
done
