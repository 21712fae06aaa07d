//! Multi-UAV arrival-time coordination (docs/spec.md §7).
//!
//! Each UAV `i` flies a track of length `L_i` at a constant speed chosen from
//! `[vmin_i, vmax_i]`, so it can arrive at any time in its *arrival window*
//! `[E_i, T_i] = [L_i / vmax_i, L_i / vmin_i]`. [`coordinate`] picks the arrival
//! times:
//!
//! - **simultaneous** when all windows intersect: everyone arrives at the earliest
//!   common time `t* = max_i E_i`, flying at `L_i / t*`.
//! - **sequential** otherwise, when some interval `dt` in `interval_s` works: UAVs
//!   are ranked by earliest arrival (ties keep input order); an *anchor* at rank `j`
//!   arrives at its earliest time `E_j` and the UAV at rank `k` at
//!   `E_j + (k - j) dt`, which must lie in its window. Each such constraint is
//!   linear in `dt`, so every anchor gives an exact `dt` interval (intersected with
//!   `interval_s`); the result is the smallest lower end over all anchors (ties: the
//!   lowest anchor rank). `dt` is never stepped.
//! - **infeasible** when neither works; [`Coordination::conflicts`] then says why.
//!
//! # Documented choices
//! - [`Arrival::rank`] is **1-based** and is the position in the earliest-arrival
//!   order (ties: input order) in every state; for sequential arrival it is the
//!   order in which the UAVs arrive.
//! - [`Coordination::interval_s`] is `Some(dt)` only for
//!   [`CoordinationState::Sequential`]; it is `None` for simultaneous arrival (no
//!   interval applies, even if `interval_s.min > 0`) and when infeasible.
//! - Conflicts (only when infeasible) are [`Conflict`] `{uav_ids, kind,
//!   pair_count, detail}`, at most `2n` of them, each naming at most three UAVs, so
//!   the result is linear in the UAV count (n^2 pairs are counted, not listed):
//!   one [`ConflictKind::DisjointWindows`] entry per UAV whose window ends before
//!   another's begins (input order), naming it and the UAV whose window begins
//!   last (ties: input order), with `pair_count` the number of windows beginning
//!   after it ends; then one [`ConflictKind::SequentialAnchor`] entry per anchor, in
//!   rank order, naming the two bounds on `dt` that cannot both be met.
//! - Rounding: a comparison accepts a violation up to `1e-12` times the largest
//!   time it compares (for two windows, the later one's start; for an anchor, the
//!   anchor's arrival and the window ends that bound its `dt`), so
//!   windows that touch exactly are treated as touching, and a UAV with a huge
//!   window does not widen the allowance for the others. Sequential arrival times are clamped into
//!   their windows, the returned `dt` into `interval_s`, and speeds into
//!   `[vmin_i, vmax_i]`, so those bounds hold exactly in the output.
//!
//! In wind the flight time is not `L / v`: [`coordinate_cruising`] takes each
//! UAV's flight time as a function of its airspeed ([`Cruise`]); the states and
//! choices are the same over those windows.
//!
//! Pure and deterministic: no I/O, no randomness, no global state.

mod solve;
mod validate;

use serde::{Deserialize, Serialize};

pub use validate::CoordinationError;

pub use crate::planning::model::mission::{Interval, default_interval, default_speed_range};

/// What to coordinate: the UAVs and the allowed sequential interval.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CoordinationRequest {
    /// The UAVs, at least one, with unique non-empty ids.
    pub uavs: Vec<CoordinationUav>,
    /// Allowed interval `dt` between consecutive sequential arrivals, seconds
    /// (default [`default_interval`]: `[0, 600]`).
    #[serde(default = "default_interval")]
    pub interval_s: Interval,
}

/// One UAV: its planned track length and the speeds it can hold.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CoordinationUav {
    /// Caller's identifier, echoed in [`Arrival::uav_id`] and [`Conflict::uav_ids`].
    pub id: String,
    /// Length of the planned track, metres (finite, > 0).
    pub track_length_m: f64,
    /// Allowed constant speed, m/s (default [`default_speed_range`]: `[100, 150]`).
    #[serde(default = "default_speed_range")]
    pub speed_mps: Interval,
}

