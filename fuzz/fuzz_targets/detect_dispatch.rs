//! Format detection plus dispatch (`read_terrain`), the path every upload takes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uav_planner::terrain::formats::{ReadLimits, detect_format, read_terrain};

fuzz_target!(|data: &[u8]| {
    uav_planner_fuzz::tolerate_caught_tiff_panics();
    let detected = detect_format(data);
    match read_terrain(data, &ReadLimits::default()) {
        Ok((grid, format)) => {
            assert_eq!(Some(format), detected);
            assert_eq!(grid.heights().len(), grid.cols() * grid.rows());
        }
        Err(e) => {
            // A message for the user, and UnknownFormat exactly when nothing was detected.
            assert!(!e.to_string().is_empty());
            let unknown = matches!(e, uav_planner::terrain::formats::FormatError::UnknownFormat);
            assert_eq!(unknown, detected.is_none());
        }
    }
});
