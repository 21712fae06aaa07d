//! The mission: what the caller asks for, as JSON (the service uses the same schema,
//! inside its request envelope).
//!
//! Everything but `target` and `uavs` has a default, documented on its field and in
//! docs/model.md. Unknown fields are rejected by name (`deny_unknown_fields`).
//!
//! The mission's points have a type parameter: the planner works on [`Mission`]
//! (`Mission<Xy>`, planar metres); a caller's input may give points in other forms
//! ([`super::position::MissionInput`]), turned into planar ones by
//! [`Mission::try_map_points`] before anything plans.

use serde::{Deserialize, Serialize};

use super::wind::Wind;
pub use super::zone::NoFlyZone;

pub use crate::terrain::grid::Xy;

/// One UAV of the team.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavSpec<P = Xy> {
    /// Unique, non-empty name.
    pub id: String,
    /// Where it takes off (on the surface above this point).
    pub start: P,
    /// Airspeed range, m/s; default `[100, 150]`.
    #[serde(default = "default_speed_range")]
    pub speed_mps: Interval,
    /// When it takes off, seconds after the mission's time zero; default 0.
    #[serde(default)]
    pub launch_time_s: f64,
    /// What it does at the target: `rtl` (default), `land` or `loiter`.
    #[serde(default)]
    pub end: EndAction,
    /// Heading it leaves the start on (a launcher or runway), degrees clockwise from
    /// the terrain's grid north, `[0, 360]`; free when omitted (docs/model.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_heading_deg: Option<f64>,
}

/// What a UAV does once it reaches the target (the last item of its QGC plan).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndAction {
    /// Return to launch (`MAV_CMD_NAV_RETURN_TO_LAUNCH`).
    #[default]
    Rtl,
    /// Land at the target (`MAV_CMD_NAV_LAND`).
    Land,
    /// Loiter over the target until told otherwise (`MAV_CMD_NAV_LOITER_UNLIM`).
    Loiter,
}

/// A threat mountain: a Gaussian peak fused into the terrain (docs/spec.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeakSpec {
    /// Peak height, metres, on the DEM's own datum (the fused terrain is the larger of the two).
    pub height_m: f64,
    /// Spreads `sx`, `sy`, metres.
    pub spread_m: Xy,
}

/// A threat: a circular range with an inverse-fourth-power cost, optionally a peak.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThreatSpec<P = Xy> {
    /// Name; default `T1`, `T2`, ... by position.
    #[serde(default)]
    pub id: Option<String>,
    /// Centre of the threat.
    pub center: P,
    /// Range radius `R`, metres; default `max(sx, sy)` for a threat mountain, required otherwise.
    #[serde(default)]
    pub radius_m: Option<f64>,
    /// Weight `w`; default 1.
    #[serde(default = "one")]
    pub weight: f64,
    /// Makes the threat a threat mountain.
    #[serde(default)]
    pub peak: Option<PeakSpec>,
}

/// Which planner to run (docs/spec.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// Grid A* on fuel + height only (the method's baseline; ignores threats).
    Astar,
    /// ABC waypoints + A* refinement on the full cost (the method).
    Hybrid,
    /// Grid A* on the full cost: the exact grid optimum of `J`.
    Optimal,
}

impl Algorithm {
    /// The snake_case name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Astar => "astar",
            Algorithm::Hybrid => "hybrid",
            Algorithm::Optimal => "optimal",
        }
    }
}

/// Planner settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// Default `hybrid`.
    pub algorithm: Algorithm,
    /// ABC colony size (employed + onlookers); food sources = population / 2. Default 50.
    pub population: usize,
    /// ABC iterations per run. Default 60.
    pub iterations: usize,
    /// Waypoints ABC places between start and target. Default 5.
    pub waypoints: usize,
    /// Independent ABC runs; the lowest-cost run is kept. Default 10.
    pub runs: usize,
    /// Seed of every stochastic step. Default 1.
    pub seed: u64,
    /// Failed trials before a scout replaces a food source; default
    /// `food sources * waypoints` (Karaboga's rule `SN * D`).
    pub abc_limit: Option<usize>,
    /// Coarse-to-fine factor of `hybrid` ([`crate::planning::planners::coarse`]): 1 plans at full
    /// resolution (the method exactly), `k` in [2, 32] plans on `k` x `k`-cell
    /// blocks first; unset, 1 on grids up to 8 M cells and the smallest `k` that
    /// brings the grid to 2 M cells or fewer above that.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coarsening: Option<usize>,
    /// Plan on the window of the terrain the mission can use ([`crate::planning::plan::crop`]):
    /// `true` always, `false` never; unset, on terrains above 8 M cells (never
    /// when the objective puts no weight on length: [`crate::planning::plan::crop::crops`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crop_to_mission: Option<bool>,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            algorithm: Algorithm::Hybrid,
            population: 50,
            iterations: 60,
            waypoints: 5,
            runs: 10,
            seed: 1,
            abc_limit: None,
            coarsening: None,
            crop_to_mission: None,
        }
    }
}

