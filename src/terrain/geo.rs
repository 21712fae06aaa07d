//! The georeference's conversions between a grid's planar frame and WGS 84 ([`Georef::planar_of`],
//! [`Georef::lat_lon_of`], exact through the terrain's [`PlanningFrame`]; see
//! [`crate::terrain::crs`]).

use super::crs::PlanningFrame;
pub use super::geodesy::{WGS84_A, WGS84_B, WGS84_F, vincenty_distance_m};
use super::grid::{GeodeticAnchor, Georef, Point2};

impl Georef {
    /// The georeference of a grid in an unknown local frame placed on Earth by one
    /// of its planar points: its frame is a transverse Mercator (scale 1) about that
    /// position, which is exact only when the local frame is true-scale and north-up
    /// there (see [`PlanningFrame::anchor_error_m`] for the bound).
    ///
    /// # Arguments
    /// * `at` - the planar point, metres, in the grid's frame.
    /// * `lat_deg`, `lon_deg` - its WGS 84 position, degrees.
    pub fn anchored(at: Point2, lat_deg: f64, lon_deg: f64) -> Georef {
        Georef {
            geodetic_anchor: Some(GeodeticAnchor { x_m: at.x, y_m: at.y, lat_deg, lon_deg }),
            frame: PlanningFrame::transverse_mercator(lat_deg, lon_deg, at).ok(),
            ..Georef::default()
        }
    }

    /// The planning frame positions convert through: the stored one, or for a
    /// georeference that carries only an anchor, the transverse Mercator about it.
    pub fn planning_frame(&self) -> Option<PlanningFrame> {
        if let Some(f) = &self.frame {
            return Some(f.clone());
        }
        let a = self.geodetic_anchor?;
        PlanningFrame::transverse_mercator(a.lat_deg, a.lon_deg, a.planar()).ok()
    }

    /// Whether the grid has a position on Earth.
    pub fn is_positioned(&self) -> bool {
        self.frame.is_some() || self.geodetic_anchor.is_some()
    }

    /// The planar point (metres, the grid's frame) of a WGS 84 position: one
    /// `proj4rs` transform through [`Georef::frame`].
    ///
    /// # Returns
    /// `None` when the grid has no position on Earth (or the position is outside
    /// the frame's domain).
    pub fn planar_of(&self, lat_deg: f64, lon_deg: f64) -> Option<Point2> {
        match &self.frame {
            Some(f) => f.planar_of(lat_deg, lon_deg),
            None => self.planning_frame()?.planar_of(lat_deg, lon_deg),
        }
    }

    /// The grid bearing of true north at the planar point `at`, degrees clockwise
    /// from the grid's north (the meridian convergence there, with the sign that
    /// turns a true bearing into a grid one by adding it): the direction of a
    /// 0.0001 degree (about 11 m) step north from `at`, through the frame. `None`
    /// when the grid has no position on Earth (or `at` is outside the frame's
    /// domain, or too near a pole for the step).
    pub fn grid_bearing_of_true_north(&self, at: Point2) -> Option<f64> {
        let (lat, lon) = self.lat_lon_of(at)?;
        if lat + 1e-4 > 90.0 {
            return None;
        }
        let q = self.planar_of(lat + 1e-4, lon)?;
        let (dx, dy) = (q.x - at.x, q.y - at.y);
        (dx.is_finite() && dy.is_finite() && (dx != 0.0 || dy != 0.0)).then(|| dx.atan2(dy).to_degrees())
    }

    /// The WGS 84 `(lat_deg, lon_deg)` of a planar point of the grid's frame.
    ///
    /// # Returns
    /// `None` when the grid has no position on Earth (or the point is outside the
    /// frame's domain).
    pub fn lat_lon_of(&self, p: Point2) -> Option<(f64, f64)> {
        match &self.frame {
            Some(f) => f.lat_lon_of(p),
            None => self.planning_frame()?.lat_lon_of(p),
        }
    }
}
