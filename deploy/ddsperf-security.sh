#!/usr/bin/env bash
# Cyclone's ddsperf on loopback with DDS Security off, signed and encrypted, back to back in
# one session (docs/benchmarks.md, DDS Security): throughput of 1.5 KB samples (a transition's
# size) pub -> sub, and ping-pong round trips. Security uses deploy/cyclonedds/
# secure-loopback.xml with a throwaway folder from `cemrrl security init --ddsperf`.
# Usage: bash deploy/ddsperf-security.sh [CEMRRL_BIN] [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-build/bin/cemrrl}
DUR=${2:-8}
DOMAIN=${CEMRRL_DDSPERF_DOMAIN:-61}
SEC=$(mktemp -d)
trap 'rm -rf "$SEC"' EXIT
"$BIN" security init --dir "$SEC/ca" --ddsperf >/dev/null 2>&1
export CEMRRL_SECURITY_DIR=$SEC/ca CEMRRL_SECURITY_IDENTITY=ddsperf

run_mode() {  # mode: off | sign | encrypt
  local mode=$1 xml=deploy/cyclonedds/loopback.xml
  if [ "$mode" != off ]; then
    xml=deploy/cyclonedds/secure-loopback.xml
    export CEMRRL_SECURITY_PROTECTION=$mode
  fi
  export CYCLONEDDS_URI=file://$PWD/$xml
  # Throughput: the subscriber prints one line per second; the median of its rates counts.
  ddsperf -i "$DOMAIN" -D "$((DUR + 2))" -Qminmatch:1 -Qinitwait:10 sub >"$SEC/sub-$mode.txt" 2>&1 &
  local sub=$!
  sleep 1
  ddsperf -i "$DOMAIN" -D "$DUR" -Qminmatch:1 -Qinitwait:10 pub size 1500 >"$SEC/pub-$mode.txt" 2>&1 || true
  wait "$sub" || true
  # Latency: ping-pong round trips of 1.5 KB samples.
  ddsperf -i "$DOMAIN" -D "$((DUR + 2))" -Qminmatch:1 -Qinitwait:10 pong >"$SEC/pong-$mode.txt" 2>&1 &
  local pong=$!
  sleep 1
  ddsperf -i "$DOMAIN" -D "$DUR" -Qminmatch:1 -Qinitwait:10 ping size 1500 >"$SEC/ping-$mode.txt" 2>&1 || true
  wait "$pong" || true
  # sub lines: "... size 1500 total ... rate 123.45 kS/s 1.23 Gb/s ..."
  local rate
  rate=$( (grep -o 'rate [0-9.]* kS/s' "$SEC/sub-$mode.txt" || true) | awk '{print $2}' | sort -n |
         awk '{a[NR]=$1} END {if (NR) print a[int((NR+1)/2)]; else print 0}')
  # ping lines: "... mean 123.4us min 100us 50% 110us 90% ... max ..."
  local rtt
  rtt=$( (grep -o ' 50% [0-9.]*us' "$SEC/ping-$mode.txt" || true) | awk '{print $2}' | tr -d us | sort -n |
        awk '{a[NR]=$1} END {if (NR) print a[int((NR+1)/2)]; else print 0}')
  echo "$mode $rate $rtt"
}

echo "# ddsperf on loopback, ${DUR} s per point; $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs) (nproc $(nproc))"
echo "| security | sub rate kS/s (median of 1 s lines) | ratio | ping-pong median RTT us | ratio |"
echo "|---|---|---|---|---|"
base_rate="" base_rtt=""
for m in off sign encrypt; do
  read -r mode rate rtt < <(run_mode "$m")
  [ -z "$base_rate" ] && base_rate=$rate base_rtt=$rtt
  awk -v m="$mode" -v r="$rate" -v t="$rtt" -v br="$base_rate" -v bt="$base_rtt" \
    'BEGIN {printf "| %s | %.1f | %.2fx | %.0f | %.2fx |\n", m, r, (br > 0 ? r / br : 0), t, (bt > 0 ? t / bt : 0)}'
done
