#!/bin/bash
# Test-seed evaluation of several seeds of each method on tuned.pbtxt, each run's best.ckpt
# (by validation): 1,000 and 5,000 test episodes at 5, 7 and 9 pedestrians, and the four
# variations at 5. One `cemrrl eval --runs` per table; the tables go to $D/eval-<method><encoder>...
# Run from anywhere; run folders are read from runs/ at the repository's root.
#   tools/eval_seeds.sh mrsac:ah-s cemrrl:ah-cemrrl-s     (runs/ah-s1..3, runs/ah-cemrrl-s1..3; journal §15)
#   SEEDS="1 2 3 4 5" SUFFIX=-5seeds tools/eval_seeds.sh mrsac:ah-s cemrrl:ah-cemrrl-s            (journal §16)
#   SEEDS="1 2 3 4 5 6 7 8" SUFFIX=-8seeds tools/eval_seeds.sh mrsac:ah-s cemrrl:ah-cemrrl-s      (journal §17)
# The methods without attention on the same config (journal §18), into their own folder:
#   SEEDS="1 2 3 4 5 6 7 8" SUFFIX=-8seeds ENCODER= D=docs/results/no-attention tools/eval_seeds.sh mrsac:mlp3k-mr-sac-s cemrrl:mlp3k-cemrrl-s
set -e
cd "$(dirname "$0")/.."
B=build/bin/cemrrl
D=${D:-docs/results/along-heading}
ENCODER=${ENCODER--att}  # the tables' names: eval-<method><encoder>...
SEEDS=${SEEDS:-1 2 3}
SUFFIX=${SUFFIX:-}
ev() { local name=$1; shift; nice $B eval "$@" --out $D/$name$SUFFIX --force 2>&1 | grep '^| ' | grep -v '^| method\|^|---' ; }
for m in "$@"; do
  tag=${m%%:*}; pre=${m#*:}
  R=""; for s in $SEEDS; do R="$R --runs runs/${pre}$s"; done
  ev eval-$tag$ENCODER $R --humans 5,7,9 --episodes 1000
  ev eval5k-$tag$ENCODER $R --humans 5,7,9 --episodes 5000
  for sc in sudden_stop reversal 'circle_crossing(human_v_pref=1.3)' 'circle_crossing(human_radius=0.4)'; do
    d=$(echo "$sc" | tr '()_=.' '  - -' | tr -s ' ' | sed 's/ *$//; s/ /-/g')
    ev eval-$tag$ENCODER-$d $R --scenario "$sc" --humans 5 --episodes 1000
  done
done