/// Cost weights (docs/spec.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostParams {
    /// `beta` in `J = (1 - beta)(J_fuel + J_height / 2) + beta J_threat`, in [0, 1]. Default 0.5.
    pub threat_weight: f64,
}

impl Default for CostParams {
    fn default() -> Self {
        CostParams { threat_weight: 0.5 }
    }
}

/// Flight constraints and the surface they shape (docs/spec.md §3 and 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstraintParams {
    /// Height of the minimum threat surface above the (smoothed) terrain, metres. Default 50.
    pub clearance_m: f64,
    /// Climb and dive limit, degrees in (0, 90). Default 60 (the method's).
    pub max_climb_deg: f64,
    /// Largest heading change at a track point, degrees. Default 60.
    pub max_turn_deg: f64,
    /// Cells whose surface lies above this altitude are impassable. Default none.
    pub max_altitude_m: Option<f64>,
    /// Smallest turn radius the airframe flies, metres: a floor on top of the radius
    /// from `max_bank_deg`. Default none.
    pub min_turn_radius_m: Option<f64>,
    /// Largest bank angle in a turn, degrees in [1, 89]. Default 30. A UAV's minimum
    /// turn radius at speed `v` is `R = v^2 / (g tan(bank))` ([`turn_radius_m`]).
    pub max_bank_deg: f64,
    /// Half-width in cells of the box filter that smooths the terrain under the
    /// surface (0 = none). Default 1 (a 3 x 3 mean).
    pub smoothing_cells: usize,
}

impl Default for ConstraintParams {
    fn default() -> Self {
        ConstraintParams {
            clearance_m: 50.0,
            max_climb_deg: 60.0,
            max_turn_deg: 60.0,
            max_altitude_m: None,
            min_turn_radius_m: None,
            max_bank_deg: 30.0,
            smoothing_cells: 1,
        }
    }
}

/// The turn radius limit of a UAV flying at `airspeed_mps` in the mission's wind:
/// [`turn_radius_m`] at its largest ground speed, the airspeed plus the strongest
/// wind at any altitude (docs/model.md, "Wind"); in calm air, at the airspeed.
pub fn turn_radius_in_wind_m(airspeed_mps: f64, constraints: &ConstraintParams, wind: &Wind) -> f64 {
    let ground_mps = airspeed_mps + wind.max_speed_mps();
    turn_radius_m(ground_mps, constraints.max_bank_deg, constraints.min_turn_radius_m)
}

/// Standard gravity, m/s^2 (the turn radius formula).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The minimum turn radius of a coordinated turn at `speed_mps` and bank
/// `max_bank_deg`: `v^2 / (g tan(bank))`, raised to `floor_m` when given.
pub fn turn_radius_m(speed_mps: f64, max_bank_deg: f64, floor_m: Option<f64>) -> f64 {
    let r = speed_mps * speed_mps / (STANDARD_GRAVITY * max_bank_deg.to_radians().tan());
    floor_m.map_or(r, |f| r.max(f))
}

/// The minimum separation of two UAVs: they are in conflict at an instant when
/// closer than `horizontal_m` horizontally *and* closer than `vertical_m`
/// vertically.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Separation {
    /// Metres; default 300.
    pub horizontal_m: f64,
    /// Metres; default 100.
    pub vertical_m: f64,
}

impl Default for Separation {
    fn default() -> Self {
        Separation { horizontal_m: 300.0, vertical_m: 100.0 }
    }
}

/// Whether a UAV may hold (orbit) before the target so the fleet's arrivals meet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Holding {
    /// Add a holding pattern when the arrival windows do not meet (default).
    #[default]
    Allow,
    /// Never hold: the paper's three states, unchanged.
    None,
}

/// Arrival coordination settings (docs/spec.md §7), separation and holding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CoordinationParams {
    /// Range of the interval between sequential arrivals, seconds. Default
    /// `[horizontal_m / slowest minimum speed, max(600, that)]`
    /// ([`CoordinationParams::interval_for`]).
    pub interval_s: Option<Interval>,
    /// Minimum separation between UAVs.
    pub separation: Separation,
    /// Holding before the target; default `allow`.
    pub holding: Holding,
}