/// How the UAVs arrive.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum CoordinationState {
    /// All arrive together at the earliest common time.
    Simultaneous,
    /// They arrive one after another, `dt` apart, in rank order.
    Sequential,
    /// Neither is possible; see [`Coordination::conflicts`].
    Infeasible,
}

/// The planned arrival of one UAV.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Arrival {
    /// The UAV's id.
    pub uav_id: String,
    /// 1-based position in the earliest-arrival order (ties: input order).
    pub rank: usize,
    /// Planned arrival time, seconds after the common start; `None` when infeasible.
    pub arrival_time_s: Option<f64>,
    /// Speed to fly, `track_length_m / (arrival_time_s - launch - hold_s)` (within `speed_mps`);
    /// `None` when infeasible.
    pub speed_mps: Option<f64>,
    /// The arrival window `[L / vmax, L / vmin]`, seconds.
    pub window_s: Interval,
    /// Seconds spent holding before the target (0 without holding).
    #[serde(default)]
    pub hold_s: f64,
}

/// What kind of obstacle a [`Conflict`] describes.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum ConflictKind {
    /// Windows do not overlap, so there is no common arrival time. `uav_ids` is
    /// `[a, b]` where `a`'s window ends before `b`'s begins and `b` is the UAV whose
    /// window begins last; [`Conflict::pair_count`] counts every window that begins
    /// after `a`'s ends.
    DisjointWindows,
    /// With this anchor no `dt` works: the largest lower bound on `dt` exceeds
    /// the smallest upper bound. `uav_ids` starts with the anchor, followed by the
    /// UAVs whose window bounds set those two bounds (a bound may instead be
    /// `interval_s.min` / `interval_s.max`, named in `detail`).
    SequentialAnchor,
    /// Two UAVs come closer than the separation minimum and no resolution step
    /// separated them; `uav_ids` is the pair, `detail` says where and when.
    LossOfSeparation,
}

/// Why coordination failed, structured so the caller can re-plan the named UAVs.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Conflict {
    /// The UAVs involved (see [`ConflictKind`] for their order).
    pub uav_ids: Vec<String>,
    /// The kind of conflict.
    pub kind: ConflictKind,
    /// For [`ConflictKind::DisjointWindows`]: how many UAVs' windows begin after
    /// `uav_ids[0]`'s ends (the disjoint pairs this entry stands for, listed or
    /// not); 0 for [`ConflictKind::SequentialAnchor`].
    pub pair_count: usize,
    /// A human-readable explanation with the numbers involved.
    pub detail: String,
}

/// The result of [`coordinate`].
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Coordination {
    /// How the UAVs arrive.
    pub state: CoordinationState,
    /// The sequential interval `dt`, seconds: `Some` only when `state` is
    /// `sequential`, `None` for simultaneous and infeasible.
    pub interval_s: Option<f64>,
    /// One entry per UAV, in input order.
    pub arrivals: Vec<Arrival>,
    /// Why it is infeasible (or, from the fleet stage, why a holding pattern or a
    /// separation could not be made); empty otherwise.
    pub conflicts: Vec<Conflict>,
    /// The pair of UAVs that came closest along the timed tracks (`None` for one
    /// UAV, and from [`coordinate`], which has no tracks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closest_approach: Option<ClosestApproach>,
    /// What was done, in order, to keep the UAVs separated (empty when nothing was
    /// needed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resolution: Vec<ResolutionStep>,
}

/// The closest approach of two UAVs along their timed tracks: at the instant
/// where their separation is the least (the smallest `max(h / horizontal_m, v /
/// vertical_m)`), their horizontal and vertical distances.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ClosestApproach {
    /// Horizontal distance, metres.
    pub horizontal_m: f64,
    /// Vertical distance, metres.
    pub vertical_m: f64,
    /// The pair, in mission order.
    pub uav_ids: [String; 2],
    /// When, seconds from the mission's time zero.
    pub t_s: f64,
}

/// What a separation step did.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum ResolutionAction {
    /// Hold the UAV at the ground longer (its speed still in range, its arrival
    /// in its window).
    LaunchDelay,
    /// Fly the UAV at another altitude over the conflicting stretch.
    AltitudeLayer,
    /// Plan the UAV again around the other's track.
    Replan,
    /// Add a holding pattern so the arrivals meet.
    Holding,
}

