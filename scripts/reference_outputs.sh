#!/usr/bin/env bash
# Reference outputs: every stage of the pipeline run on the sample scans (and on ../shared/data when it is
# there), each output file's SHA-256 in one manifest. A refactoring that claims "outputs unchanged" shows two
# equal manifests, before and after (docs/architecture.md, "Proving a change changes nothing"):
#   scripts/reference_outputs.sh build /tmp/before   # on the old commit
#   scripts/reference_outputs.sh build /tmp/after    # on the new one
#   diff /tmp/before/manifest.txt /tmp/after/manifest.txt
# timings.json (seconds) is the one file left out; the report pages leave their timing tables out too (below).
# Usage: scripts/reference_outputs.sh BUILD_DIR OUT_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
sieve=$(cd "$1" && pwd)/apps/sieve/sieve
samples=$root/sample_scans
shared=$root/../shared/data
rm -rf "$2"
mkdir -p "$2"
cd "$2"
out=.  # outputs named relative to OUT_DIR, so that the paths they record are the same wherever it is
run() {  # name, then the arguments; stdout kept as NAME.out
  local name=$1
  shift
  "$sieve" -q "$@" > "$out/$name.out"
}
# Reading, converting, sensors.
for set in hdl32e_urban hdl64e_urban tls_park vlp16_park; do
  [ -d "$samples/$set" ] || continue
  first=$(ls "$samples/$set/scans" | head -1)
  run "info_$set" info --json "$samples/$set/scans/$first"
  for format in pcd las xyz ply; do run "convert_${set}_$format" convert "$samples/$set/scans/$first" "$out/convert_$set.$format"; done
done
run info_log info --json "$samples/vlp16_log/scans/log.pcap"
run convert_log convert "$samples/vlp16_log/scans/log.pcap" "$out/convert_log" --format ply
# Ground, every method; segments.
scan64=$samples/hdl64e_urban/scans/000000.bin
for method in range naive column mean-map minmax-map; do run "ground_$method" ground "$scan64" --method "$method" -o "$out/ground_$method.ply"; done
run segment_64 segment "$scan64" -o "$out/segment_64.ply" --segments-dir "$out/segment_64_set"
run segment_32 segment --bin-layout xyzir "$samples/hdl32e_urban/scans/000003.bin" -o "$out/segment_32.ply"
run segment_tls segment "$samples/tls_park/scans/000000.bin" -o "$out/segment_tls.ply"
run segment_park segment "$samples/vlp16_park/scans" -o "$out/segment_park"
run evaluate_ground evaluate ground --json --pred "$out/ground_range.ply" --truth "$samples/hdl64e_urban/labels/000000.label"
run evaluate_segments evaluate segments --json --pred "$out/segment_64.ply" --truth "$samples/hdl64e_urban/labels/000000.label"
# Maps (classified), their exports, a plan, the report; the other classifiers.
run map_32 map --bin-layout xyzir "$samples/hdl32e_urban/scans" --truth "$samples/hdl32e_urban" -o "$out/map_32"
run map_log map "$samples/vlp16_log/scans/log.pcap" -o "$out/map_log"
run map_tls map "$samples/tls_park/scans" -o "$out/map_tls"
run export_32 export "$out/map_32" --to all -o "$out/export_32"
echo "20,5" > "$out/goals.csv"
echo "40,-5" >> "$out/goals.csv"
run plan_32 plan "$out/map_32" --goals "$out/goals.csv" -o "$out/plan_32"
run report report "$out/map_32" "$out/map_log" -o "$out/report.html"
for method in spin pca; do run "classify_$method" classify "$out/map_32/segments" --method "$method" -o "$out/classify_$method"; done
run simulate simulate --sensor vlp16 --scene park --frames 2 --seed 11 -o "$out/simulate"
# Real files, when ../shared/data is there.
if [ -d "$shared/kitti00" ]; then
  run ground_kitti ground "$shared/kitti00/000000.bin" -o "$out/ground_kitti.ply"
  run segment_kitti segment "$shared/kitti00/000000.bin" -o "$out/segment_kitti.ply"
fi
if [ -f "$shared/als/Megaplot.las" ]; then run ground_als ground "$shared/als/Megaplot.las" -o "$out/ground_als.las"; fi
if [ -f "$shared/tls/pine_plot.las" ]; then run segment_pine segment "$shared/tls/pine_plot.las" -o "$out/segment_pine.las"; fi
# The manifest: every file but timings.json; the report pages without their timing sections.
(cd "$out" && find . -type f ! -name timings.json ! -name manifest.txt ! -name '*.html' ! -name 'report.json' -print0 |
  sort -z | xargs -0 sha256sum) > "$out/manifest.txt"
for page in $(cd "$out" && find . -name '*.html' -o -name 'report.json' | sort); do
  printf '%s  %s (timings left out)\n' "$(grep -v -i 'seconds\|_s"\|timing\| s<' "$out/$page" | sha256sum | cut -c1-64)" "$page" >> "$out/manifest.txt"
done
echo "$(wc -l < manifest.txt) files in $2/manifest.txt"