impl CoordinationParams {
    /// The interval range used for `uavs` (docs/spec.md §9): a UAV arriving `dt` after
    /// another is `v dt` along its track from the target when the other arrives, so
    /// `dt >= horizontal_m / v` for the slowest minimum speed `v` of the team. By
    /// default `[that, max(600, that)]`; a given range keeps its ends, with its
    /// minimum raised to that bound (but not above the given maximum: the
    /// separation check then finds what the interval cannot keep apart).
    pub fn interval_for<P>(&self, uavs: &[UavSpec<P>]) -> Interval {
        let slowest = uavs.iter().map(|u| u.speed_mps.min).fold(f64::INFINITY, f64::min);
        let bound = if slowest.is_finite() && slowest > 0.0 { self.separation.horizontal_m / slowest } else { 0.0 };
        match self.interval_s {
            Some(i) => Interval { min: i.min.max(bound.min(i.max)), max: i.max },
            None => Interval { min: bound, max: default_interval().max.max(bound) },
        }
    }
}

/// A whole mission (see the module doc); its points are `P`, planar [`Xy`] for the
/// planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission<P = Xy> {
    /// The common target.
    pub target: P,
    /// Heading every UAV arrives on at the target, degrees clockwise from the
    /// terrain's grid north, `[0, 360]`; free when omitted (docs/model.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach_heading_deg: Option<f64>,
    /// The team, at least one.
    pub uavs: Vec<UavSpec<P>>,
    /// Threats and threat mountains.
    #[serde(default = "Vec::new")]
    pub threats: Vec<ThreatSpec<P>>,
    /// No-fly zones: circles and polygons, each optionally within an altitude band.
    #[serde(default = "Vec::new")]
    pub no_fly_zones: Vec<NoFlyZone<P>>,
    /// Planner settings.
    #[serde(default)]
    pub planner: PlannerParams,
    /// Cost weights.
    #[serde(default)]
    pub cost: CostParams,
    /// Flight constraints.
    #[serde(default)]
    pub constraints: ConstraintParams,
    /// Arrival coordination.
    #[serde(default)]
    pub coordination: CoordinationParams,
    /// The wind (docs/model.md, "Wind"); default calm. The caller's directions are
    /// from true north; the planner's (after [`Wind::turned_by`] in the request
    /// layer) from the terrain's grid north. Not written when calm, so a calm
    /// mission reads and writes as one without the field.
    #[serde(default, skip_serializing_if = "Wind::is_calm")]
    pub wind: Wind,
}

impl<P> Mission<P> {
    /// The same mission with every point mapped by `f`, which is given the point's
    /// JSON path (`target`, `uavs[i].start`, `threats[i].center`,
    /// `no_fly_zones[i].center`, `no_fly_zones[i].polygon[k]`,
    /// `no_fly_zones[i].holes[h][k]`), in document order.
    ///
    /// # Errors
    /// The first error of `f`.
    pub fn try_map_points<Q, E>(self, mut f: impl FnMut(&str, P) -> Result<Q, E>) -> Result<Mission<Q>, E> {
        let target = f("target", self.target)?;
        let uavs = (self.uavs.into_iter().enumerate())
            .map(|(i, u)| {
                let start = f(&format!("uavs[{i}].start"), u.start)?;
                Ok(UavSpec {
                    id: u.id,
                    start,
                    speed_mps: u.speed_mps,
                    launch_time_s: u.launch_time_s,
                    end: u.end,
                    start_heading_deg: u.start_heading_deg,
                })
            })
            .collect::<Result<_, E>>()?;
        let threats = (self.threats.into_iter().enumerate())
            .map(|(i, t)| {
                let center = f(&format!("threats[{i}].center"), t.center)?;
                Ok(ThreatSpec { id: t.id, center, radius_m: t.radius_m, weight: t.weight, peak: t.peak })
            })
            .collect::<Result<_, E>>()?;
        let no_fly_zones = (self.no_fly_zones.into_iter().enumerate())
            .map(|(i, z)| z.try_map_points(&format!("no_fly_zones[{i}]"), &mut f))
            .collect::<Result<_, E>>()?;
        Ok(Mission {
            target,
            approach_heading_deg: self.approach_heading_deg,
            uavs,
            threats,
            no_fly_zones,
            planner: self.planner,
            cost: self.cost,
            constraints: self.constraints,
            coordination: self.coordination,
            wind: self.wind,
        })
    }
}

fn one() -> f64 {
    1.0
}

/// A closed range `[min, max]` (seconds or m/s, depending on the field).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Interval {
    /// Lower end (inclusive).
    pub min: f64,
    /// Upper end (inclusive).
    pub max: f64,
}

/// The default speed range of a UAV: `[100, 150]` m/s.
///
/// Returns the range used when [`crate::planning::coordination::CoordinationUav::speed_mps`] is omitted.
pub fn default_speed_range() -> Interval {
    Interval { min: 100.0, max: 150.0 }
}

/// The default range of the sequential arrival interval: `[0, 600]` s.
///
/// Returns the range used when [`crate::planning::coordination::CoordinationRequest::interval_s`] is omitted.
pub fn default_interval() -> Interval {
    Interval { min: 0.0, max: 600.0 }
}
