//! The exact solver behind [`coordinate`](super::coordinate); input is validated.

use super::{Arrival, Conflict, ConflictKind, Coordination, CoordinationRequest, CoordinationState, Cruise, StillAir};
use crate::planning::model::mission::Interval;

/// Relative rounding allowance for window comparisons (see the module doc).
pub(super) const REL_TOL: f64 = 1e-12;

/// One UAV's arrival window `[earliest, latest]`, seconds.
#[derive(Clone, Copy, Debug)]
struct Window {
    earliest: f64,
    latest: f64,
}

/// What sets one end of an anchor's `dt` interval.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Bound {
    /// `interval_s.min` or `interval_s.max`.
    Range,
    /// The window of the UAV at this rank (`earliest` or `latest` end).
    Uav { rank: usize, earliest: bool },
}

/// The exact `dt` interval `[lo, hi]` that one anchor allows, with what sets each end.
#[derive(Clone, Copy, Debug)]
struct AnchorRange {
    lo: f64,
    lo_by: Bound,
    hi: f64,
    hi_by: Bound,
    /// The largest of the times that set `lo` and `hi` by arithmetic (the anchor's
    /// arrival and the window ends named by `lo_by` / `hi_by`; an interval end is
    /// exact): their rounding scale, which the rounding allowance is relative to.
    scale: f64,
}

/// Solves a validated request, UAV `i` taking off at `launch_s[i]` (zeros for
/// [`coordinate`](super::coordinate)). O(n^2) time, O(n) memory and output.
pub(super) fn solve(request: &CoordinationRequest, launch_s: &[f64]) -> Coordination {
    let still: Vec<StillAir> = request.uavs.iter().map(|u| StillAir { length_m: u.track_length_m }).collect();
    let cruises: Vec<&dyn Cruise> = still.iter().map(|c| c as &dyn Cruise).collect();
    solve_cruising(request, launch_s, &cruises)
}

/// [`solve`] with UAV `i`'s flight times from `cruises[i]`.
pub(super) fn solve_cruising(request: &CoordinationRequest, launch_s: &[f64], cruises: &[&dyn Cruise]) -> Coordination {
    let uavs = &request.uavs;
    let launch = |i: usize| launch_s.get(i).copied().unwrap_or(0.0);
    let windows: Vec<Window> = (uavs.iter().enumerate())
        .map(|(i, u)| Window {
            earliest: launch(i) + cruises[i].flight_s(u.speed_mps.max),
            latest: launch(i) + cruises[i].flight_s(u.speed_mps.min),
        })
        .collect();
    // `order[r]` is the input index of the UAV at rank r (0-based); stable sort
    // keeps input order on ties.
    let mut order: Vec<usize> = (0..uavs.len()).collect();
    order.sort_by(|&a, &b| windows[a].earliest.total_cmp(&windows[b].earliest));
    let mut rank_of = vec![0; uavs.len()];
    for (r, &i) in order.iter().enumerate() {
        rank_of[i] = r;
    }

    let mut times: Vec<Option<f64>> = vec![None; uavs.len()];
    let (state, interval_s, conflicts);
    let t_star = windows.iter().map(|w| w.earliest).fold(0.0, f64::max);
    let min_latest = windows.iter().map(|w| w.latest).fold(f64::INFINITY, f64::min);
    // Relative to the compared times, not to the whole team's: a huge window
    // elsewhere must not let two disjoint small ones pass as touching.
    if t_star <= min_latest + REL_TOL * t_star {
        state = CoordinationState::Simultaneous;
        interval_s = None;
        conflicts = Vec::new();
        times.iter_mut().for_each(|t| *t = Some(t_star));
    } else {
        let ranked: Vec<Window> = order.iter().map(|&i| windows[i]).collect();
        let ranges: Vec<AnchorRange> =
            (0..ranked.len()).map(|j| anchor_range(&ranked, j, request.interval_s)).collect();
        let mut best: Option<(usize, f64, f64)> = None;
        for (j, r) in ranges.iter().enumerate() {
            if r.lo <= r.hi + REL_TOL * r.scale {
                let dt = r.lo.min(request.interval_s.max);
                // A later anchor wins only when clearly smaller (ties: lowest rank).
                if best.is_none_or(|(_, b, scale)| dt < b - REL_TOL * scale.max(r.scale)) {
                    best = Some((j, dt, r.scale));
                }
            }
        }
        if let Some((j, dt, _)) = best {
            state = CoordinationState::Sequential;
            interval_s = Some(dt);
            conflicts = Vec::new();
            let anchor = ranked[j].earliest;
            for (k, w) in ranked.iter().enumerate() {
                let t = if k == j { anchor } else { (anchor + (k as f64 - j as f64) * dt).clamp(w.earliest, w.latest) };
                times[order[k]] = Some(t);
            }
        } else {
            state = CoordinationState::Infeasible;
            interval_s = None;
            let ids: Vec<&str> = order.iter().map(|&i| uavs[i].id.as_str()).collect();
            let mut c = disjoint_pairs(request, &windows);
            c.extend(ranges.iter().enumerate().map(|(j, r)| anchor_conflict(&ids, &ranked, j, r)));
            conflicts = c;
        }
    }

    let arrivals = uavs
        .iter()
        .enumerate()
        .map(|(i, u)| Arrival {
            uav_id: u.id.clone(),
            rank: rank_of[i] + 1,
            arrival_time_s: times[i],
            speed_mps: times[i].map(|t| cruises[i].airspeed_for(t - launch(i), u.speed_mps)),
            window_s: Interval { min: windows[i].earliest, max: windows[i].latest },
            hold_s: 0.0,
        })
        .collect();
    Coordination { state, interval_s, arrivals, conflicts, closest_approach: None, resolution: Vec::new() }
}

