#!/usr/bin/env bash
# What --monitor costs a simulated run (docs/benchmarks.md, "The monitor's cost"): the run
# loop's real-time factor from bt-run's summary, with no monitor, with a monitor nobody watches,
# and with a monitor streaming to a client that reads every line (curl), alternated run by run
# so the machine's load falls on all three alike. Unpaced (--speed 0), seed 1.
# Usage: engine/monitor/bench/monitor_cost.sh [RUNS] (default 11), after
#   cargo build --release -p bt-run
set -euo pipefail
cd "$(dirname "$0")/../../.."
runs=${1:-11}
bin=target/release/bt-run
port=18765
tree=trees/pin_insertion.yaml
rtf() { sed -n 's/^wall time .*(\([0-9.]*\)x real time)$/\1/p'; }
none=(); idle=(); watched=()
for i in $(seq "$runs"); do
  none+=("$($bin $tree --speed 0 2>/dev/null | rtf)")
  idle+=("$($bin $tree --speed 0 --monitor 127.0.0.1:$port --linger 0 2>/dev/null | rtf)")
  # A reader that connects as soon as the port opens, and reads the stream to its end.
  (for _ in $(seq 2000); do curl -sN "http://127.0.0.1:$port/events" >/dev/null 2>&1 && break; sleep 0.002; done) &
  reader=$!
  sleep 0.05
  watched+=("$($bin $tree --speed 0 --monitor 127.0.0.1:$port --linger 1 2>/dev/null | rtf)")
  wait "$reader" || true
done
median() { printf '%s\n' "$@" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "real-time factor, median of $runs (each run):"
echo "  no monitor          $(median "${none[@]}")x   (${none[*]})"
echo "  monitor, no viewer  $(median "${idle[@]}")x   (${idle[*]})"
echo "  monitor, streaming  $(median "${watched[@]}")x   (${watched[*]})"