/// One step taken to keep the fleet separated or its arrivals coordinated.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ResolutionStep {
    /// What was done.
    pub action: ResolutionAction,
    /// To which UAV.
    pub uav_id: String,
    /// The UAV it was kept apart from (none for holding, and for a launch delay that
    /// takes up a wait for the common arrival too short for a whole holding lap).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_uav_id: Option<String>,
    /// The amount: seconds of delay or holding, metres of altitude offset.
    pub amount: f64,
    /// A human-readable account.
    pub detail: String,
}

/// Coordinates the arrival times of the UAVs in `request` (docs/spec.md §7).
///
/// # Arguments
/// - `request`: the UAVs (track length and speed range) and the allowed
///   sequential interval range.
///
/// # Returns
/// The state (simultaneous, else sequential with the smallest feasible `dt`, else
/// infeasible with conflicts) and every UAV's rank, arrival time, speed and window,
/// in input order. See the module doc for the documented choices.
///
/// # Errors
/// [`CoordinationError`] naming the field path when the input is invalid: no UAVs;
/// an empty or duplicate id; a track length that is not finite and > 0; a speed
/// range with `min` not in `(0, max]` or a non-finite bound; an interval range
/// with `min` not in `[0, max]` or a non-finite bound; a window that overflows
/// or underflows to a subnormal time.
///
/// # Complexity
/// O(n^2) time for n UAVs (n anchors, O(n) constraints each), O(n) memory and
/// output (at most `2n` conflicts of bounded size; window pairs are counted).
pub fn coordinate(request: &CoordinationRequest) -> Result<Coordination, CoordinationError> {
    validate::validate(request)?;
    Ok(solve::solve(request, &[]))
}

/// How long a UAV takes over its track at a constant airspeed, and the airspeed
/// for a given flight time: `L / v` in still air ([`StillAir`]); in wind, the sum
/// of the legs' lengths over their ground speeds (the fleet stage's). The flight
/// time must be strictly decreasing in the airspeed.
pub trait Cruise {
    /// Seconds from the start to the target at `airspeed_mps`; infinite when some
    /// leg cannot be flown at it.
    fn flight_s(&self, airspeed_mps: f64) -> f64;
    /// The airspeed in `[min, max]` whose flight time is `flight_s` (the nearest
    /// end of the range when none is).
    fn airspeed_for(&self, flight_s: f64, range: Interval) -> f64;
}

/// A track of `length_m` in still air: the flight time is `length_m / v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StillAir {
    /// The track's length, metres.
    pub length_m: f64,
}

impl Cruise for StillAir {
    fn flight_s(&self, airspeed_mps: f64) -> f64 {
        self.length_m / airspeed_mps
    }

    fn airspeed_for(&self, flight_s: f64, range: Interval) -> f64 {
        (self.length_m / flight_s).clamp(range.min, range.max)
    }
}

/// [`coordinate_launched`] with each UAV's flight times given by `cruises[i]`,
/// one per UAV of `request` (in wind, the fleet stage's): the windows are `launch_i + [T_i(vmax),
/// T_i(vmin)]` and each speed the airspeed whose flight time meets the arrival.
/// With [`StillAir`] of the track lengths it is [`coordinate_launched`], bit for
/// bit.
///
/// # Errors
/// As [`coordinate`].
pub fn coordinate_cruising(
    request: &CoordinationRequest,
    launch_s: &[f64],
    cruises: &[&dyn Cruise],
) -> Result<Coordination, CoordinationError> {
    validate::validate(request)?;
    Ok(solve::solve_cruising(request, launch_s, cruises))
}

/// [`coordinate`] with launch times: UAV `i` takes off at `launch_s[i]` seconds
/// (missing entries are 0), so its arrival window is
/// `launch_i + [L_i / vmax_i, L_i / vmin_i]` and its speed `L_i / (arrival_i -
/// launch_i)`; the states are the same as without launch times.
///
/// # Errors
/// As [`coordinate`].
pub fn coordinate_launched(request: &CoordinationRequest, launch_s: &[f64]) -> Result<Coordination, CoordinationError> {
    validate::validate(request)?;
    Ok(solve::solve(request, launch_s))
}

#[cfg(test)]
mod tests;
