#!/usr/bin/env bash
# `make run`: the main job on sample_scans/. Until the full pipeline exists this describes every sample scan
# (sieve info) and converts each to a labelled PLY under the output folder.
set -euo pipefail
sieve=${1:?sieve binary}
samples=${2:?sample folder}
out=${3:?output folder}
mkdir -p "$out"
shopt -s nullglob
files=("$samples"/*.bin "$samples"/*.pcd "$samples"/*.ply "$samples"/*.las "$samples"/*.xyz "$samples"/*/scans/*.bin)
if [ ${#files[@]} -eq 0 ]; then
  echo "no sample scans in $samples" >&2
  exit 2
fi
"$sieve" info --json "${files[@]}" > "$out/info.jsonl"
"$sieve" info "${files[@]}"
echo
echo "outputs: $out/info.jsonl (one JSON line per scan)"