/// The exact `dt` interval for anchor rank `j` over windows in rank order: for
/// rank `k`, `E_k <= E_j + (k - j) dt <= T_k` bounds `dt` from both sides. O(n).
fn anchor_range(ranked: &[Window], j: usize, range: Interval) -> AnchorRange {
    let anchor = ranked[j].earliest;
    let mut r = AnchorRange { lo: range.min, lo_by: Bound::Range, hi: range.max, hi_by: Bound::Range, scale: 0.0 };
    for (k, w) in ranked.iter().enumerate() {
        let (lower, lower_earliest, upper, upper_earliest) = if k > j {
            let d = (k - j) as f64;
            ((w.earliest - anchor) / d, true, (w.latest - anchor) / d, false)
        } else if k < j {
            let m = (j - k) as f64;
            ((anchor - w.latest) / m, false, (anchor - w.earliest) / m, true)
        } else {
            continue;
        };
        if lower > r.lo {
            r.lo = lower;
            r.lo_by = Bound::Uav { rank: k, earliest: lower_earliest };
        }
        if upper < r.hi {
            r.hi = upper;
            r.hi_by = Bound::Uav { rank: k, earliest: upper_earliest };
        }
    }
    let end = |by: Bound| match by {
        Bound::Range => 0.0,
        Bound::Uav { rank, earliest: true } => ranked[rank].earliest,
        Bound::Uav { rank, earliest: false } => ranked[rank].latest,
    };
    r.scale = anchor.max(end(r.lo_by)).max(end(r.hi_by));
    r
}

/// The disjoint window pairs, one entry per UAV `a` whose window ends before some
/// other begins, in input order: `[a, b]` with `b` the UAV whose window begins last
/// (ties: input order), and `pair_count` the number of windows beginning after `a`'s
/// ends beyond the rounding allowance (relative to the later time, as in the
/// simultaneous check: `e > latest + 1e-12 e`, monotone in `e`). At most n entries,
/// each of O(1) size. O(n log n).
fn disjoint_pairs(request: &CoordinationRequest, windows: &[Window]) -> Vec<Conflict> {
    let mut earliest: Vec<f64> = windows.iter().map(|w| w.earliest).collect();
    earliest.sort_by(f64::total_cmp);
    // The first UAV in input order whose window begins last.
    let last =
        (0..windows.len()).fold(0, |best, i| if windows[i].earliest > windows[best].earliest { i } else { best });
    let mut out = Vec::new();
    for (first, wf) in windows.iter().enumerate() {
        let later = earliest.len() - earliest.partition_point(|&e| e <= wf.latest + REL_TOL * e);
        if later == 0 {
            continue;
        }
        let (f, s, ws) = (&request.uavs[first], &request.uavs[last], windows[last]);
        let others = match later - 1 {
            0 => String::new(),
            1 => " (and 1 other UAV cannot either)".to_string(),
            k => format!(" (and {k} other UAVs cannot either)"),
        };
        out.push(Conflict {
            uav_ids: vec![f.id.clone(), s.id.clone()],
            kind: ConflictKind::DisjointWindows,
            pair_count: later,
            detail: format!(
                "UAV '{}' must arrive by {:.3} s (window [{:.3}, {:.3}] s) but UAV '{}' \
                 cannot arrive before {:.3} s (window [{:.3}, {:.3}] s){others}: no common arrival time",
                f.id, wf.latest, wf.earliest, wf.latest, s.id, ws.earliest, ws.earliest, ws.latest
            ),
        });
    }
    out
}

