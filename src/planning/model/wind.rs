//! The wind of a mission and the wind triangle (docs/model.md, "Wind").
//!
//! A mission gives its wind as the meteorologist does: the speed and the direction
//! it blows **from**, degrees clockwise from north, either one uniform wind or
//! `layers` by altitude. The caller gives north as true north; the request layer
//! turns it to the terrain's grid north ([`Wind::turned_by`]) before anything
//! plans, so the planner's [`Wind`] is in the terrain's planar frame.
//!
//! A UAV holds one constant **airspeed**; its ground velocity on a leg is the one
//! along the leg whose difference from the wind has the airspeed's length
//! ([`ground_speed`]). Calm air (no wind, or a wind of speed 0 everywhere) is the
//! planner as it was without wind, bit for bit: every consumer asks
//! [`Wind::is_calm`] and keeps its calm formulas then.

use serde::{Deserialize, Serialize};

/// The largest wind speed a mission may give, m/s (about 216 km/h: beyond
/// hurricane force 12; UAV missions are not flown in it).
pub const MAX_WIND_MPS: f64 = 60.0;

/// One layer of a layered wind: the wind at one altitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindLayer {
    /// Altitude, metres on the DEM's vertical datum (AMSL for the usual DEMs).
    pub altitude_m: f64,
    /// Wind speed, m/s, in `[0, MAX_WIND_MPS]`.
    pub speed_mps: f64,
    /// Where it blows from, degrees clockwise from north, `[0, 360]`.
    pub from_deg: f64,
}

/// The wind of a mission: uniform (`speed_mps`, `from_deg`) or by altitude
/// (`layers`, then `speed_mps` must be 0). Default: calm.
///
/// With layers, the wind at altitude `z` is linear in the wind **vector** between
/// the two layers around `z` (so a veer passes through the weaker winds between,
/// never round the long way), and the nearest layer's wind below the lowest or above
/// the highest layer.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// Wind speed, m/s, in `[0, MAX_WIND_MPS]`; default 0.
    #[serde(default)]
    pub speed_mps: f64,
    /// Where it blows from, degrees clockwise from north, `[0, 360]`; default 0.
    #[serde(default)]
    pub from_deg: f64,
    /// The wind by altitude, in increasing altitude; none for a uniform wind.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub layers: Vec<WindLayer>,
}

/// The horizontal wind vector `[east, north]`, m/s, of a wind of `speed_mps` from
/// `from_deg`: it blows towards `from_deg + 180`.
pub fn wind_vector(speed_mps: f64, from_deg: f64) -> [f64; 2] {
    let (s, c) = from_deg.to_radians().sin_cos();
    [-speed_mps * s, -speed_mps * c]
}

impl Wind {
    /// Whether there is no wind at any altitude (then every result is the calm one).
    pub fn is_calm(&self) -> bool {
        self.speed_mps == 0.0 && self.layers.iter().all(|l| l.speed_mps == 0.0)
    }

    /// The strongest wind speed at any altitude, m/s: the turn radii are planned
    /// for the top airspeed plus this (docs/model.md, "Wind").
    pub fn max_speed_mps(&self) -> f64 {
        self.layers.iter().map(|l| l.speed_mps).fold(self.speed_mps, f64::max)
    }

