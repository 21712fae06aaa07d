#!/usr/bin/env bash
# The paper's missions end to end (issue 30, small missions): each of
# examples/paper-mission.json (1 UAV), paper-3uav-sequential.json and
# paper-3uav-simultaneous.json planned N times as a fresh `uav-planner plan
# --terrain paper` process; prints the median, min and max wall milliseconds, the
# median of each stage of `--timings`, and checks every result (the coordination
# state each mission asks for, every track's constraints ok, the same tracks on
# every run). Not part of `cargo test`.
#
#   bash benches/small_missions.sh [N] [REFERENCE_DIR]     (default N: 11)
#
# With REFERENCE_DIR (results of another build: REFERENCE_DIR/<mission>.json, made
# by `plan --terrain paper --mission examples/<mission>.json --out ...`, no
# --timings) each mission's result without timings must be the same bytes.
# EXTRA_ARGS (e.g. "--threads 1") are passed to every plan; BIN names another
# binary to time (e.g. an older build's; then nothing is built).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-11}
reference=${2:-}
if [ -z "${BIN:-}" ]; then
    nice cargo build --release --bin uav-planner
fi
bin=${BIN:-target/release/uav-planner}
out=target/small-missions
mkdir -p "$out"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%FT%TZ), commit $(git rev-parse --short HEAD), binary $bin"
echo
echo "| mission | runs | wall ms median | min | max | surface | planners | flyable | fleet | state | constraints ok |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for m in paper-mission paper-3uav-sequential paper-3uav-simultaneous; do
    if [ -n "$reference" ]; then
        # shellcheck disable=SC2086
        "$bin" plan --terrain paper --mission "examples/$m.json" ${EXTRA_ARGS:-} --out "$out/$m.json"
        cmp "$out/$m.json" "$reference/$m.json" || { echo "$m: not the reference's bytes" >&2; exit 1; }
    fi
    python3 - "$bin" "$m" "$runs" "$out" "${EXTRA_ARGS:-}" <<'EOF'
import json, statistics, subprocess, sys, time
bin, m, runs, out, extra = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5].split()
want = {"paper-mission": "simultaneous", "paper-3uav-sequential": "sequential",
        "paper-3uav-simultaneous": "simultaneous"}[m]
walls, stages, tracks = [], {}, None
for k in range(runs):
    path = f"{out}/{m}-timed.json"
    t0 = time.perf_counter()
    subprocess.run([bin, "plan", "--terrain", "paper", "--mission", f"examples/{m}.json", "--timings",
                    *extra, "--out", path], check=True)
    walls.append((time.perf_counter() - t0) * 1e3)
    r = json.load(open(path))
    for s, v in r["timings_ms"].items():
        stages.setdefault(s, []).append(v)
    state = r["coordination"]["state"]
    assert state == want, f"{m}: state {state}"
    assert all(t["constraints"]["ok"] for t in r["tracks"]), f"{m}: a constraint broken"
    these = [(t["uav_id"], [(p["x"], p["y"], p["z"]) for p in t["points"]]) for t in r["tracks"]]
    assert tracks is None or these == tracks, f"{m}: run {k} flew other tracks"
    tracks = these
med = lambda s: f"{statistics.median(stages[s]):.1f}" if s in stages else "-"
print(f"| {m} | {runs} | {statistics.median(walls):.1f} | {min(walls):.1f} | {max(walls):.1f} | "
      f"{med('surface')} | {med('planners')} | {med('flyable')} | {med('fleet')} | {state} | True |")
EOF
done
