//! The EGM96 geoid undulation `N`: the height of the geoid (mean sea level) above
//! the WGS 84 ellipsoid, so that an ellipsoidal height is `h = H + N` for a height
//! `H` above mean sea level.
//!
//! `N` comes from the `egm96` crate's spherical-harmonic evaluation to degree and
//! order 360 ([`egm96::egm96_compute_altitude_offset`], metres, positive where the
//! geoid is above the ellipsoid; about -29.8 m at the ridge fixture, 36.70 N
//! 88.08 W). One evaluation costs about 0.6 ms (measured over 2000 calls, the
//! crate at opt-level 2), too slow for every point of a dense track, so
//! [`GeoidCache`] evaluates it on a fixed global lattice of [`LATTICE_DEG`] (30
//! arc seconds, under 1 km) and interpolates bilinearly between the four nodes
//! around a point, each node evaluated once per export. The lattice is fixed, so the
//! same point gets the same `N` whatever else is exported (same bytes out). The
//! interpolation is far finer than the model: EGM96's shortest wavelength is about
//! 110 km, and against the direct evaluation over the fixture the interpolated
//! `N` differs by at most 9 micrometres (400 points, measured).

use std::collections::HashMap;

use super::ExportError;
use crate::planning::control::RunControl;

/// The spacing of the lattice `N` is evaluated on, degrees (30 arc seconds).
pub const LATTICE_DEG: f64 = 1.0 / 120.0;

/// The geoid undulation at a position, evaluated directly (no cache).
///
/// # Arguments
/// * `lat_deg`, `lon_deg` - WGS 84 degrees.
///
/// # Returns
/// `N`, metres (geoid above the ellipsoid).
///
/// Complexity: O(360^2), about 0.6 ms.
pub fn undulation_m(lat_deg: f64, lon_deg: f64) -> f64 {
    egm96::egm96_compute_altitude_offset(lat_deg, lon_deg)
}

/// `N` interpolated on the lattice, each node evaluated once (see the module doc).
/// One per export.
pub struct GeoidCache<'c> {
    nodes: HashMap<(i64, i64), f64>,
    ctl: &'c RunControl<'c>,
}

impl<'c> GeoidCache<'c> {
    /// An empty cache whose evaluations poll the cancel flag of `ctl`.
    pub fn new(ctl: &'c RunControl<'c>) -> GeoidCache<'c> {
        GeoidCache { nodes: HashMap::new(), ctl }
    }

    fn node(&mut self, i: i64, j: i64) -> Result<f64, ExportError> {
        if let Some(n) = self.nodes.get(&(i, j)) {
            return Ok(*n);
        }
        self.ctl.checkpoint()?;
        let n = undulation_m(i as f64 * LATTICE_DEG, j as f64 * LATTICE_DEG);
        self.nodes.insert((i, j), n);
        Ok(n)
    }

    /// `N` at a position, metres, bilinear between the lattice nodes around it.
    ///
    /// # Errors
    /// [`ExportError::Canceled`] when the flag is set before a new node is evaluated.
    pub fn undulation_m(&mut self, lat_deg: f64, lon_deg: f64) -> Result<f64, ExportError> {
        let (u, v) = (lat_deg / LATTICE_DEG, lon_deg / LATTICE_DEG);
        let (i, j) = (u.floor(), v.floor());
        let (fu, fv) = (u - i, v - j);
        let (i, j) = (i as i64, j as i64);
        let n00 = self.node(i, j)?;
        let n10 = self.node(i + 1, j)?;
        let n01 = self.node(i, j + 1)?;
        let n11 = self.node(i + 1, j + 1)?;
        Ok(n00 * (1.0 - fu) * (1.0 - fv) + n10 * fu * (1.0 - fv) + n01 * (1.0 - fu) * fv + n11 * fu * fv)
    }

    /// The ellipsoidal height of a point `amsl_m` above mean sea level: `H + N`.
    ///
    /// # Errors
    /// As [`undulation_m`](Self::undulation_m).
    pub fn ellipsoidal_height_m(&mut self, lat_deg: f64, lon_deg: f64, amsl_m: f64) -> Result<f64, ExportError> {
        Ok(amsl_m + self.undulation_m(lat_deg, lon_deg)?)
    }

    /// How many lattice nodes were evaluated.
    pub fn evaluated(&self) -> usize {
        self.nodes.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fixture_undulation_is_about_minus_29_7_m_and_the_lattice_agrees_with_the_model() {
        let n = undulation_m(36.70140, -88.08274);
        assert!((n + 29.7).abs() < 0.5, "{n}");
        let ctl = RunControl::unattended();
        let mut cache = GeoidCache::new(&ctl);
        for k in 0..25 {
            let f = k as f64 / 24.0;
            let (lat, lon) = (36.68 + 0.041 * f, -88.12 + 0.073 * (1.0 - f) * f * 4.0);
            let direct = undulation_m(lat, lon);
            let cached = cache.undulation_m(lat, lon).unwrap();
            assert!((direct - cached).abs() < 1e-3, "{lat} {lon}: {direct} vs {cached}");
        }
        assert!(cache.evaluated() < 100, "{} nodes", cache.evaluated());
        // The sign: the geoid is above the ellipsoid at 0 N 0 E (+17.2 m) and below
        // it at Houston (-28.4 m); the crate's own check values, within its 0.5 m.
        assert!((undulation_m(0.0, 0.0) - 17.22).abs() < 0.5);
        assert!((undulation_m(29.7604, -95.3698) + 28.41).abs() < 0.5);
        let h = cache.ellipsoidal_height_m(36.7014, -88.08274, 100.0).unwrap();
        assert!((h - 100.0 - cache.undulation_m(36.7014, -88.08274).unwrap()).abs() < 1e-12);
    }

    #[test]
    fn a_canceled_export_stops_before_evaluating() {
        let flag = std::sync::atomic::AtomicBool::new(true);
        let never = |_| {};
        let ctl = RunControl::new(&flag, &never);
        let mut cache = GeoidCache::new(&ctl);
        assert_eq!(cache.undulation_m(10.0, 10.0), Err(ExportError::Canceled));
    }
}
