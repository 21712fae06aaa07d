//! Separation after coordination and holding: check every pair (track points and
//! route chords), resolve each conflict in order (launch delay, altitude layer,
//! re-planning), report the closest approach and name what could not be resolved.

use super::replan::replan_around;
use super::resolve::{LayerMemory, altitude_layer, launch_delay, retime_layered};
use super::separation::{Encounter, Flights, PairCheck, PairResult, check_all};
use super::timing::arrival_time;
use crate::planning::coordination::{
    ClosestApproach, Conflict, ConflictKind, Coordination, CoordinationState, ResolutionAction, ResolutionStep,
};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::Mission;
use crate::planning::model::track::Track;
use crate::planning::space::PlanningSpace;
use crate::terrain::grid::Grid;

/// What resolving one pair gave: the step taken, or why re-planning could not.
type Resolved = Result<ResolutionStep, String>;

/// Checks the separation of every pair of timed `tracks` and resolves conflicts
/// (not when the coordination is already infeasible: there are no arrival times
/// to keep); sets `closest_approach`, appends the steps to `resolution`, and makes
/// the state infeasible with a [`ConflictKind::LossOfSeparation`] conflict per
/// pair left in conflict. `terrain` is the raw DEM (for a re-planned track).
///
/// # Errors
/// [`Canceled`].
pub fn deconflict(
    terrain: &Grid,
    space: &mut PlanningSpace,
    mission: &Mission,
    tracks: &mut [Track],
    coordination: &mut Coordination,
    ctl: &RunControl,
) -> Result<(), Canceled> {
    let n = tracks.len();
    let sep = mission.coordination.separation;
    let mut given_up: Vec<((usize, usize), String)> = Vec::new();
    let mut layers: Vec<Option<LayerMemory>> = vec![None; n];
    let resolvable = coordination.state != CoordinationState::Infeasible;
    let mut scene = Scene { terrain, space, mission, ctl };
    for _round in 0..(4 * n * n + 4) {
        let flights: Vec<Flights> = tracks.iter().map(Flights::of).collect();
        let checks = check_all(&flights, &sep, ctl)?;
        let Some(&((a, b), check)) =
            checks.iter().find(|(p, c)| c.conflict.is_some() && !given_up.iter().any(|g| g.0 == *p))
        else {
            break;
        };
        if !resolvable {
            given_up.push(((a, b), "not resolved: the coordination is infeasible already".to_string()));
            continue;
        }
        let rank = |i: usize| coordination.arrivals[i].rank;
        let (k, o) = if rank(b) >= rank(a) { (b, a) } else { (a, b) };
        let when = check.conflict.map(|(f, l)| (f.t_s, l.t_s)).unwrap_or_default();
        match resolve_pair(&mut scene, tracks, &mut layers, (k, o), when)? {
            Ok(step) => coordination.resolution.push(step),
            Err(why) => given_up.push((
                (a, b),
                format!("neither a launch delay nor an altitude layer separated them, nor re-planning: {why}"),
            )),
        }
    }
    if resolvable {
        sync_arrivals(tracks, coordination);
    }
    let flights: Vec<Flights> = tracks.iter().map(Flights::of).collect();
    let checks = check_all(&flights, &sep, ctl)?;
    coordination.closest_approach = closest(mission, &checks, &sep);
    let why = |p: (usize, usize)| given_up.iter().find(|g| g.0 == p).map_or("not resolved", |g| g.1.as_str());
    let lost: Vec<Conflict> = checks.iter().filter_map(|(p, c)| loss_of_separation(mission, *p, c, why(*p))).collect();
    if !lost.is_empty() {
        coordination.state = CoordinationState::Infeasible;
        coordination.interval_s = None;
        for a in coordination.arrivals.iter_mut() {
            a.arrival_time_s = None;
            a.speed_mps = None;
        }
        coordination.conflicts.extend(lost);
    }
    Ok(())
}

/// What every resolution step reads (and a re-plan blocks cells of for its time).
struct Scene<'a> {
    terrain: &'a Grid,
    space: &'a mut PlanningSpace,
    mission: &'a Mission,
    ctl: &'a RunControl<'a>,
}

/// The arrivals as flown: time at the target, speed and hold of every track.
fn sync_arrivals(tracks: &[Track], coordination: &mut Coordination) {
    for (t, a) in tracks.iter().zip(coordination.arrivals.iter_mut()) {
        a.arrival_time_s = Some(arrival_time(t));
        a.speed_mps = Some(t.speed_mps);
        a.hold_s = t.holding.map_or(0.0, |h| h.hold_s);
    }
}