/// Explains why anchor rank `j` admits no `dt`. `ids` are in rank order.
fn anchor_conflict(ids: &[&str], ranked: &[Window], j: usize, r: &AnchorRange) -> Conflict {
    let mut uav_ids = vec![ids[j].to_string()];
    for by in [r.lo_by, r.hi_by] {
        if let Bound::Uav { rank, .. } = by
            && !uav_ids.iter().any(|id| id == ids[rank])
        {
            uav_ids.push(ids[rank].to_string());
        }
    }
    let why = |by: Bound, lower: bool| match by {
        Bound::Range if lower => "interval_s.min".to_string(),
        Bound::Range => "interval_s.max".to_string(),
        Bound::Uav { rank, earliest } => {
            let w = ranked[rank];
            if earliest {
                format!("UAV '{}' at rank {} cannot arrive before {:.3} s", ids[rank], rank + 1, w.earliest)
            } else {
                format!("UAV '{}' at rank {} must arrive by {:.3} s", ids[rank], rank + 1, w.latest)
            }
        }
    };
    Conflict {
        uav_ids,
        kind: ConflictKind::SequentialAnchor,
        pair_count: 0,
        detail: format!(
            "anchoring UAV '{}' (rank {}) at its earliest arrival {:.3} s needs \
             dt >= {:.3} s ({}) and dt <= {:.3} s ({})",
            ids[j],
            j + 1,
            ranked[j].earliest,
            r.lo,
            why(r.lo_by, true),
            r.hi,
            why(r.hi_by, false)
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchor_range_is_the_exact_intersection() {
        // Ranked windows [10, 12], [20, 25], [50, 60]; anchor rank 0 at 10:
        // rank 1: 20 <= 10 + dt <= 25 -> dt in [10, 15];
        // rank 2: 50 <= 10 + 2dt <= 60 -> dt in [20, 25]. Empty.
        let w = |earliest, latest| Window { earliest, latest };
        let anchor = |r: &[Window], j, range| {
            let a = anchor_range(r, j, range);
            (a.lo, a.hi)
        };
        let ranked = [w(10.0, 12.0), w(20.0, 25.0), w(50.0, 60.0)];
        let range = Interval { min: 0.0, max: 600.0 };
        let (lo, hi) = anchor(&ranked, 0, range);
        assert_eq!((lo, hi), (20.0, 15.0));
        // Anchor rank 1 at 20: rank 0: 10 <= 20 - dt <= 12 -> dt in [8, 10];
        // rank 2: 50 <= 20 + dt <= 60 -> dt in [30, 40]. Empty.
        assert_eq!(anchor(&ranked, 1, range), (30.0, 10.0));
        // Anchor rank 2 at 50: rank 0: 10 <= 50 - 2dt <= 12 -> dt in [19, 20];
        // rank 1: 20 <= 50 - dt <= 25 -> dt in [25, 30]. Empty.
        assert_eq!(anchor(&ranked, 2, range), (25.0, 20.0));
        // The interval range clips both ends.
        let ranked = [w(10.0, 100.0), w(20.0, 100.0)];
        let narrow = Interval { min: 12.0, max: 50.0 };
        assert_eq!(anchor(&ranked, 0, narrow), (12.0, 50.0));
    }
}
