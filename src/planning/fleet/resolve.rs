//! The resolution steps for a loss of separation, tried in order on the
//! later-ranked UAV of the pair: (a) a launch delay within its window (arrival time
//! unchanged, flown faster or held less), (b) an altitude layer over the
//! conflicting stretch with ramps at the climb limit (one layer per pair, over the
//! union of its conflicting stretches, however often the pair is layered). Step
//! (c), re-planning, is in [`super::replan`].

use super::airspeed::TrackCruise;
use super::holding::{lap_s, split_cruise};
use super::separation::{Flights, check_flights, encounter, sample_times};
use super::timing::{arrival_time, time_track_in};
use crate::planning::coordination::Cruise;
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::{Mission, UavSpec};
use crate::planning::model::track::{Track, TrackPoint};
use crate::planning::model::wind::Wind;

/// Launch delays tried, as fractions of the largest one the window allows.
const DELAY_STEPS: usize = 8;
/// Extra metres on top of the vertical separation when layering (rounding margin).
const LAYER_MARGIN_M: f64 = 1.0;
/// Share of the climb limit the layer ramps use (rounding margin).
const RAMP_SHARE: f64 = 0.999;

/// Re-times `track` to take off at `launch` (or later) and still reach the target
/// at `arrival`, splitting the time as the holding does
/// ([`split_budget`]): the cruise speed alone, else whole laps of its holding
/// orbit (when it has one; none left drops it) with a cruise speed in range, else
/// a later launch for a rest too short for a lap that the speed range cannot take.
/// `None` when even the top speed arrives too late. In `wind`, the flight times
/// and the laps are the wind's (the orbit's `lap_s`).
pub fn retime(track: &mut Track, uav: &UavSpec, wind: &Wind, arrival: f64, launch: f64) -> Option<()> {
    let v = uav.speed_mps;
    let lap_of = |h: &crate::planning::model::track::HoldingPattern| {
        h.lap_s.unwrap_or_else(|| lap_s(h.radius_m, h.lap_speed(v.min)))
    };
    let lap = track.holding.as_ref().map(lap_of);
    let split = split_cruise(arrival - launch, &TrackCruise::of(track, wind), (v.min, v.max), lap)?;
    track.launch_time_s = launch + split.delay_s;
    track.speed_mps = split.speed_mps;
    if split.laps == 0 {
        track.holding = None;
    }
    if let Some(h) = track.holding.as_mut() {
        h.laps = split.laps;
        h.hold_s = f64::from(split.laps) * lap_of(h);
    }
    time_track_in(track, wind);
    Some(())
}

/// Another UAV, by its index, and the first and last instants of conflict with it.
pub type ConflictWith = (usize, (f64, f64));

/// The first other UAV `candidate` (as UAV `k`) is in conflict with, and when:
/// the first and last instants of conflict (track points and route chords).
///
/// # Errors
/// [`Canceled`].
pub fn first_conflict(
    tracks: &[Track],
    k: usize,
    candidate: &Track,
    mission: &Mission,
    ctl: &RunControl,
) -> Result<Option<ConflictWith>, Canceled> {
    let f = Flights::of(candidate);
    for (j, other) in tracks.iter().enumerate() {
        if j == k {
            continue;
        }
        let check = check_flights(&f, &Flights::of(other), &mission.coordination.separation, ctl)?;
        if let Some((first, last)) = check.conflict {
            return Ok(Some((j, (first.t_s, last.t_s))));
        }
    }
    Ok(None)
}

/// Whether `track` (as UAV `k`) is separated from every other track.
fn separated_from_all(
    tracks: &[Track],
    k: usize,
    candidate: &Track,
    mission: &Mission,
    ctl: &RunControl,
) -> Result<bool, Canceled> {
    Ok(first_conflict(tracks, k, candidate, mission, ctl)?.is_none())
}

/// (a) The smallest of [`DELAY_STEPS`] launch delays of UAV `k` (up to the
/// largest its speed range allows with its arrival time kept) after which it is
/// separated from every other UAV: the re-timed track and the delay.
///
/// # Errors
/// [`Canceled`].
pub fn launch_delay(
    tracks: &[Track],
    k: usize,
    mission: &Mission,
    ctl: &RunControl,
) -> Result<Option<(Track, f64)>, Canceled> {
    let (t, uav) = (&tracks[k], &mission.uavs[k]);
    let arrival = arrival_time(t);
    let largest = arrival - t.launch_time_s - TrackCruise::of(t, &mission.wind).flight_s(uav.speed_mps.max);
    if largest <= 1e-9 * arrival.abs().max(1.0) {
        return Ok(None);
    }
    for step in 1..=DELAY_STEPS {
        let delay = largest * step as f64 / DELAY_STEPS as f64;
        let mut c = t.clone();
        if retime(&mut c, uav, &mission.wind, arrival, t.launch_time_s + delay).is_some()
            && separated_from_all(tracks, k, &c, mission, ctl)?
        {
            return Ok(Some((c, delay)));
        }
    }
    Ok(None)
}

