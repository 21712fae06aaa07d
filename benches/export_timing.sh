#!/usr/bin/env bash
# The export time of a job on a large terrain: the service
# plans the cropped three-UAV mission of examples/large_terrain.rs (`local`) on
# the benchmarks' rolling terrain, then downloads the PNG map and the layers
# several times each, timing every download (curl's time_total) and printing the
# bytes' digest, so two builds can be compared export for export. Not part of
# `cargo test`.
#
#   bash benches/export_timing.sh [SIDE] [REPEATS]     (default: 5040 = 25 M cells, 3)
#   BIN=/path/to/uav-planner bash benches/export_timing.sh ...   (time another build)
#   EXPORTS="render.png render.svg" bash benches/export_timing.sh ...   (only those)
#
# The first download of each export is the cold one (nothing of the job in memory
# beyond the parsed grid the job left in the replica's cache); the later ones
# show what a replica keeps between requests. The inputs are generated into
# target/large-terrain (as benches/large_terrain.sh does); at 10,080 cells a side
# (100 M) the server needs about 6 GB (it caches the fused terrain beside the
# terrain's grid).
set -euo pipefail
cd "$(dirname "$0")/.."
side=${1:-5040}
repeats=${2:-3}
out=target/large-terrain
mkdir -p "$out"
if [ -z "${BIN:-}" ]; then
    cargo build --release --bin uav-planner --example large_terrain
    BIN=target/release/uav-planner
else
    cargo build --release --example large_terrain
fi
echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo), load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%FT%TZ)"
echo "binary: $BIN ($(stat -c %y "$BIN" | cut -d. -f1))"
target/release/examples/large_terrain "$side" "$out" >/dev/null

data=$(mktemp -d)
port=${PORT:-18094}
"$BIN" serve --listen "127.0.0.1:$port" --data-dir "$data" --export-timeout 3600 \
    >"$out/export-serve.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true; rm -rf "$data"' EXIT
for _ in $(seq 100); do curl -sf "http://127.0.0.1:$port/livez" >/dev/null && break; sleep 0.1; done
api="http://127.0.0.1:$port/v1"
terrain=$(curl -sf -H "content-type: application/octet-stream" --data-binary "@$out/rolling-$side.tif" "$api/terrains?name=large" \
    | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
job=$(python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); m["terrain_id"]=sys.argv[2]; print(json.dumps(m))' \
    "$out/mission-$side-local.json" "$terrain" \
    | curl -sf -H 'content-type: application/json' --data-binary @- "$api/missions" \
    | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
t0=$(date +%s.%N)
while :; do
    status=$(curl -sf "$api/jobs/$job" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')
    case $status in succeeded) break ;; failed|canceled) echo "job $job $status" >&2; exit 1 ;; esac
    sleep 0.2
done
t1=$(date +%s.%N)
digest=$(curl -sf "$api/jobs/$job" \
    | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["result"], sort_keys=True))' | sha256sum | cut -c1-16)
echo "$((side * side)) cells, mission local (3 UAVs, cropped): queued to succeeded $(python3 -c "print(f'{$t1 - $t0:.1f}')") s, result sha256 $digest"
echo
echo "| export | bytes | sha256 (first 16) | first s | later s (each) |"
echo "|---|---|---|---|---|"
for path in ${EXPORTS:-render.png render.svg layers/fused.asc layers/threat.asc layers/surface.asc}; do
    times=()
    for _ in $(seq "$repeats"); do
        times+=("$(curl -sf -o "$out/export.bin" -w '%{time_total}' "$api/jobs/$job/$path")")
    done
    bytes=$(stat -c %s "$out/export.bin")
    digest=$(sha256sum "$out/export.bin" | cut -c1-16)
    echo "| $path | $bytes | $digest | ${times[0]} | ${times[*]:1} |"
done
rm -f "$out/export.bin"
hwm=$(awk '/VmHWM/ {printf "%.2f", $2 / 1048576}' "/proc/$server/status")
echo
echo "server peak RSS $hwm GiB"
