#!/usr/bin/env bash
# How `sieve map`'s time and peak memory grow with the number of scans (target: a 1000-scan HDL-32E run under
# 4 GB; a 50-scan map in under 3 s on this 2-core machine). Simulated HDL-32E urban drives at 5 m/s, .bin files
# streamed from disk one scan at a time. Usage: bench/map_scaling.sh [build] [frame counts...]
set -euo pipefail
build=${1:-build}
shift || true
sieve=$build/apps/sieve/sieve
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(50 200 1000)
work=${SIEVE_BENCH_WORK:-$(mktemp -d)}
mkdir -p "$work"
[ -n "${SIEVE_BENCH_WORK:-}" ] || trap 'rm -rf "$work"' EXIT
max=0
for n in "${counts[@]}"; do [ "$n" -gt "$max" ] && max=$n; done
seq="$work/drive$max"
[ -d "$seq/scans" ] || "$sieve" -q --sensor hdl32e simulate --scene urban --frames "$max" --speed 5 --seed 7 -o "$seq"
echo "| scans | points read | map points | segments | wall s | peak RSS MB | s per scan |"
echo "|---|---|---|---|---|---|---|"
for n in "${counts[@]}"; do
  printf "%s\n" "$seq"/scans/*.bin | sed -n "1,${n}p" > "$work/first$n.lst"
  out="$work/map$n"
  /usr/bin/time -f "%e %M" -o "$work/time$n" "$sieve" -q map --bin-layout xyzir "$work/first$n.lst" -o "$out"
  read -r seconds kb < "$work/time$n"
  s="$out/summary.json"
  field() { grep -o "\"$1\": [0-9]*" "$s" | head -n 1 | awk '{print $2}'; }
  printf "| %d | %s | %s | %s | %.2f | %d | %.4f |\n" "$n" "$(field points_read)" "$(field map_points)" \
    "$(field map_segments)" "$seconds" "$((kb / 1024))" "$(awk "BEGIN{print $seconds / $n}")"
  rm -rf "$out"
done
