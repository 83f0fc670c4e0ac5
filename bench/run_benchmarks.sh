#!/usr/bin/env bash
# `make bench`: every benchmark with its peer in the same run, and whole-command timings.
# Figures vary on this shared machine: compare rows of one run, not runs of different days.
set -euo pipefail
build=${1:-build}
sieve=$build/apps/sieve/sieve
echo "== I/O: one KITTI-sized frame (Sieve readers/writers; BM_Peer_* is PCL on the same file)"
"$build/bench/bench_io" --benchmark_min_time=0.5
echo
echo "== Ground per frame, one thread (BM_Peer_* are PCL's RANSAC plane and progressive morphological filter)"
"$build/bench/bench_ground" --benchmark_min_time=0.5
echo
echo "== Voxel columns and 3D segments, one thread (BM_Peer_* is pcl::EuclideanClusterExtraction on the same points)"
"$build/bench/bench_segment" --benchmark_min_time=0.5
echo
echo "== Velodyne log decoding, one thread (target >= 20 M points/s; BM_Floor_* is libpcap alone on the records)"
"$build/bench/bench_velodyne" --benchmark_min_time=0.5
echo
echo "== Registration of one scan against the scan before, one thread (BM_Peer_* are PCL's ICP and GICP on the same"
echo "   frames, and nanoflann / FLANN k-d trees rebuilt per scan against the local map's voxel hash; target <= 15 ms"
echo "   per KITTI-sized scan in a drive: BM_SieveRegistrationKittiSizedDrive's time over its 9 scans)"
"$build/bench/bench_registration" --benchmark_min_time=0.5
echo
echo "== sieve map: time and peak memory against the number of scans (targets: 50 scans <= 3 s, 1000 scans < 4 GB)"
./bench/map_scaling.sh "$build" 50 1000
echo
echo "== sieve map: registration and map quality on simulated drives with exact truth (defaults; every variant:"
echo "   bench/map_quality.sh $build)"
./bench/map_quality.sh "$build" default
echo
echo "== Classification: a 50-scan map's segments against the shipped templates (target <= 1 s), leave-one-out over"
echo "   40 segments with template ICP (<= 2 s), one segment's spin images (<= 20 ms; BM_Peer_* is PCL's)"
./bench/classify_speed.sh "$build"
echo
echo "== sieve export of a 50-scan map, each target alone (target <= 1 s each)"
./bench/export_speed.sh "$build"
echo
echo "== Simulator: one frame per sensor, one thread"
"$build/bench/bench_sim" --benchmark_min_time=0.5
echo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "== sieve simulate: 50-frame HDL-32E urban sequence at 10 Hz (target < 10 s here, 2 threads)"
start=$(date +%s.%N)
"$sieve" -q --sensor hdl32e simulate --scene urban --frames 50 --speed 5 --seed 1 -o "$tmp/seq"
end=$(date +%s.%N)
echo "   $(awk "BEGIN{printf \"%.2f\", $end - $start}") s, $(du -sh "$tmp/seq" | cut -f1) written"
echo "== sieve simulate: terrestrial station, 0.2 x 0.1 deg (about 1 M points)"
start=$(date +%s.%N)
"$sieve" -q --sensor tls simulate --scene park --seed 4 -o "$tmp/tls"
end=$(date +%s.%N)
echo "   $(awk "BEGIN{printf \"%.2f\", $end - $start}") s"
