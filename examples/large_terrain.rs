//! Writes the large-terrain benchmark's inputs (issue 12), not committed: a
//! float32 GeoTIFF of the benchmarks' rolling terrain (`rolling_preset(side, 7)`,
//! 30 m cells) and missions on it: the paper mission scaled by `side / 420` (one
//! UAV corner to corner past the paper's three threat mountains and a fourth, a
//! radar on the diagonal), with the `hybrid` and the `optimal` planner, and its
//! three-UAV version.
//!
//! `cargo run --release --example large_terrain -- SIDE OUT_DIR` writes
//! `OUT_DIR/rolling-SIDE.tif`, `OUT_DIR/mission-SIDE-{hybrid,optimal,3uav}.json`.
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
    for (name, mission) in
        [("hybrid", mission(k, "hybrid", 1)), ("optimal", mission(k, "optimal", 1)), ("3uav", mission(k, "hybrid", 3))]
    {
        std::fs::write(out.join(format!("mission-{side}-{name}.json")), serde_json::to_vec_pretty(&mission)?)?;
    }
    println!("{}", tif.display());
    Ok(())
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
