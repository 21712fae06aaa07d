//! Flying a track at one constant airspeed in the mission's wind
//! (docs/model.md, "Wind"): every leg's ground speed from the wind triangle
//! ([`ground_speed`]), the flight time `T(v)` as the sum of the legs' lengths over
//! their ground speeds, and the airspeed for a given flight time by a bracketed
//! solve. In calm air the track is [`StillAir`] (`T(v) = L / v`, exactly as
//! without wind).

use crate::planning::coordination::{Cruise, StillAir};
use crate::planning::model::mission::Interval;
use crate::planning::model::track::{Track, TrackPoint, distance_3d};
use crate::planning::model::wind::{Wind, ground_speed};

/// Bisection steps of [`Legs::airspeed_for`] at most: the bracket halves each
/// step, so 200 reach the spacing of adjacent doubles from any airspeed range.
const BISECTION_STEPS: usize = 200;

/// One straight leg between consecutive track points.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Leg {
    /// 3D length, metres.
    length_m: f64,
    /// `[dx, dy, dz]`, metres.
    delta: [f64; 3],
    /// The wind at the leg's mean altitude, `[east, north]` m/s (grid frame).
    wind: [f64; 2],
}

/// The legs of a track in a wind: its flight time at any airspeed.
#[derive(Debug, Clone, PartialEq)]
pub struct Legs {
    legs: Vec<Leg>,
}

impl Legs {
    /// The legs between consecutive `points` in `wind` (a leg of length 0 takes no time).
    pub fn of(points: &[TrackPoint], wind: &Wind) -> Legs {
        let legs = points
            .windows(2)
            .map(|w| Leg {
                length_m: distance_3d(&w[0], &w[1]),
                delta: [w[1].x - w[0].x, w[1].y - w[0].y, w[1].z - w[0].z],
                wind: wind.at(0.5 * (w[0].z + w[1].z)),
            })
            .collect();
        Legs { legs }
    }

    /// Each leg's ground speed at `airspeed_mps`, in track order; `None` for a leg
    /// the UAV makes no headway on, and the airspeed itself for a leg of length 0.
    pub fn ground_speeds(&self, airspeed_mps: f64) -> Vec<Option<f64>> {
        (self.legs.iter())
            .map(|l| if l.length_m == 0.0 { Some(airspeed_mps) } else { ground_speed(l.delta, l.wind, airspeed_mps) })
            .collect()
    }

    /// Each leg's flight time at `airspeed_mps`, seconds, in track order (infinite
    /// on a leg without headway).
    pub fn leg_times_s(&self, airspeed_mps: f64) -> Vec<f64> {
        (self.legs.iter().zip(self.ground_speeds(airspeed_mps)))
            .map(|(l, g)| match g {
                _ if l.length_m == 0.0 => 0.0,
                Some(g) => l.length_m / g,
                None => f64::INFINITY,
            })
            .collect()
    }
}

impl Cruise for Legs {
    fn flight_s(&self, airspeed_mps: f64) -> f64 {
        self.leg_times_s(airspeed_mps).iter().sum()
    }

    /// Bisection on `[min, max]` (the flight time decreases with the airspeed: every
    /// leg's ground speed does), stopping when the bracket no longer shrinks;
    /// deterministic.
    fn airspeed_for(&self, flight_s: f64, range: Interval) -> f64 {
        if flight_s >= self.flight_s(range.min) {
            return range.min;
        }
        if flight_s <= self.flight_s(range.max) {
            return range.max;
        }
        let (mut slow, mut fast) = (range.min, range.max);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (slow + fast);
            if mid <= slow || mid >= fast {
                break;
            }
            if self.flight_s(mid) > flight_s { slow = mid } else { fast = mid }
        }
        // The end whose flight time is the nearer.
        let miss = |v: f64| (self.flight_s(v) - flight_s).abs();
        if miss(slow) < miss(fast) { slow } else { fast }
    }
}

/// A track's flight times: [`StillAir`] of its length in calm air, its [`Legs`]
/// in wind.
#[derive(Debug, Clone, PartialEq)]
pub enum TrackCruise {
    /// Calm air: `T(v) = L / v`.
    Still(StillAir),
    /// Wind: the legs.
    Wind(Legs),
}

