#!/bin/bash
# Interleaved transport_bench vs ddsperf on ONE Cyclone XML and payload (idl/dds/README.md,
# Benchmarks). Per repetition, back to back: ours two processes unbatched, ours two
# processes --batch 64, ours one process, ddsperf two processes, ddsperf -L one process.
# ddsperf rates are the median of its 1 s reports. Prints one line per repetition.
#   compare_ddsperf.sh BUILD_DIR [REPS=4] [XML=deploy/cyclonedds/loopback.xml]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bench=$1/idl/dds/transport_bench
reps=${2:-4}
xml=$(realpath "${3:-$here/../../../deploy/cyclonedds/loopback.xml}")
export CYCLONEDDS_URI=file://$xml CEMRRL_DDS_CONFIG=$xml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
size=1544  # = the CDR payload transport_bench prints for the paper layout

ours() { "$bench" --domain 78 "$@" --seconds 4 2>&1 | grep -o '= [0-9]* samples/s' | grep -o '[0-9]*'; }
median_rate() {
  grep -o 'rate [0-9.]* kS/s' "$1" | awk '{print $2}' | sort -n |
    awk '{a[NR]=$1} END {printf "%d", a[int((NR+1)/2)] * 1000}'
}
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.2f", a / b}'; }

for _ in $(seq "$reps"); do
  x=$(ours xproc)
  xb=$(ours xproc --batch 64)
  i=$(ours inproc)
  timeout 20 ddsperf -D 5 -i 77 -k all sub waitset > "$tmp/sub" 2>&1 &
  sub=$!
  sleep 0.3
  timeout 20 ddsperf -D 5 -i 77 -k all pub size $size > /dev/null 2>&1
  wait $sub
  d=$(median_rate "$tmp/sub")
  timeout 20 ddsperf -L -D 5 -i 79 -k all pub size $size sub waitset > "$tmp/local" 2>&1
  l=$(median_rate "$tmp/local")
  echo "xproc $x ($(ratio "$x" "$d")) xproc--batch64 $xb ($(ratio "$xb" "$d")) ddsperf $d |" \
       "inproc $i ($(ratio "$i" "$l")) ddsperf-L $l | load $(cut -d' ' -f1 /proc/loadavg)"
done
