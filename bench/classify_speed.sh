#!/usr/bin/env bash
# Classification speed on a 50-scan simulated HDL-32E drive (issue 19's targets): the map's segments against the
# shipped templates (sieve classify, <= 1 s), leave-one-out over 40 of them (<= 2 s) and one segment's spin
# images (<= 20 ms), with PCL's spin images beside them.
# Usage: bench/classify_speed.sh [build]
set -euo pipefail
build=${1:-build}
sieve=$build/apps/sieve/sieve
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$sieve" -q --sensor hdl32e simulate --scene urban --frames 50 --speed 5 --seed 301 -o "$tmp/sim"
"$sieve" -q --sensor hdl32e map "$tmp/sim/scans" --bin-layout xyzir --truth "$tmp/sim" --no-classify -o "$tmp/map"
echo "   sieve classify of the map folder ($(($(wc -l < "$tmp/map/segments.csv") - 1)) segments), stages in s:"
"$sieve" -q classify "$tmp/map" -o "$tmp/out" --timing 2>&1 | tail -n 1 | sed 's/^/   /'
SIEVE_BENCH_SEGMENTS="$tmp/map" "$build/bench/bench_classify" --benchmark_min_time=0.2