    /// The horizontal wind vector `[east, north]`, m/s, at altitude `z_m` (see the
    /// type's doc for the interpolation between layers).
    pub fn at(&self, z_m: f64) -> [f64; 2] {
        let (Some(first), Some(last)) = (self.layers.first(), self.layers.last()) else {
            return wind_vector(self.speed_mps, self.from_deg);
        };
        if z_m <= first.altitude_m {
            return wind_vector(first.speed_mps, first.from_deg);
        }
        if z_m >= last.altitude_m {
            return wind_vector(last.speed_mps, last.from_deg);
        }
        let above = self.layers.partition_point(|l| l.altitude_m <= z_m);
        let (lo, hi) = (self.layers[above - 1], self.layers[above]);
        let u = (z_m - lo.altitude_m) / (hi.altitude_m - lo.altitude_m);
        let (a, b) = (wind_vector(lo.speed_mps, lo.from_deg), wind_vector(hi.speed_mps, hi.from_deg));
        [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
    }

    /// The same wind with every direction turned by `degrees` clockwise (into
    /// [0, 360)): a wind given from true north, on a grid whose north is
    /// `degrees` counter-clockwise of true north (true north has the grid bearing
    /// `degrees`), is this wind from grid north. A calm wind is returned as it is.
    pub fn turned_by(&self, degrees: f64) -> Wind {
        if self.is_calm() || degrees == 0.0 {
            return self.clone();
        }
        let turn = |d: f64| {
            let t = (d + degrees).rem_euclid(360.0);
            if t >= 360.0 { 0.0 } else { t }
        };
        Wind {
            speed_mps: self.speed_mps,
            from_deg: turn(self.from_deg),
            layers: self.layers.iter().map(|l| WindLayer { from_deg: turn(l.from_deg), ..*l }).collect(),
        }
    }
}

/// The ground speed along a leg of direction `leg` (`[dx, dy, dz]`, any length
/// but 0) flown at `airspeed_mps` in the horizontal wind `wind` (`[east, north]`):
/// the ground velocity is `g d` with `d` the leg's unit vector and `|g d - w| = v`,
/// so `g = d.w + sqrt((d.w)^2 - |w|^2 + v^2)` (the larger root). In 3D the wind
/// only has the horizontal part: on a climb the horizontal airspeed is smaller
/// and the wind counts with the leg's horizontal share.
///
/// `None` when the UAV makes no headway along the leg at that airspeed (the
/// discriminant is negative, or the larger root is not positive).
pub fn ground_speed(leg: [f64; 3], wind: [f64; 2], airspeed_mps: f64) -> Option<f64> {
    let len = (leg[0] * leg[0] + leg[1] * leg[1] + leg[2] * leg[2]).sqrt();
    if len == 0.0 || !len.is_finite() {
        return None;
    }
    let along = (leg[0] * wind[0] + leg[1] * wind[1]) / len;
    let w2 = wind[0] * wind[0] + wind[1] * wind[1];
    let disc = along * along - w2 + airspeed_mps * airspeed_mps;
    if disc < 0.0 {
        return None;
    }
    let g = along + disc.sqrt();
    (g > 0.0).then_some(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ground speed by brute force: the heading (air velocity direction in
    /// the vertical plane of the leg and across it) that keeps the ground velocity
    /// on the leg, found by scanning the crab angle and bisecting the cross-track
    /// velocity to zero.
    fn brute_ground_speed(leg: [f64; 3], wind: [f64; 2], v: f64) -> Option<f64> {
        let len = (leg[0] * leg[0] + leg[1] * leg[1] + leg[2] * leg[2]).sqrt();
        let d = [leg[0] / len, leg[1] / len, leg[2] / len];
        // The air velocity is g d - w; for a candidate g its length is compared with v.
        let air = |g: f64| {
            let a = [g * d[0] - wind[0], g * d[1] - wind[1], g * d[2]];
            (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
        };
        // Scan g over (0, v + |w| + 1] for the last sign change of air(g) - v.
        let top = v + (wind[0].hypot(wind[1])) + 1.0;
        let n = 20_000;
        let mut found = None;
        for k in 0..n {
            let (a, b) = (top * k as f64 / n as f64, top * (k + 1) as f64 / n as f64);
            if a > 0.0 && (air(a) - v) * (air(b) - v) <= 0.0 {
                found = Some((a, b));
            }
        }
        let (mut lo, mut hi) = found?;
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if (air(lo) - v) * (air(mid) - v) <= 0.0 { hi = mid } else { lo = mid }
        }
        Some(0.5 * (lo + hi))
    }

    #[test]
    fn headwind_tailwind_and_crosswind_are_the_wind_triangle() {
        // A wind from the north (blowing south) at 10 m/s, 30 m/s airspeed.
        let w = wind_vector(10.0, 0.0);
        assert!((w[0]).abs() < 1e-12 && (w[1] + 10.0).abs() < 1e-12, "{w:?}");
        let g = |leg| ground_speed(leg, w, 30.0).unwrap();
        assert!((g([0.0, 1.0, 0.0]) - 20.0).abs() < 1e-12, "north: into the wind");
        assert!((g([0.0, -5.0, 0.0]) - 40.0).abs() < 1e-12, "south: with the wind");
        assert!((g([3.0, 0.0, 0.0]) - 800.0_f64.sqrt()).abs() < 1e-12, "east: crabbing, sqrt(30^2 - 10^2)");
        // A 30 degree climb due north: the horizontal share of the leg meets the wind.
        let c = 30.0_f64.to_radians();
        let climb = [0.0, c.cos(), c.sin()];
        let along = -10.0 * c.cos();
        let expected = along + (along * along - 100.0 + 900.0).sqrt();
        assert!((g(climb) - expected).abs() < 1e-12);
        // Calm: the airspeed.
        assert_eq!(ground_speed([1.0, 2.0, 3.0], [0.0, 0.0], 25.0), Some(25.0));
    }

    #[test]
    fn the_ground_speed_is_the_brute_force_one_on_any_leg() {
        let mut seed = 12345_u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let leg = [next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() - 0.5];
            let wind = wind_vector(next() * 20.0, next() * 360.0);
            let v = 21.0 + next() * 20.0;
            let (g, b) = (ground_speed(leg, wind, v).unwrap(), brute_ground_speed(leg, wind, v).unwrap());
            assert!((g - b).abs() < 1e-6, "{leg:?} {wind:?} {v}: {g} against {b}");
        }
    }

    #[test]
    fn a_headwind_stronger_than_the_airspeed_makes_no_headway() {
        let w = wind_vector(30.0, 0.0);
        assert_eq!(ground_speed([0.0, 1.0, 0.0], w, 30.0), None, "exactly the airspeed: ground speed 0");
        assert_eq!(ground_speed([0.0, 1.0, 0.0], w, 25.0), None);
        assert_eq!(ground_speed([1.0, 0.0, 0.0], w, 25.0), None, "crosswind stronger than the airspeed");
        // Downwind it flies: 30 + 25.
        assert_eq!(ground_speed([0.0, -1.0, 0.0], w, 25.0), Some(55.0));
        assert_eq!(ground_speed([0.0, 0.0, 0.0], w, 25.0), None, "no leg");
    }

    #[test]
    fn layers_are_linear_in_the_vector_and_constant_beyond_the_ends() {
        let wind = Wind {
            speed_mps: 0.0,
            from_deg: 0.0,
            layers: vec![
                WindLayer { altitude_m: 100.0, speed_mps: 10.0, from_deg: 90.0 },
                WindLayer { altitude_m: 300.0, speed_mps: 20.0, from_deg: 180.0 },
            ],
        };
        let near = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12;
        // From the east: blows west, [-10, 0]; from the south: blows north, [0, 20].
        assert!(near(wind.at(0.0), [-10.0, 0.0]));
        assert!(near(wind.at(100.0), [-10.0, 0.0]));
        assert!(near(wind.at(200.0), [-5.0, 10.0]), "{:?}", wind.at(200.0));
        assert!(near(wind.at(250.0), [-2.5, 15.0]));
        assert!(near(wind.at(300.0), [0.0, 20.0]));
        assert!(near(wind.at(5000.0), [0.0, 20.0]));
        assert_eq!(wind.max_speed_mps(), 20.0);
        assert!(!wind.is_calm());
        assert!(Wind::default().is_calm());
        assert!(Wind { from_deg: 270.0, ..Wind::default() }.is_calm());
    }

    #[test]
    fn turning_to_grid_north_adds_the_bearing_of_true_north() {
        let w = Wind { speed_mps: 12.0, from_deg: 350.0, layers: Vec::new() };
        assert!((w.turned_by(15.0).from_deg - 5.0).abs() < 1e-12);
        assert!((w.turned_by(-355.0).from_deg - 355.0).abs() < 1e-9);
        let calm = Wind { speed_mps: 0.0, from_deg: 40.0, layers: Vec::new() };
        assert_eq!(calm.turned_by(3.0), calm, "calm stays as given");
    }
}
