#!/usr/bin/env bash
# Rebuilds templates/default/, the library `sieve classify` and `sieve map` use without --templates (issue 19).
# The templates come from simulated maps mapped with --truth, on seeds 1001.. (tests and measurements use other
# seeds, so no test object is its own template): two drives of every sensor preset that spins x every scene
# with objects, 18 maps. Every labelled segment of at least min-template-points is kept (capping a class loses
# accuracy: docs/classification.md), and large ones are thinned to max-template-points.
# Deterministic: the same sieve gives the same bytes.
# Usage: scripts/build_default_templates.sh [path/to/sieve] [max-per-class]
set -euo pipefail
cd "$(dirname "$0")/.."
sieve=$(realpath "${1:-build/apps/sieve/sieve}")
per_class=${2:-0}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
maps=()
seed=1001
for drive in 1 2; do
  for sensor in hdl64e hdl32e vlp16; do
    for scene in urban park rural; do
      name="${sensor}_${scene}_$drive"
      sim="$work/sim_$name"
      "$sieve" -q --sensor "$sensor" simulate --scene "$scene" --frames 30 --speed 5 --seed "$seed" -o "$sim"
      layout=xyzir; [ "$sensor" = hdl64e ] && layout=xyzi
      "$sieve" -q --sensor "$sensor" map "$sim/scans" --bin-layout "$layout" --truth "$sim" --no-classify \
        -o "$work/map_$name"
      maps+=("$work/map_$name")
      seed=$((seed + 1))
    done
  done
done
rm -rf templates/default
"$sieve" -q templates build --segments "${maps[@]}" --max-per-class "$per_class" -o templates/default
du -sh --apparent-size templates/default
cut -d, -f2 templates/default/labels.csv | tail -n +2 | sort | uniq -c