impl TrackCruise {
    /// The flight times of `track` (its points and `length_m`) in `wind`.
    pub fn of(track: &Track, wind: &Wind) -> TrackCruise {
        if wind.is_calm() {
            TrackCruise::Still(StillAir { length_m: track.length_m })
        } else {
            TrackCruise::Wind(Legs::of(&track.points, wind))
        }
    }

    /// As a [`Cruise`].
    pub fn as_cruise(&self) -> &dyn Cruise {
        match self {
            TrackCruise::Still(s) => s,
            TrackCruise::Wind(l) => l,
        }
    }
}

impl Cruise for TrackCruise {
    fn flight_s(&self, airspeed_mps: f64) -> f64 {
        self.as_cruise().flight_s(airspeed_mps)
    }

    fn airspeed_for(&self, flight_s: f64, range: Interval) -> f64 {
        self.as_cruise().airspeed_for(flight_s, range)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::model::wind::WindLayer;

    fn point(x: f64, y: f64, z: f64) -> TrackPoint {
        TrackPoint { x, y, z, lat: None, lon: None, agl_m: 0.0, t_s: 0.0, groundspeed_mps: None }
    }

    /// A square circuit with a climb and a dive: every heading against the wind.
    fn circuit() -> Vec<TrackPoint> {
        vec![
            point(0.0, 0.0, 100.0),
            point(3000.0, 0.0, 100.0),
            point(3000.0, 3000.0, 400.0),
            point(0.0, 3000.0, 400.0),
            point(0.0, 500.0, 150.0),
            point(0.0, 500.0, 150.0),
            point(2000.0, 2000.0, 120.0),
        ]
    }

    fn wind() -> Wind {
        Wind { speed_mps: 12.0, from_deg: 250.0, layers: Vec::new() }
    }

    #[test]
    fn the_flight_time_decreases_with_the_airspeed() {
        let layered = Wind {
            speed_mps: 0.0,
            from_deg: 0.0,
            layers: vec![
                WindLayer { altitude_m: 100.0, speed_mps: 5.0, from_deg: 0.0 },
                WindLayer { altitude_m: 400.0, speed_mps: 18.0, from_deg: 120.0 },
            ],
        };
        for w in [wind(), layered] {
            let legs = Legs::of(&circuit(), &w);
            let times: Vec<f64> = (0..=200).map(|k| legs.flight_s(20.0 + 0.1 * k as f64)).collect();
            assert!(times.iter().all(|t| t.is_finite()));
            assert!(times.windows(2).all(|p| p[1] < p[0]), "{times:?}");
        }
    }

    #[test]
    fn the_airspeed_for_a_flight_time_flies_it_in_that_time() {
        let legs = Legs::of(&circuit(), &wind());
        let range = Interval { min: 25.0, max: 35.0 };
        let (slowest, fastest) = (legs.flight_s(25.0), legs.flight_s(35.0));
        for k in 0..=20 {
            let t = fastest + (slowest - fastest) * k as f64 / 20.0;
            let v = legs.airspeed_for(t, range);
            assert!((range.min..=range.max).contains(&v), "{v}");
            assert!((legs.flight_s(v) - t).abs() < 1e-9 * t, "{t}: {v} flies {}", legs.flight_s(v));
        }
        assert_eq!(legs.airspeed_for(slowest + 10.0, range), 25.0, "too long: the slowest airspeed");
        assert_eq!(legs.airspeed_for(fastest - 10.0, range), 35.0, "too short: the fastest airspeed");
    }

    #[test]
    fn in_calm_air_the_cruise_is_the_length_over_the_airspeed() {
        let points = circuit();
        let legs = Legs::of(&points, &Wind::default());
        let length: f64 = points.windows(2).map(|w| distance_3d(&w[0], &w[1])).sum();
        assert!((legs.flight_s(30.0) - length / 30.0).abs() < 1e-9);
        let mut t = crate::planning::fleet::testkit::track(&[(0.0, 0.0, 1.0), (100.0, 0.0, 1.0)], &[0, 1], 10.0, 0.0);
        t.points = points;
        assert!(matches!(TrackCruise::of(&t, &Wind::default()), TrackCruise::Still(_)));
        assert!(matches!(TrackCruise::of(&t, &wind()), TrackCruise::Wind(_)));
    }

    #[test]
    fn a_headwind_as_fast_as_the_airspeed_has_no_flight_time() {
        // Due north into a 30 m/s wind from the north.
        let points = [point(0.0, 0.0, 100.0), point(0.0, 1000.0, 100.0)];
        let legs = Legs::of(&points, &Wind { speed_mps: 30.0, from_deg: 0.0, layers: Vec::new() });
        assert_eq!(legs.ground_speeds(30.0), vec![None]);
        assert_eq!(legs.flight_s(30.0), f64::INFINITY);
        assert!((legs.flight_s(40.0) - 100.0).abs() < 1e-9);
    }

    #[test]
    fn the_coordinated_airspeeds_reproduce_the_common_arrival_time() {
        use crate::planning::coordination::{CoordinationRequest, CoordinationState, CoordinationUav};
        // Three tracks of the circuit, shifted and cut, in a 12 m/s wind.
        let all = circuit();
        let tracks = [all.clone(), all[1..].to_vec(), all[2..].to_vec()];
        let legs: Vec<Legs> = tracks.iter().map(|p| Legs::of(p, &wind())).collect();
        let range = Interval { min: 25.0, max: 35.0 };
        let request = CoordinationRequest {
            uavs: (0..3)
                .map(|i| CoordinationUav { id: format!("u{i}"), track_length_m: 1000.0, speed_mps: range })
                .collect(),
            interval_s: Interval { min: 0.0, max: 600.0 },
        };
        let launches = [0.0, 60.0, 100.0];
        let cruises: Vec<&dyn Cruise> = legs.iter().map(|l| l as &dyn Cruise).collect();
        let c = crate::planning::coordination::coordinate_cruising(&request, &launches, &cruises).unwrap();
        assert_eq!(c.state, CoordinationState::Simultaneous, "{c:?}");
        let t_star = (0..3).map(|i| launches[i] + legs[i].flight_s(35.0)).fold(0.0, f64::max);
        for (i, a) in c.arrivals.iter().enumerate() {
            assert_eq!(a.arrival_time_s, Some(t_star));
            assert!((a.window_s.min - launches[i] - legs[i].flight_s(35.0)).abs() < 1e-9);
            assert!((a.window_s.max - launches[i] - legs[i].flight_s(25.0)).abs() < 1e-9);
            let v = a.speed_mps.unwrap();
            assert!((launches[i] + legs[i].flight_s(v) - t_star).abs() < 1e-9 * t_star, "{i}: {v}");
        }
    }

    /// The complete elliptic integral of the second kind `E(k)` by the
    /// arithmetic-geometric mean (Abramowitz and Stegun 17.6), the oracle of the
    /// lap in wind.
    fn elliptic_e(k: f64) -> f64 {
        let (mut a, mut b, mut c) = (1.0_f64, (1.0 - k * k).sqrt(), k);
        let (mut sum, mut pow) = (0.5 * c * c, 0.5);
        for _ in 0..30 {
            let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
            c = 0.5 * (a - b);
            pow *= 2.0;
            sum += pow * c * c;
            (a, b) = (an, bn);
        }
        std::f64::consts::FRAC_PI_2 / a * (1.0 - sum)
    }

    #[test]
    fn a_lap_in_wind_is_the_closed_form_and_longer_than_in_calm_air() {
        use crate::planning::fleet::holding::{lap_in_wind_s, lap_s};
        // The integral of r da / g(a) over the circle is 4 r v E(w / v) / (v^2 - w^2).
        for (r, v, w) in [(242.0, 25.0, 12.0), (110.0, 25.0, 1.0), (500.0, 40.0, 30.0), (80.0, 20.0, 18.0)] {
            let closed = 4.0 * r * v * elliptic_e(w / v) / (v * v - w * w);
            let lap = lap_in_wind_s(r, v, w);
            assert!((lap - closed).abs() < 1e-9 * closed, "{r} {v} {w}: {lap} against {closed}");
            assert!(lap > lap_s(r, v), "{r} {v} {w}");
        }
        assert_eq!(lap_in_wind_s(242.0, 25.0, 0.0), lap_s(242.0, 25.0), "calm: exactly the calm lap");
        assert_eq!(lap_in_wind_s(242.0, 25.0, 25.0), f64::INFINITY);
    }
}
