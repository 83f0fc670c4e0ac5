#!/usr/bin/env bash
# `make run`: the pipeline on sample_scans/: describe every sample set, label ground, noise and objects (range-image
# method for the spinning sensors, voxel columns for the terrestrial station), build a map of each sequence, and
# score labels, poses and the map against the simulator's exact truth.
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
  method=range
  sensor=()  # the spinning sensors are detected from their rings; the station is named (its preset's [ground])
  case "$name" in hdl32e_*|vlp16_*) layout=xyzir ;; esac
  case "$name" in tls_*) method=column sensor=(--sensor tls) ;; esac
  "$sieve" -q info --json --bin-layout "$layout" "$set/scans" > "$out/$name.info.jsonl"
  scans=$(wc -l < "$out/$name.info.jsonl")
  if grep -q '"format": "pcap"' "$out/$name.info.jsonl"; then
    scans="a Velodyne log of $(grep -o '"complete_frames": [0-9]*' "$out/$name.info.jsonl" | awk '{n += $2} END {print n}')"
  fi
  echo "== $name: $scans scan(s), ground by the $method method"
  first=$(ls -d "$set"/scans/* | head -n 1)
  case "$first" in
    *.pcap) "$sieve" info "$first" | sed -n '3,6p' | sed 's/^/   /' ;;
    *) "$sieve" info --bin-layout "$layout" "$first" | sed -n '3p;6,7p' | sed 's/^/   /' ;;
  esac
  mkdir -p "$out/$name"
  "$sieve" -q "${sensor[@]}" ground --method "$method" --bin-layout "$layout" "$set/scans" -o "$out/$name"
  "$sieve" evaluate ground --pred "$out/$name" --truth "$set/labels" | tail -n 1 | sed "s/^ */   ground vs truth (P R F1 IoU acc err kappa): /"
  # Objects: for spinning sensors the range-image segments of `ground`, and the voxel segments of `segment` (with
  # the detected preset's ring links); for the station, `segment` with the preset's scan links. The voxel segments
  # come with a table of them beside each cloud.
  if [ "$method" = column ]; then
    "$sieve" -q --sensor tls segment --bin-layout "$layout" "$set/scans" -o "$out/${name}_segments"
  else
    "$sieve" evaluate segments --pred "$out/$name" --truth "$set/labels" | head -n 1 |
      sed "s/^segments: /   range-image objects vs truth: /"
    "$sieve" -q segment --bin-layout "$layout" "$set/scans" -o "$out/${name}_segments"
  fi
  "$sieve" evaluate segments --pred "$out/${name}_segments" --truth "$set/labels" | head -n 1 |
    sed "s/^segments: /   voxel objects vs truth: /"
done
if [ "$found" = 0 ]; then
  echo "no sample scans in $samples (scripts/make_sample_scans.sh makes them)" >&2
  exit 2
fi
# Maps: a sequence's scans segmented, registered on their large segments, merged into one map whose ground
# and objects are re-extracted (sieve map, docs/mapping.md); scored against the simulator's truth.
for set in hdl32e_urban vlp16_log; do
  [ -d "$samples/$set/scans" ] || continue
  layout=xyzi
  case "$set" in hdl32e_*) layout=xyzir ;; esac
  input="$samples/$set/scans"
  [ -f "$input/log.pcap" ] && input="$input/log.pcap"
  echo "== map of $set: $(ls "$samples/$set/labels" | wc -l) scans registered and merged"
  "$sieve" -q map --bin-layout "$layout" "$input" -o "$out/${set}_map" --truth "$samples/$set"
  grep -o '"frames_[a-z_]*": [0-9]*' "$out/${set}_map/summary.json" | tr -d '"' | tr '\n' ' ' | sed 's/^/   frames: /'
  echo
  "$sieve" evaluate poses --pred "$out/${set}_map" --truth "$samples/$set" | sed 's/^/   /'
  "$sieve" evaluate ground --pred "$out/${set}_map" --truth "$samples/$set" | tail -n 1 |
    sed "s/^ *map */   map ground vs merged truth (P R F1 IoU acc err kappa): /"
  grep -o '"mean_frame_ground_f1": [0-9.]*' "$out/${set}_map/summary.json" | tr -d '"' | sed 's/^/   per-scan ground, /'
  grep -o '"map_segments": [0-9]*\|"map_points": [0-9]*' "$out/${set}_map/summary.json" | tr -d '"' | tr '\n' ' ' |
    sed 's/^/   /'
  echo
  # The map's segments were classified by `sieve map` against the shipped templates; `sieve classify` writes the
  # batch report, scored against the segments' true classes (segments/truth.csv, from --truth).
  "$sieve" -q classify "$out/${set}_map" -o "$out/${set}_classes"
  echo "   classes: $(cut -d, -f2 "$out/${set}_map/segments.csv" | tail -n +2 | sort | uniq -c | awk '{printf "%s%d %s", (NR>1?", ":""), $1, $2}')"
  grep -o '"accuracy": [0-9.]*' "$out/${set}_classes/report.json" | head -n 1 | tr -d '"' |
    sed 's/^/   template ICP vs the true classes, /'
  # What planners and GIS tools open: LAS 1.4, PLY, PCD, OctoMap trees, GeoTIFF rasters, a ROS grid.
  "$sieve" export "$out/${set}_map" --to all -o "$out/${set}_export" 2>&1 | sed "s|^$out/||; s/^/   export: /"
done
"$sieve" report "$out"/*_map -o "$out/report.html" 2>&1 | sed "s|^$out/||; s/^/== mission report: /"
echo
echo "outputs: $out/<set>/*.ply (x y z intensity classification segment per point), $out/*_segments/ (voxel"
echo "segments with their tables, *.segments.csv/json), $out/*.info.jsonl, and the map folders $out/*_map/"
echo "(poses.txt, frames.csv, map.ply, segments.csv, segments/, summary.json; docs/map_folder.md), classified, with"
echo "their classification reports in $out/*_classes/ (report.html, report.json, report.csv; docs/classification.md)"
echo "and their exports in $out/*_export/ (map.las, map.ply, map.pcd, map.bt, map.ot, elevation/slope/clearance.tif,"
echo "traversability.pgm + .yaml, map_classes.png, map_height.png, export.json; docs/export.md); the mission report of"
echo "all maps: $out/report.html and report.json (docs/report.md)"
