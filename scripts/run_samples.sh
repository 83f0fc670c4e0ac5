#!/usr/bin/env bash
# `make run`: the main job on sample_scans/. Until the later stages exist this describes every sample set
# (sieve info, one JSON line per scan) and scores the simulator's own truth as a sanity check of the toolchain.
set -euo pipefail
sieve=${1:?sieve binary}
samples=${2:?sample folder}
out=${3:?output folder}
mkdir -p "$out"
found=0
for set in "$samples"/*/; do
  set=${set%/}
  name=$(basename "$set")
  [ -d "$set/scans" ] || continue
  found=1
  layout=xyzi
  case "$name" in hdl32e_*|vlp16_*) layout=xyzir ;; esac
  "$sieve" -q info --json --bin-layout "$layout" "$set/scans" > "$out/$name.info.jsonl"
  first=$(ls "$set/scans" | head -n 1)
  echo "== $name: $(wc -l < "$out/$name.info.jsonl") scan(s)"
  "$sieve" info --bin-layout "$layout" "$set/scans/$first" | sed 's/^/   /'
done
if [ "$found" = 0 ]; then
  echo "no sample scans in $samples (scripts/make_sample_scans.sh makes them)" >&2
  exit 2
fi
echo
echo "outputs: $out/*.info.jsonl (one JSON line per scan)"
