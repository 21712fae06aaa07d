#!/usr/bin/env bash
# Flown J over the grid optimum, per UAV: the paper's three examples (on the `paper`
# preset, 420 x 420 cells of 30 m) and one UAV corner to corner past three threats
# on the real ridge DEM (tests/fixtures/dem/ridge-utm.tif, 73 x 51 cells of 90 m),
# at the paper's 100-150 m/s and at 25-35 m/s, planned with `hybrid` (the method)
# and `optimal`. Prints one Markdown row per UAV and planner: the grid optimum's J
# (`optimal`'s grid track), the fillet-flown and the lattice-flown J, the method
# kept, flown J / grid optimum, the constraint report, and the wall time of the
# whole plan. Not part of `cargo test`.
#
#   bash benches/flown_j.sh
#   BIN=/path/to/uav-planner bash benches/flown_j.sh      (another build)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${BIN:-}" ]; then
    cargo build --release --bin uav-planner
    BIN=target/release/uav-planner
fi
out=target/flown-j
mkdir -p "$out"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%FT%TZ), $(git rev-parse --short HEAD)"
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
ridge = {
    "target": {"x": 406300, "y": 4064400},
    "uavs": [{"id": "uav-1", "start": {"x": 400300, "y": 4060300}}],
    "threats": [
        {"id": "T1", "center": {"x": 401900, "y": 4061500}, "radius_m": 700, "weight": 4},
        {"id": "T2", "center": {"x": 403500, "y": 4062300}, "radius_m": 800, "weight": 4},
        {"id": "T3", "center": {"x": 405000, "y": 4063300}, "radius_m": 700, "weight": 4},
    ],
    "planner": {"algorithm": "hybrid", "population": 50, "iterations": 60, "waypoints": 5, "runs": 10, "seed": 1},
    "coordination": {"holding": "none"},
}
missions = {}
for name in ["paper-mission", "paper-3uav-sequential", "paper-3uav-simultaneous"]:
    missions[name] = ("paper", json.load(open(f"examples/{name}.json")))
for label, speed in [("100-150", [100, 150]), ("25-35", [25, 35])]:
    m = json.loads(json.dumps(ridge))
    m["uavs"][0]["speed_mps"] = {"min": speed[0], "max": speed[1]}
    missions[f"ridge-{label}"] = ("tests/fixtures/dem/ridge-utm.tif", m)
for name, (terrain, m) in missions.items():
    for algorithm in ["hybrid", "optimal"]:
        m = json.loads(json.dumps(m))
        m["planner"]["algorithm"] = algorithm
        json.dump(m, open(f"{out}/{name}-{algorithm}.json", "w"))
    open(f"{out}/{name}.terrain", "w").write(terrain)
PY
for terrain_file in "$out"/*.terrain; do
    name=$(basename "$terrain_file" .terrain)
    for algorithm in hybrid optimal; do
        t0=$(date +%s.%N)
        "$BIN" plan --terrain "$(cat "$terrain_file")" --mission "$out/$name-$algorithm.json" --out "$out/$name-$algorithm.result.json"
        t1=$(date +%s.%N)
        python3 -c "print(f'{$t1 - $t0:.2f}')" > "$out/$name-$algorithm.wall"
    done
done
python3 - "$out" <<'PY'
import glob, json, os, sys
out = sys.argv[1]
print("| mission | planner | UAV | R (m) | grid optimum J | fillet J | lattice J | flown | flown / optimum | ok | wall s |")
print("|---|---|---|---:|---:|---:|---:|---|---:|---|---:|")
for terrain_file in sorted(glob.glob(f"{out}/*.terrain")):
    name = os.path.basename(terrain_file)[: -len(".terrain")]
    optimum = {t["uav_id"]: t["grid_cost"]["total"] for t in json.load(open(f"{out}/{name}-optimal.result.json"))["tracks"]}
    for algorithm in ["hybrid", "optimal"]:
        r = json.load(open(f"{out}/{name}-{algorithm}.result.json"))
        wall = open(f"{out}/{name}-{algorithm}.wall").read().strip()
        for t in r["tracks"]:
            f = t["flyable"]
            lattice = f"{f['lattice']['cost']:.0f}" if f["lattice"] else f"- ({f['lattice_search']['outcome']})"
            print(f"| {name} | {algorithm} | {t['uav_id']} | {t['turn_radius_m']:.0f} | {optimum[t['uav_id']]:.0f} | "
                  f"{f['fillet']['cost']:.0f} | {lattice} | {f['method']} | {t['cost']['total'] / optimum[t['uav_id']]:.3f} | "
                  f"{t['constraints']['ok']} | {wall} |")
PY
