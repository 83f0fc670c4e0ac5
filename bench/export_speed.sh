#!/usr/bin/env bash
# sieve export of a 50-scan simulated HDL-32E map, each target timed alone (issue 21's target: <= 1 s each).
# Usage: bench/export_speed.sh [build]
set -euo pipefail
build=${1:-build}
sieve=$build/apps/sieve/sieve
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$sieve" -q --sensor hdl32e simulate --scene urban --frames 50 --speed 5 --seed 301 -o "$tmp/sim"
"$sieve" -q --sensor hdl32e map "$tmp/sim/scans" --bin-layout xyzir --no-classify -o "$tmp/map"
echo "   map of $(grep -o '"map_points": [0-9]*' "$tmp/map/summary.json" | grep -o '[0-9]*') points"
for target in las ply pcd octomap raster; do
  start=$(date +%s.%N)
  "$sieve" -q export "$tmp/map" --to "$target" -o "$tmp/out_$target"
  end=$(date +%s.%N)
  echo "   --to $target: $(awk "BEGIN{printf \"%.2f\", $end - $start}") s, $(du -sh "$tmp/out_$target" | cut -f1)"
done
start=$(date +%s.%N)
"$sieve" -q export "$tmp/map" --to octomap --carve-free-space --octomap-resolution 0.2 --octomap-max-range 30 \
  -o "$tmp/out_carved"
end=$(date +%s.%N)
echo "   --to octomap --carve-free-space (0.2 m, 30 m rays): $(awk "BEGIN{printf \"%.2f\", $end - $start}") s"