/// Tries the steps on UAV `k` against UAV `o` (in conflict from `when.0` to
/// `when.1`); applies the first that works, or says why re-planning did not.
fn resolve_pair(
    scene: &mut Scene,
    tracks: &mut [Track],
    layers: &mut [Option<LayerMemory>],
    (k, o): (usize, usize),
    when: (f64, f64),
) -> Result<Resolved, Canceled> {
    let (mission, ctl) = (scene.mission, scene.ctl);
    let (id, from) = (mission.uavs[k].id.clone(), Some(mission.uavs[o].id.clone()));
    if let Some((t, delay)) = launch_delay(tracks, k, mission, ctl)? {
        tracks[k] = t;
        let detail = format!(
            "launches {delay:.1} s later (at {:.1} s) and flies {:.2} m/s, keeping its arrival time",
            tracks[k].launch_time_s, tracks[k].speed_mps
        );
        return Ok(Ok(ResolutionStep {
            action: ResolutionAction::LaunchDelay,
            uav_id: id,
            from_uav_id: from,
            amount: delay,
            detail,
        }));
    }
    // The later-ranked UAV first; the other when the later one cannot fly higher in time.
    for (k, o) in [(k, o), (o, k)] {
        if let Some(step) = layer(mission, tracks, layers, (k, o), ctl)? {
            return Ok(Ok(step));
        }
    }
    let r = match replan_around(scene.terrain, scene.space, mission, tracks, (k, o), when, ctl)? {
        Ok(r) => r,
        Err(why) => return Ok(Err(why)),
    };
    tracks[k] = r.track;
    layers[k] = None;
    let detail = format!(
        "planned again around the track of '{}' ({} discs of {:.0} m around its positions while they conflicted, {} plan(s)): {:.0} m longer, at {:.2} m/s, keeping its arrival time",
        mission.uavs[o].id,
        r.discs,
        mission.coordination.separation.horizontal_m
            + super::replan::margin_m(scene.space, mission.coordination.separation.horizontal_m),
        r.attempts,
        r.added_m,
        tracks[k].speed_mps
    );
    Ok(Ok(ResolutionStep {
        action: ResolutionAction::Replan,
        uav_id: id,
        from_uav_id: from,
        amount: r.added_m,
        detail,
    }))
}

/// (b) on UAV `k` against UAV `o`, applied when it works.
fn layer(
    mission: &Mission,
    tracks: &mut [Track],
    layers: &mut [Option<LayerMemory>],
    (k, o): (usize, usize),
    ctl: &RunControl,
) -> Result<Option<ResolutionStep>, Canceled> {
    let (id, from) = (mission.uavs[k].id.clone(), Some(mission.uavs[o].id.clone()));
    let memory = layers[k].clone().filter(|m| m.fits(&tracks[k])).unwrap_or_else(|| LayerMemory::new(&tracks[k]));
    let Some((t, raise, memory)) = altitude_layer(tracks, (k, o), mission, &memory, ctl)? else { return Ok(None) };
    let Some(shift) = retime_layered(tracks, k, t, mission) else { return Ok(None) };
    layers[k] = Some(memory);
    let later = if shift > 0.0 { format!("; every arrival moves {shift:.2} s later") } else { String::new() };
    let detail = format!(
        "flies {raise:.0} m higher where it comes within {:.0} m of '{}' horizontally (ramps at the climb limit), \
         at {:.2} m/s{later}",
        mission.coordination.separation.horizontal_m, mission.uavs[o].id, tracks[k].speed_mps
    );
    Ok(Some(ResolutionStep {
        action: ResolutionAction::AltitudeLayer,
        uav_id: id,
        from_uav_id: from,
        amount: raise,
        detail,
    }))
}

/// The pair with the least separation ratio, in mission order.
fn closest(
    mission: &Mission,
    checks: &[PairResult],
    sep: &crate::planning::model::mission::Separation,
) -> Option<ClosestApproach> {
    let best = checks
        .iter()
        .filter_map(|(p, c)| c.closest.map(|e| (*p, e)))
        .min_by(|x, y| x.1.ratio(sep).total_cmp(&y.1.ratio(sep)))?;
    let ((a, b), e): ((usize, usize), Encounter) = best;
    Some(ClosestApproach {
        horizontal_m: e.horizontal_m,
        vertical_m: e.vertical_m,
        uav_ids: [mission.uavs[a].id.clone(), mission.uavs[b].id.clone()],
        t_s: e.t_s,
    })
}

/// The conflict naming a pair still in conflict: where and when.
fn loss_of_separation(mission: &Mission, (a, b): (usize, usize), c: &PairCheck, why: &str) -> Option<Conflict> {
    let (first, last) = c.conflict?;
    let (ia, ib) = (&mission.uavs[a].id, &mission.uavs[b].id);
    Some(Conflict {
        uav_ids: vec![ia.clone(), ib.clone()],
        kind: ConflictKind::LossOfSeparation,
        pair_count: 1,
        detail: format!(
            "'{ia}' and '{ib}' are closer than the separation from {:.1} s to {:.1} s; at {:.1} s '{ia}' is at \
             ({:.0}, {:.0}, {:.0}) with '{ib}' {:.0} m away horizontally and {:.0} m vertically; {why}",
            first.t_s, last.t_s, first.t_s, first.at[0], first.at[1], first.at[2], first.horizontal_m, first.vertical_m
        ),
    })
}
