//! Writes the large-terrain benchmark's inputs (docs/large-terrains.md), not committed: a
//! float32 GeoTIFF of the benchmarks' rolling terrain (`rolling_preset(side, 7)`,
//! 30 m cells) and missions on it: the paper mission scaled by `side / 420` (one
//! UAV corner to corner past the paper's three threat mountains and a fourth, a
//! radar on the diagonal), with the `hybrid` and the `optimal` planner, and its
//! three-UAV version; and a three-UAV mission on a part of the terrain (`local`),
//! cropped to the mission by default and on the whole terrain (`-whole`).
//!
//! `cargo run --release --example large_terrain -- SIDE OUT_DIR` writes
//! `OUT_DIR/rolling-SIDE.tif`, `OUT_DIR/mission-SIDE-{hybrid,optimal,3uav}.json` and
//! `OUT_DIR/mission-SIDE-local{,-whole,-optimal,-optimal-whole}.json`.
//! `benches/large_terrain.sh` runs it and plans them.

use std::path::PathBuf;

use serde_json::{Value, json};
use uav_planner::terrain::formats::write_geotiff_f32;
use uav_planner::terrain::synthetic::{generate, rolling_preset};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let side: usize = args.next().ok_or("usage: large_terrain SIDE OUT_DIR")?.parse()?;
    let out = PathBuf::from(args.next().ok_or("usage: large_terrain SIDE OUT_DIR")?);
    std::fs::create_dir_all(&out)?;
    let tif = out.join(format!("rolling-{side}.tif"));
    if !tif.exists() {
        let grid = generate(&rolling_preset(side, 7), u64::MAX)?;
        std::fs::write(&tif, write_geotiff_f32(&grid)?)?;
    }
    let k = side as f64 / 420.0;
    let extent = side as f64 * 30.0;
    let missions = [
        ("hybrid", mission(k, "hybrid", 1)),
        ("optimal", mission(k, "optimal", 1)),
        ("3uav", mission(k, "hybrid", 3)),
        ("local", local_mission(extent, "hybrid", None)),
        ("local-whole", local_mission(extent, "hybrid", Some(false))),
        ("local-optimal", local_mission(extent, "optimal", None)),
        ("local-optimal-whole", local_mission(extent, "optimal", Some(false))),
    ];
    for (name, mission) in missions {
        std::fs::write(out.join(format!("mission-{side}-{name}.json")), serde_json::to_vec_pretty(&mission)?)?;
    }
    println!("{}", tif.display());
    Ok(())
}

/// Three small UAVs (25 to 35 m/s) within 30 km of a target near the middle of a
/// terrain `extent` metres a side, past a radar and a mountain: a mission on a part
/// of the terrain (crop to the mission, docs/large-terrains.md); `crop` sets
/// `planner.crop_to_mission`.
fn local_mission(extent: f64, algorithm: &str, crop: Option<bool>) -> Value {
    let (cx, cy) = (0.55 * extent, 0.5 * extent);
    let p = |dx: f64, dy: f64| json!({ "x": cx + dx, "y": cy + dy });
    let speed = json!({ "min": 25.0, "max": 35.0 });
    let uavs: Vec<Value> = [(-15000.0, -8000.0), (-12000.0, 9000.0), (10000.0, -12000.0)]
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| json!({ "id": format!("uav-{}", i + 1), "start": p(x, y), "speed_mps": speed }))
        .collect();
    let mut planner = json!({ "algorithm": algorithm, "seed": 1 });
    if let Some(crop) = crop {
        planner["crop_to_mission"] = json!(crop);
    }
    json!({
        "target": p(0.0, 0.0),
        "uavs": uavs,
        "threats": [
            { "id": "R1", "center": p(-7000.0, -3500.0), "radius_m": 2000.0 },
            { "id": "M1", "center": p(-4000.0, 5000.0), "peak": { "height_m": 400.0, "spread_m": { "x": 2500.0, "y": 2000.0 } } },
        ],
        "planner": planner
    })
}

/// The paper mission (examples/paper-3uav-simultaneous.json's points) scaled by `k`,
/// with a radar of 15 % of the diagonal on the diagonal besides its mountains.
fn mission(k: f64, algorithm: &str, uavs: usize) -> Value {
    let p = |x: f64, y: f64| json!({ "x": x * k, "y": y * k });
    let starts = [(300.0, 378.0), (600.0, 7800.0), (7500.0, 600.0)];
    let uavs: Vec<Value> = starts[..uavs]
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| json!({ "id": format!("uav-{}", i + 1), "start": p(x, y) }))
        .collect();
    let mountain = |id: &str, (x, y): (f64, f64), h: f64, (sx, sy): (f64, f64)| json!({ "id": id, "center": p(x, y), "peak": { "height_m": h, "spread_m": p(sx, sy) } });
    json!({
        "target": p(12000.0, 11100.0),
        "uavs": uavs,
        "threats": [
            mountain("M1", (1500.0, 3000.0), 400.0, (6000.0, 3900.0)),
            mountain("M2", (6000.0, 12000.0), 450.0, (6000.0, 5100.0)),
            mountain("M3", (10500.0, 3000.0), 530.0, (3300.0, 4800.0)),
            { "id": "R1", "center": p(6500.0, 6000.0), "radius_m": 2400.0 * k },
        ],
        "planner": { "algorithm": algorithm, "seed": 1 },
        "coordination": { "holding": "none" }
    })
}
