#!/usr/bin/env bash
# The GeoTIFF read of a large plan: plans the one-UAV hybrid mission of
# examples/large_terrain.rs on the benchmarks' rolling terrain (a float32 GeoTIFF,
# 407 MB at 10,080 cells a side) with `uav-planner plan --timings`, several times,
# and prints each run's wall time, the plan's own `timings_ms.total`, their
# difference (about the time to map and read the file) and the peak RSS. Not part
# of `cargo test`.
#
#   bash benches/geotiff_read.sh [SIDE] [REPEATS]     (default: 10080 = 100 M cells, 3)
#   BIN=/path/to/uav-planner bash benches/geotiff_read.sh ...   (time another build)
set -euo pipefail
cd "$(dirname "$0")/.."
side=${1:-10080}
repeats=${2:-3}
out=target/large-terrain
mkdir -p "$out"
if [ -z "${BIN:-}" ]; then
    cargo build --release --bin uav-planner --example large_terrain
    BIN=target/release/uav-planner
else
    cargo build --release --example large_terrain
fi
target/release/examples/large_terrain "$side" "$out" >/dev/null
echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo), load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%FT%TZ)"
echo "binary: $BIN ($(stat -c %y "$BIN" | cut -d. -f1)); terrain $out/rolling-$side.tif ($(stat -c %s "$out/rolling-$side.tif") bytes)"
echo
echo "| run | wall s | plan s (timings_ms.total) | wall - plan s | peak RSS GiB |"
echo "|---|---|---|---|---|"
plan=$(mktemp)
trap 'rm -f "$plan" "$plan.time"' EXIT
for run in $(seq "$repeats"); do
    /usr/bin/time -o "$plan.time" -f '%e %M' "$BIN" plan --terrain "$out/rolling-$side.tif" \
        --mission "$out/mission-$side-hybrid.json" --timings --max-cells 200000000 --out "$plan"
    read -r wall kb <"$plan.time"
    total=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["timings_ms"]["total"] / 1e3)' "$plan")
    python3 -c "import sys; w, t, kb = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]); \
print(f'| {sys.argv[4]} | {w:.2f} | {t:.2f} | {w - t:.2f} | {kb / 1048576:.2f} |')" "$wall" "$total" "$kb" "$run"
done
