#!/usr/bin/env bash
# Rebuilds templates/default/, the library `sieve classify` and `sieve map` use without --templates (issue 19).
# The templates come from simulated maps mapped with --truth, on seeds 1001.. (tests and measurements use other
# seeds, so no test object is its own template): every sensor preset that spins x every scene with objects.
# Deterministic: the same sieve gives the same bytes.
# Usage: scripts/build_default_templates.sh [path/to/sieve] [max-per-class]
set -euo pipefail
cd "$(dirname "$0")/.."
sieve=$(realpath "${1:-build/apps/sieve/sieve}")
per_class=${2:-48}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
maps=()
seed=1001
for sensor in hdl64e hdl32e vlp16; do
  for scene in urban park rural; do
    sim="$work/sim_${sensor}_${scene}"
    "$sieve" -q --sensor "$sensor" simulate --scene "$scene" --frames 30 --speed 5 --seed "$seed" -o "$sim"
    layout=xyzir; [ "$sensor" = hdl64e ] && layout=xyzi
    "$sieve" -q --sensor "$sensor" map "$sim/scans" --bin-layout "$layout" --truth "$sim" --no-classify \
      -o "$work/map_${sensor}_${scene}"
    maps+=("$work/map_${sensor}_${scene}")
    seed=$((seed + 1))
  done
done
rm -rf templates/default
"$sieve" -q templates build --segments "${maps[@]}" --max-per-class "$per_class" -o templates/default
du -sh templates/default
cut -d, -f2 templates/default/labels.csv | tail -n +2 | sort | uniq -c