/// The points of UAV `k`'s track that are within the horizontal separation of
/// UAV `o` at some instant the separation check tests ([`sample_times`] of either
/// pair of flights: every point time of either UAV and every second), along the
/// track points or along the route chords (then the points flown at that
/// instant), and the largest height of `o` above `k` there. Every such instant
/// marks both ends of the segment of `k` it falls in, so a raise of the marked
/// points raises `k` at every instant of the stretch.
fn conflicting_stretch(
    k: &Flights,
    track: &Track,
    o: &Flights,
    horizontal_m: f64,
    ctl: &RunControl,
) -> Result<(Vec<bool>, f64), Canceled> {
    let n = track.points.len();
    let mut marked = vec![false; n];
    let mut above = f64::NEG_INFINITY;
    if n < 2 {
        return Ok((marked, above));
    }
    let times = k.points.times();
    let mut instants = sample_times(&k.points, &o.points);
    instants.extend(sample_times(&k.route, &o.route));
    for (j, t) in instants.into_iter().enumerate() {
        if j % 4096 == 0 {
            ctl.checkpoint()?;
        }
        // The segment of k's points flown at t (the last one at its end).
        let i = times.partition_point(|s| *s <= t).clamp(1, n - 1) - 1;
        for (kf, of) in [(&k.points, &o.points), (&k.route, &o.route)] {
            let (Some(e), Some(q)) = (encounter(kf, of, t), of.position(t)) else { continue };
            if e.horizontal_m < horizontal_m {
                marked[i] = true;
                marked[i + 1] = true;
                above = above.max(q[2] - e.at[2]);
            }
        }
    }
    Ok((marked, above))
}

/// The lowest altitudes at or above `raised` whose slope between consecutive
/// points stays within `tan_limit` (horizontal), keeping the original `z` where it
/// is higher: two passes of a slope-limited upper envelope.
fn ramped(p: &[TrackPoint], raised: &[f64], tan_limit: f64) -> Vec<f64> {
    let mut z = raised.to_vec();
    let run = |i: usize| ((p[i].x - p[i - 1].x).powi(2) + (p[i].y - p[i - 1].y).powi(2)).sqrt();
    for i in 1..z.len() {
        z[i] = z[i].max(z[i - 1] - tan_limit * run(i));
    }
    for i in (1..z.len()).rev() {
        z[i - 1] = z[i - 1].max(z[i] - tan_limit * run(i));
    }
    z
}

/// Moves the route points up with the track: each by the largest raise of the
/// track points between its neighbours, so the chords stay above the track.
fn raise_route(track: &mut Track, old_z: &[f64]) {
    let ats: Vec<usize> = track.route.iter().map(|r| r.at_point).collect();
    let last = track.points.len().saturating_sub(1);
    for (j, r) in track.route.iter_mut().enumerate() {
        let lo = if j == 0 { 0 } else { ats[j - 1].min(last) };
        let hi = ats.get(j + 1).copied().unwrap_or(last).min(last);
        let (lo, hi) = (lo.min(hi), lo.max(hi));
        let delta = (lo..=hi).map(|i| track.points[i].z - old_z[i]).fold(0.0, f64::max);
        r.z += delta;
    }
}

/// The layers of one UAV: its track before any layer, and per other UAV the union
/// of the stretches layered against it (per track point) and the raise there, so
/// that a pair layered again gets one layer over the union of its stretches (the
/// largest raise needed), not a layer stacked on a layer.
#[derive(Debug, Clone)]
pub struct LayerMemory {
    base: Track,
    pairs: Vec<(usize, Vec<bool>, f64)>,
}

impl LayerMemory {
    /// The memory of a track not layered yet.
    pub fn new(base: &Track) -> LayerMemory {
        LayerMemory { base: base.clone(), pairs: Vec::new() }
    }

    /// Whether it describes `current` (the same points, only higher): not after a
    /// re-planning.
    pub fn fits(&self, current: &Track) -> bool {
        self.base.points.len() == current.points.len() && self.base.route.len() == current.route.len()
    }

    /// `current` with the altitudes of the base track (its timing kept).
    fn unlayered(&self, current: &Track) -> Track {
        let mut b = current.clone();
        for (p, q) in b.points.iter_mut().zip(&self.base.points) {
            p.z = q.z;
            p.agl_m = q.agl_m;
        }
        for (r, q) in b.route.iter_mut().zip(&self.base.route) {
            r.z = q.z;
        }
        if let (Some(h), Some(q)) = (b.holding.as_mut(), self.base.holding) {
            h.z = q.z;
        }
        b
    }

