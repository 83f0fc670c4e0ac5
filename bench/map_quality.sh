#!/usr/bin/env bash
# Registration and map quality of `sieve map` on simulated sequences with exact truth, one row per sequence and
# variant (docs/mapping.md's tables come from this script). Usage: bench/map_quality.sh [build] [variants...]
#   variants: default all p2p gicp huber no-kernel no-deskew no-ground ground-1 ground-2 (default: all of them)
# Columns: ATE (m, after rigid alignment), relative translation error over 10 m (%), final rotation error
# (deg), sharpness (occupied 10 cm cells), map ground F1 / mean per-scan ground F1, frames ok/all-points/prior,
# seconds.
set -euo pipefail
build=${1:-build}
shift || true
sieve=$build/apps/sieve/sieve
variants=("$@")
[ ${#variants[@]} -gt 0 ] || variants=(default all p2p gicp huber no-kernel no-deskew no-ground ground-1 ground-2)
work=${SIEVE_BENCH_WORK:-$(mktemp -d)}
mkdir -p "$work"
[ -n "${SIEVE_BENCH_WORK:-}" ] || trap 'rm -rf "$work"' EXIT

args_of() {
  case "$1" in
    default) echo "" ;;
    all) echo "--register all" ;;
    p2p) echo "--icp-metric point-to-point" ;;
    gicp) echo "--icp-metric gicp" ;;
    huber) echo "--icp-kernel huber" ;;
    no-kernel) echo "--icp-kernel none" ;;
    no-deskew) echo "--deskew off" ;;
    no-ground) echo "--register-ground-spacing 0" ;;
    ground-1) echo "--register-ground-spacing 1" ;;
    ground-2) echo "--register-ground-spacing 2" ;;
    *) echo "unknown variant $1" >&2; exit 2 ;;
  esac
}

# name sensor scene speed format extra-simulate-options
sequences=(
  "urban-5 hdl32e urban 5 ply"
  "urban-10 hdl32e urban 10 ply"
  "urban-10-traffic hdl32e urban 10 ply --moving-cars 8 --moving-people 10"
  "park-5 hdl32e park 5 ply"
  "park-10 hdl32e park 10 ply"
  "rural-5 hdl32e rural 5 ply"
  "rural-10 hdl32e rural 10 ply"
  "kitti-urban-10 hdl64e urban 10 bin"
)

field() { grep -o "\"$1\": [-0-9.e]*" "$2" | head -n 1 | awk '{print $2}'; }
relative10() { grep -o '"length_m": 10.0, "pairs": [0-9]*, "translation_percent": [0-9.]*' "$1" | awk '{print $NF}'; }

printf "| sequence | variant | ATE m | RPE 10 m %% | rot deg | sharpness cells | map F1 / scan F1 | ok/all/prior | s |\n"
printf "|---|---|---|---|---|---|---|---|---|\n"
for entry in "${sequences[@]}"; do
  read -r name sensor scene speed format extra <<<"$entry"
  seq="$work/$name"
  if [ ! -d "$seq/scans" ]; then
    # shellcheck disable=SC2086
    "$sieve" -q --sensor "$sensor" simulate --scene "$scene" --frames 50 --speed "$speed" --seed 11 \
      --format "$format" $extra -o "$seq"
  fi
  for variant in "${variants[@]}"; do
    out="$work/$name.$variant"
    start=$(date +%s.%N)
    # shellcheck disable=SC2046
    "$sieve" -q map "$seq/scans" -o "$out" --truth "$seq" $(args_of "$variant") 2>/dev/null
    end=$(date +%s.%N)
    s="$out/summary.json"
    rot=$(python3 - "$out/poses.txt" "$seq/poses.txt" <<'EOF'
import sys, math
def last(p):
    v = [float(x) for x in open(p).read().split()][-12:]
    return [v[0:3], v[4:7], v[8:11]]
a, b = last(sys.argv[1]), last(sys.argv[2])
t = sum(a[i][j] * b[i][j] for i in range(3) for j in range(3))
print("%.3f" % math.degrees(math.acos(max(-1.0, min(1.0, (t - 1) / 2)))))
EOF
)
    printf "| %s | %s | %.4f | %.3f | %s | %s | %.4f / %.4f | %s/%s/%s | %.1f |\n" "$name" "$variant" \
      "$(field ate_rmse_m "$s")" "$(relative10 "$s")" "$rot" "$(field occupied_cells "$s")" \
      "$(grep -o '"map_ground": {[^}]*' "$s" | grep -o '"f1": [0-9.]*' | awk '{print $2}')" \
      "$(field mean_frame_ground_f1 "$s")" "$(field frames_ok "$s")" "$(field frames_all_points "$s")" \
      "$(field frames_prior "$s")" "$(awk "BEGIN{print $end - $start}")"
  done
done

# A four-station terrestrial survey whose given poses are up to 1 m and 5 deg off, and the real registration
# pair (when ../shared/data is there): the error of each station / of the pair's second scan (m, deg).
errors() {
  python3 - "$1" "$2" "$3" <<'EOF'
import sys, math
def poses(p):
    v = [float(x) for x in open(p).read().split()]
    if len(v) == 16: return [v[0:4] + v[4:8] + v[8:12]]
    return [v[i:i + 12] for i in range(0, len(v), 12)]
est, ref = poses(sys.argv[1]), poses(sys.argv[2])
first = int(sys.argv[3])
out = []
for k in range(first, len(est)):
    a, b = est[k], ref[k - first]
    t = math.dist([a[3], a[7], a[11]], [b[3], b[7], b[11]])
    tr = sum(a[4 * i + j] * b[4 * i + j] for i in range(3) for j in range(3))
    out.append("%.4f, %.3f" % (t, math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))))
print("; ".join(out))
EOF
}
echo
echo "| survey | variant | error (m, deg) | s |"
echo "|---|---|---|---|"
survey="$work/survey"
[ -d "$survey/scans" ] || "$sieve" -q --sensor tls simulate --scene park --stations 4 --seed 4 --tls-azimuth-step 0.4 \
  --tls-elevation-step 0.25 --format ply -o "$survey"
for variant in default segments; do
  extra=""
  [ "$variant" = segments ] && extra="--register segments"
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$sieve" -q --sensor tls map "$survey/scans" -o "$work/survey.$variant" --initial-poses "$survey/initial_poses.txt" $extra
  end=$(date +%s.%N)
  echo "| 4 stations | $variant | $(errors "$work/survey.$variant/poses.txt" "$survey/poses.txt" 0) | $(awk "BEGIN{print $end - $start}") |"
done
data=${SIEVE_DATA_DIR:-$(cd "$(dirname "$0")/../.." && pwd)/shared/data}
if [ -f "$data/registration_pair/relative.txt" ]; then
  printf "%s\n%s\n" "$data/registration_pair/251370668.pcd" "$data/registration_pair/251371071.pcd" > "$work/pair.lst"
  for variant in default all gicp p2p; do
    start=$(date +%s.%N)
    # shellcheck disable=SC2046
    "$sieve" -q map "$work/pair.lst" -o "$work/pair.$variant" $(args_of "$variant")
    end=$(date +%s.%N)
    echo "| registration pair | $variant | $(errors "$work/pair.$variant/poses.txt" "$data/registration_pair/relative.txt" 1) | $(awk "BEGIN{print $end - $start}") |"
  done
fi
