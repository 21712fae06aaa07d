//! The SurferDsbb reader on arbitrary bytes (no detection): it must return a grid or a
//! typed error, never panic, hang or allocate for a size it has not checked.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uav_planner::terrain::formats::{ReadLimits, TerrainFormat, read_terrain_as};

fuzz_target!(|data: &[u8]| {
    if let Ok(grid) = read_terrain_as(data, TerrainFormat::SurferDsbb, &ReadLimits::default()) {
        assert_eq!(grid.heights().len(), grid.cols() * grid.rows());
        assert!(grid.heights().iter().all(|h| !h.is_infinite()));
    }
});
