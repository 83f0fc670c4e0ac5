#!/usr/bin/env bash
# Runs libFuzzer targets (make fuzz): seed corpora made with `sieve simulate` and `convert` the first time,
# each target for SECONDS, two at a time (this machine has 2 cores), ASan + UBSan, 2 GB RSS limit, 10 s per
# input. Corpora grow in fuzz/corpus/TARGET and are kept between runs; crashes, hangs and leaks land in
# fuzz/findings/TARGET. Prints each target's executions and new findings.
# Usage: scripts/fuzz.sh SIEVE FUZZ_BIN_DIR SECONDS TARGET...
set -euo pipefail
sieve=$1 bins=$2 seconds=$3
shift 3
root=fuzz
mkdir -p "$root/corpus" "$root/findings" "$root/logs"

seed() {  # target folder
  local t=$1 d=$2 tmp
  tmp=$(mktemp -d)
  "$sieve" -q --sensor vlp16 simulate --scene park --frames 2 --seed 7 --format pcap -o "$tmp/log"
  "$sieve" -q --sensor vlp16 simulate --scene park --frames 1 --seed 8 -o "$tmp/scan"
  local scan=$tmp/scan/scans/000000.bin
  # Small clouds keep the executions fast: the first 200 points of a simulated scan.
  head -c 4000 "$scan" > "$tmp/small.bin"
  case $t in
    bin) cp "$tmp/small.bin" "$d/"; head -c 3200 "$scan" > "$d/four.bin" ;;
    label) head -c 800 "$tmp/scan/labels/000000.label" > "$d/a.label" ;;
    pcd|ply|las|ptx|xyz)
      "$sieve" -q convert --bin-layout xyzir "$tmp/small.bin" "$d/seed.$t" ;;
    pcap) cp "$tmp/log/scans/"*.pcap "$d/" ;;
    pcapng) cp "$tmp/log/scans/"*.pcap "$d/" ;;  # a pcap is also a valid start for the pcapng reader
    poses) cp "$tmp/log/poses.txt" "$d/" ;;
    toml_preset) cp configs/vlp16.toml configs/tls.toml "$d/" ;;
    toml_config) cp configs/defaults.toml "$d/"; cp "$tmp/scan/scene.toml" "$d/" ;;
    checkpoint)
      # The first record of a build killed as soon as it is written (the sample log takes a second or two).
      "$sieve" -q map sample_scans/vlp16_log/scans/log.pcap --no-classify -o "$tmp/killed" 2>/dev/null &
      local pid=$! tries=0
      while [ ! -f "$tmp/killed.partial/checkpoint/000000.frame" ] && [ $tries -lt 2000 ]; do
        sleep 0.005
        tries=$((tries + 1))
      done
      kill -9 $pid 2>/dev/null || true
      wait $pid 2>/dev/null || true
      cp "$tmp/killed.partial/checkpoint/000000.frame" "$d/" 2>/dev/null || true ;;
    map_folder)
      "$sieve" -q map "$tmp/small.bin" -o "$tmp/map" 2>/dev/null || true
      if [ -d "$tmp/map" ]; then
        { cat "$tmp/map/poses.txt"; printf '\n@@\n'; cat "$tmp/map/frames.csv"; printf '\n@@\n';
          cat "$tmp/map/summary.json"; printf '\n@@\n'; head -c 3000 "$tmp/map/map.ply"; } > "$d/map"
      fi ;;
  esac
  rm -rf "$tmp"
}

run() {  # target
  local t=$1 corpus=$root/corpus/$1 findings=$root/findings/$1
  mkdir -p "$corpus" "$findings"
  [ -n "$(ls -A "$corpus")" ] || seed "$t" "$corpus"
  "$bins/fuzz_$t" "$corpus" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
    -artifact_prefix="$findings/" -print_final_stats=1 > "$root/logs/$t.log" 2>&1 || true
  local execs
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$root/logs/$t.log" | grep -o '[0-9]*$' || echo 0)
  echo "$t: ${seconds} s, ${execs} executions, corpus $(ls "$corpus" | wc -l), findings $(ls "$findings" | wc -l)"
}

export -f seed run
export sieve bins seconds root
printf '%s\n' "$@" | xargs -P 2 -I{} bash -c 'run {}'
