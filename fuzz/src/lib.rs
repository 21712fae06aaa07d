//! Helpers shared by the fuzz targets.

use std::sync::Once;

/// The GeoTIFF reader runs the `tiff` decoder under `catch_unwind` and reports a
/// panic inside it as a typed `Malformed` error. libFuzzer's panic hook would
/// abort on those caught panics too, so this hook ignores panics raised in the
/// `tiff` crate's own source and aborts on every other one (ours).
pub fn tolerate_caught_tiff_panics() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_tiff = info.location().is_some_and(|l| l.file().contains("/tiff-"));
            if !in_tiff {
                default(info);
                std::process::abort();
            }
        }));
    });
}
