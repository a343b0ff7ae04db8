#!/bin/bash
# Test-seed evaluation of the tracker_self_along_heading runs (tuning.md §15):
#   docs/results/along-heading/eval.sh mrsac:ah-s cemrrl:ah-cemrrl-s   (run folders runs/ah-s1..3, runs/ah-cemrrl-s1..3)
set -e
B=build/bin/cemrrl
D=docs/results/along-heading
ev() { local name=$1; shift; nice $B eval "$@" --out $D/$name --force 2>&1 | grep '^| ' | grep -v '^| method\|^|---' ; }
for m in "$@"; do
  tag=${m%%:*}; pre=${m#*:}
  R="--runs runs/${pre}1 --runs runs/${pre}2 --runs runs/${pre}3"
  ev eval-$tag-att $R --humans 5,7,9 --episodes 1000
  ev eval5k-$tag-att $R --humans 5,7,9 --episodes 5000
  for sc in sudden_stop reversal 'circle_crossing(human_v_pref=1.3)' 'circle_crossing(human_radius=0.4)'; do
    d=$(echo "$sc" | tr '()_=.' '  - -' | tr -s ' ' | sed 's/ *$//; s/ /-/g')
    ev eval-$tag-att-$d $R --scenario "$sc" --humans 5 --episodes 1000
  done
done
