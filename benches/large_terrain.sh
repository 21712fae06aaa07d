#!/usr/bin/env bash
# Large terrains (docs/large-terrains.md): wall time, peak RSS and J of
# one UAV's plan on 25 M and 100 M cells, hybrid (coarse to fine by default) against
# the exact `optimal`, a three-UAV mission on 100 M cells, and the service
# accepting and planning the 100 M-cell file over HTTP. Not part of `cargo test`.
#
#   bash benches/large_terrain.sh [SIDE...]      (default: 5040 10080)
#
# The inputs are generated, not committed (examples/large_terrain.rs: the
# benchmarks' rolling terrain written as a float32 GeoTIFF, 407 MB at 10,080 cells a
# side, and the paper mission scaled to it) into target/large-terrain. Each plan is
# a fresh `uav-planner plan` process under /usr/bin/time; the script fails when a
# hybrid track costs more than 1.05 x the optimum or breaks a constraint.
set -euo pipefail
cd "$(dirname "$0")/.."
sides=("$@")
[ ${#sides[@]} -eq 0 ] && sides=(5040 10080)
out=target/large-terrain
mkdir -p "$out"
cargo build --release --bin uav-planner --example large_terrain
bin=target/release/uav-planner
echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo), $(date -u +%FT%TZ)"

# plan SIDE NAME: prints "wall_s|rss_gib|J_grid|J_flown|ok|how|state|window" of one run.
plan() {
    local side=$1 name=$2
    /usr/bin/time -f '%e %M' -o "$out/time-$side-$name" \
        "$bin" plan --terrain "$out/rolling-$side.tif" --mission "$out/mission-$side-$name.json" \
        --timings --max-cells 200000000 --out "$out/result-$side-$name.json"
    python3 - "$out/time-$side-$name" "$out/result-$side-$name.json" <<'EOF'
import json, sys
wall, rss_kb = open(sys.argv[1]).read().split()
r = json.load(open(sys.argv[2]))
grid = sum(t["grid_cost"]["total"] for t in r["tracks"])
flown = sum(t["cost"]["total"] for t in r["tracks"])
ok = all(t["constraints"]["ok"] for t in r["tracks"])
c2f = r["tracks"][0].get("coarse_to_fine")
how = f"k = {c2f['factor']}, {c2f['widenings']} widenings" if c2f else "full resolution"
w = r["surface"].get("window")
window = f"window {w['cols']} x {w['rows']} cells, {w['attempts']} attempt(s)" if w else "whole terrain"
print(wall, f"{int(rss_kb) / 1048576:.2f}", f"{grid:.0f}", f"{flown:.0f}", ok, how, r["coordination"]["state"], window, sep="|")
EOF
}

echo
echo "| cells | planner | wall s | peak RSS GiB | J (grid track) | vs optimal | J (flown) | constraints ok | how |"
echo "|---|---|---|---|---|---|---|---|---|"
for side in "${sides[@]}"; do
    target/release/examples/large_terrain "$side" "$out" >/dev/null
    IFS='|' read -r ow orss og of ook _ < <(plan "$side" optimal)
    IFS='|' read -r hw hrss hg hf hok hhow _ < <(plan "$side" hybrid)
    cells=$((side * side))
    ratio=$(python3 -c "print(f'{$hg / $og:.4f}')")
    echo "| $cells | optimal | $ow | $orss | $og | 1 | $of | $ook | exact |"
    echo "| $cells | hybrid | $hw | $hrss | $hg | $ratio | $hf | $hok | $hhow |"
    python3 -c "import sys; sys.exit(0 if $hg <= 1.05 * $og and '$hok' == 'True' else 1)" \
        || { echo "hybrid on $side: J $hg over 1.05 x $og, or constraints broken" >&2; exit 1; }
done
last=${sides[-1]}
IFS="|" read -r w rss g f ok how state _ < <(plan "$last" 3uav)
echo "| $((last * last)) | hybrid, 3 UAVs | $w | $rss | $g (sum) | - | $f | $ok | $how; $state |"

# A mission on a part of the terrain: cropped to it (the default above 8 M cells)
# and on the whole terrain. The exact planner must find the same optimum both ways.
for name in local-optimal-whole local-optimal local-whole local; do
    IFS='|' read -r w rss g f ok how state window < <(plan "$last" "$name")
    echo "| $((last * last)) | $name, 3 UAVs | $w | $rss | $g (sum) | - | $f | $ok | $window; $how; $state |"
    case $name in
        local-optimal-whole) exact_whole=$g ;;
        local-optimal) python3 -c "import sys; sys.exit(0 if abs($g - $exact_whole) <= 1 + 1e-6 * $exact_whole else 1)" \
            || { echo "cropping changed the optimum: $g against $exact_whole" >&2; exit 1; } ;;
    esac
done

# The service: upload the largest file and plan it over HTTP.
data=$(mktemp -d)
port=18093
"$bin" serve --listen "127.0.0.1:$port" --data-dir "$data" >"$out/serve.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true; rm -rf "$data"' EXIT
for _ in $(seq 100); do curl -sf "http://127.0.0.1:$port/livez" >/dev/null && break; sleep 0.1; done
t0=$(date +%s.%N)
terrain=$(curl -sf -H "content-type: application/octet-stream" --data-binary "@$out/rolling-$last.tif" "http://127.0.0.1:$port/v1/terrains?name=large" \
    | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
t1=$(date +%s.%N)
# run_job SEED START_X: submits the hybrid mission with that seed and uav-1 started at
# START_X, waits for it to succeed, prints its queued-to-succeeded seconds.
run_job() {
    local t=$(date +%s.%N) job status
    job=$(python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); m["terrain_id"]=sys.argv[2]; m["planner"]["seed"]=int(sys.argv[3]); m["uavs"][0]["start"]["x"]=float(sys.argv[4]); print(json.dumps(m))' \
        "$out/mission-$last-hybrid.json" "$terrain" "$1" "$2" \
        | curl -sf -H 'content-type: application/json' --data-binary @- "http://127.0.0.1:$port/v1/missions" \
        | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
    while :; do
        status=$(curl -sf "http://127.0.0.1:$port/v1/jobs/$job" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')
        case $status in succeeded) break ;; failed|canceled) echo "job $job $status" >&2; exit 1 ;; esac
        sleep 0.2
    done
    python3 -c "print(f'{$(date +%s.%N) - $t:.1f}')"
}
first=$(run_job 1 7200)
# A second mission on the same terrain (another seed, uav-1 started elsewhere; the
# same threats and constraints): its surface comes from the replica's cache.
second=$(run_job 2 9000)
reused=$(curl -sf "http://127.0.0.1:$port/metrics" | awk '/^uav_surfaces_total\{outcome="reused"\}/ {print $2}')
[ "$reused" = 1 ] || { echo "the second mission did not reuse the surface (reused = $reused)" >&2; exit 1; }
hwm=$(awk '/VmHWM/ {printf "%.2f", $2 / 1048576}' "/proc/$server/status")
echo
echo "service, $((last * last)) cells: upload $(python3 -c "print(f'{$t1 - $t0:.1f}')") s, mission queued to succeeded $first s, a second mission on the same terrain $second s (surface reused), server peak RSS $hwm GiB"