    /// The raise of every point: the largest of the pairs' raises over their stretches.
    fn raises(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.base.points.len()];
        for (_, marked, amount) in &self.pairs {
            for (r, m) in out.iter_mut().zip(marked) {
                if *m {
                    *r = f64::max(*r, *amount);
                }
            }
        }
        out
    }
}

/// (b) UAV `k` raised over the stretch where it comes within the horizontal
/// separation of UAV `o`, by the vertical separation (plus [`LAYER_MARGIN_M`])
/// above `o` there and at least the vertical separation, with ramps at the climb
/// limit; a pair layered before (in `memory`) is raised over the union of its
/// stretches by the larger raise, from the track before any layer. The layered
/// track (not re-timed: [`retime_layered`]), the pair's raise and the memory.
/// `None` when nothing conflicts horizontally or the raise breaks `max_altitude_m`.
///
/// # Errors
/// [`Canceled`].
pub fn altitude_layer(
    tracks: &[Track],
    (k, o): (usize, usize),
    mission: &Mission,
    memory: &LayerMemory,
    ctl: &RunControl,
) -> Result<Option<(Track, f64, LayerMemory)>, Canceled> {
    let sep = &mission.coordination.separation;
    let base = memory.unlayered(&tracks[k]);
    let (fk, fo) = (Flights::of(&base), Flights::of(&tracks[o]));
    let (marked, above) = conflicting_stretch(&fk, &base, &fo, sep.horizontal_m, ctl)?;
    if !marked.iter().any(|m| *m) {
        return Ok(None);
    }
    let mut memory = memory.clone();
    let amount = above.max(0.0) + sep.vertical_m + LAYER_MARGIN_M;
    let amount = match memory.pairs.iter_mut().find(|p| p.0 == o) {
        Some((_, union, raise)) => {
            union.iter_mut().zip(&marked).for_each(|(u, m)| *u |= *m);
            *raise = raise.max(amount);
            *raise
        }
        None => {
            memory.pairs.push((o, marked, amount));
            amount
        }
    };
    let old_z: Vec<f64> = base.points.iter().map(|p| p.z).collect();
    let raised: Vec<f64> = old_z.iter().zip(memory.raises()).map(|(z, r)| z + r).collect();
    let tan_limit = (mission.constraints.max_climb_deg * RAMP_SHARE).to_radians().tan();
    let z = ramped(&base.points, &raised, tan_limit);
    if let Some(top) = mission.constraints.max_altitude_m
        && z.iter().any(|z| *z > top)
    {
        return Ok(None);
    }
    let mut c = base;
    for (p, z) in c.points.iter_mut().zip(&z) {
        p.agl_m += z - p.z;
        p.z = *z;
    }
    raise_route(&mut c, &old_z);
    if let Some(h) = c.holding.as_mut() {
        h.z += z[h.at_point] - old_z[h.at_point];
    }
    c.length_m = super::timing::arc_lengths(&c).last().copied().unwrap_or(0.0);
    Ok(Some((c, amount, memory)))
}

/// Puts the layered track `layered` of UAV `k` into `tracks`, re-timed to keep its
/// arrival; when the longer track cannot be flown in time even at its top speed,
/// every arrival moves later by the same amount (so simultaneous arrivals stay
/// together and sequential ones keep their interval) and every track is re-timed.
/// The shift in seconds (0 when none was needed), or `None` (nothing changed)
/// when some UAV cannot fly its new time within its speed range.
pub fn retime_layered(tracks: &mut [Track], k: usize, layered: Track, mission: &Mission) -> Option<f64> {
    let arrival = arrival_time(&tracks[k]);
    let mut c = layered;
    let launch = c.launch_time_s;
    if retime(&mut c, &mission.uavs[k], &mission.wind, arrival, launch).is_some() {
        tracks[k] = c;
        return Some(0.0);
    }
    let hold = c.holding.map_or(0.0, |h| h.hold_s);
    let shift = launch + hold + TrackCruise::of(&c, &mission.wind).flight_s(mission.uavs[k].speed_mps.max) - arrival;
    if !(shift > 0.0 && shift.is_finite()) {
        return None;
    }
    let mut all: Vec<Track> = tracks.to_vec();
    all[k] = c;
    // `all[k]` still carries its old times (a failed re-timing leaves it as it was).
    for (t, u) in all.iter_mut().zip(&mission.uavs) {
        let (arrival, launch) = (arrival_time(t), t.launch_time_s);
        retime(t, u, &mission.wind, arrival + shift, launch)?;
    }
    tracks.clone_from_slice(&all);
    Some(shift)
}

#[cfg(test)]
#[path = "resolve_tests.rs"]
mod tests;
