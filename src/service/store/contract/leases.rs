//! The contract of claims, leases, fencing, cancel and recovery.

use std::collections::HashSet;
use std::time::Duration;

use super::{LONG_LEASE, enqueue, terrain};
use crate::planning::Phase;
use crate::service::store::{CancelOutcome, Finish, Job, JobKind, JobStatus, Lease, Recover, Renewal, Store};

/// A lease the checks wait out.
const SHORT_LEASE: Duration = Duration::from_millis(300);

/// Comfortably past [`SHORT_LEASE`] on the backend's clock.
fn wait_out_short_lease() {
    std::thread::sleep(SHORT_LEASE * 2 + Duration::from_millis(100));
}

const ABANDONED: &str = r#"{"code":"job_abandoned"}"#;

fn job(store: &dyn Store, id: &str) -> Job {
    store.get_job(id).expect("get_job").unwrap_or_else(|| panic!("job {id} exists"))
}

fn claim(store: &dyn Store, owner: &str, lease: Duration) -> Job {
    store.claim(owner, lease).expect("claim").expect("a queued job")
}

fn recover(store: &dyn Store, which: &Recover) -> (usize, usize) {
    store.recover(which, 5, ABANDONED).expect("recover")
}

/// The oldest queued job first: running, leased, attempts + 1, its kind read back;
/// a requeued job keeps its attempts and is claimed again before younger ones.
pub fn claim_takes_the_oldest_job_and_reads_its_kind(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    enqueue(store, "old", "t");
    enqueue(store, "young", "t");
    let first = claim(store, "w", LONG_LEASE);
    assert_eq!(
        (first.id.as_str(), first.kind, first.status, first.attempts),
        ("old", JobKind::Plan, JobStatus::Running, 1)
    );
    assert_eq!(first.lease_owner.as_deref(), Some("w"));
    let (started, expires) = (first.started_at.expect("started_at"), first.lease_expires_at.expect("expiry"));
    let lease_ms = i64::try_from(LONG_LEASE.as_millis()).unwrap();
    assert!((expires - started - lease_ms).abs() < 5_000, "expiry {expires} is start {started} + the lease");
    assert_eq!(job(store, "old"), first);

    assert!(store.finish("old", &Lease::of("w", &first), &Finish::Requeue).unwrap());
    let back = job(store, "old");
    assert_eq!((back.status, back.attempts, back.lease_owner, back.started_at), (JobStatus::Queued, 1, None, None));
    let again = claim(store, "w", LONG_LEASE);
    assert_eq!((again.id.as_str(), again.attempts), ("old", 2));
    assert_eq!(claim(store, "w", LONG_LEASE).id, "young");
    assert_eq!(store.claim("w", LONG_LEASE).unwrap(), None, "nothing left");
}

/// Claimers on many threads: every job is claimed exactly once.
pub fn concurrent_claims_take_every_job_exactly_once(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    let jobs = 40;
    for k in 0..jobs {
        enqueue(store, &format!("j{k:02}"), "t");
    }
    let claimed: Vec<String> = std::thread::scope(|s| {
        let claimers: Vec<_> = (0..6)
            .map(|w| {
                s.spawn(move || {
                    let owner = format!("w{w}");
                    let mut mine = Vec::new();
                    while let Some(j) = store.claim(&owner, LONG_LEASE).expect("claim") {
                        assert_eq!(j.lease_owner.as_deref(), Some(owner.as_str()));
                        mine.push(j.id);
                    }
                    mine
                })
            })
            .collect();
        claimers.into_iter().flat_map(|h| h.join().expect("claimer")).collect()
    });
    let distinct: HashSet<&String> = claimed.iter().collect();
    assert_eq!(claimed.len(), jobs, "claims: {claimed:?}");
    assert_eq!(distinct.len(), jobs, "a job was claimed twice: {claimed:?}");
    let running = store.count_by_status().unwrap().into_iter().find(|(s, _)| *s == JobStatus::Running);
    assert_eq!(running, Some((JobStatus::Running, jobs as u64)));
    assert!(claimed.iter().all(|id| job(store, id).attempts == 1));
}

/// A lease expires on the backend's clock; then (and only then) recover requeues it.
pub fn a_short_lease_expires_and_is_recovered(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    enqueue(store, "long", "t");
    enqueue(store, "short", "t");
    claim(store, "w", LONG_LEASE);
    claim(store, "w", SHORT_LEASE);
    assert_eq!(recover(store, &Recover::Expired), (0, 0), "no lease has expired yet");
    wait_out_short_lease();
    assert_eq!(recover(store, &Recover::Expired), (1, 0));
    let short = job(store, "short");
    assert_eq!((short.status, short.lease_owner, short.lease_expires_at), (JobStatus::Queued, None, None));
    assert_eq!(job(store, "long").status, JobStatus::Running);
    assert_eq!(recover(store, &Recover::Expired), (0, 0), "requeued once");
}

/// After its lease expired and another replica took the job, the old holder's
/// renew reports the lease lost and its progress and finish change nothing; the
/// new holder finishes. The same holds for a replica restarted under its own id.
pub fn the_old_lease_is_fenced_after_a_takeover(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    enqueue(store, "j", "t");
    let stalled = Lease::of("a", &claim(store, "a", SHORT_LEASE));
    assert!(store.progress("j", &stalled, Phase::Planning, 0.25).unwrap(), "the holder reports progress");
    wait_out_short_lease();
    assert_eq!(recover(store, &Recover::Expired), (1, 0));
    let taken = claim(store, "b", LONG_LEASE);
    let current = Lease::of("b", &taken);
    assert_eq!(taken.attempts, stalled.attempt + 1);
    assert_eq!(taken.progress_fraction, 0.0, "a claim starts progress afresh");

    let renewal = store.renew(&[("j".into(), stalled.clone())], LONG_LEASE).unwrap();
    assert_eq!(renewal, Renewal { canceled: vec![], lost: vec!["j".into()] });
    assert!(!store.progress("j", &stalled, Phase::Coordinating, 0.9).unwrap());
    assert!(!store.finish("j", &stalled, &Finish::Succeeded("stale".into())).unwrap());
    assert!(!store.finish("j", &stalled, &Finish::Requeue).unwrap());
    assert_eq!(job(store, "j"), taken, "the old lease changed nothing");

    assert!(store.progress("j", &current, Phase::Planning, 0.5).unwrap());
    assert_eq!(store.renew(&[("j".into(), current.clone())], LONG_LEASE).unwrap(), Renewal::default());
    assert!(store.finish("j", &current, &Finish::Succeeded("fresh".into())).unwrap());
    let done = job(store, "j");
    assert_eq!((done.status, done.result.as_deref()), (JobStatus::Succeeded, Some("fresh")));
    assert!(!store.finish("j", &current, &Finish::Failed("late".into())).unwrap(), "finished once");

    // A replica restarted under its id: its old attempt is fenced from the new one.
    enqueue(store, "k", "t");
    let before = Lease::of("a", &claim(store, "a", LONG_LEASE));
    assert_eq!(recover(store, &Recover::ExpiredOrOwnedBy("a".into())), (1, 0));
    let after = Lease::of("a", &claim(store, "a", LONG_LEASE));
    let renewal = store.renew(&[("k".into(), before.clone()), ("k".into(), after.clone())], LONG_LEASE).unwrap();
    assert_eq!(renewal.lost, ["k"], "only the old attempt is lost");
    assert!(!store.finish("k", &before, &Finish::Failed("old".into())).unwrap());
    assert!(store.finish("k", &after, &Finish::Succeeded("new".into())).unwrap());
    assert_eq!(job(store, "k").result.as_deref(), Some("new"));
}

/// A queued job is canceled at once; a running one is flagged, the flag reaches
/// its holder through renew, and it ends canceled; a finished job stays as it is.
pub fn cancel_of_queued_and_running_jobs(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    enqueue(store, "running", "t");
    enqueue(store, "queued", "t");
    let lease = Lease::of("w", &claim(store, "w", LONG_LEASE));
    assert_eq!(store.cancel("queued").unwrap(), CancelOutcome::Canceled);
    let queued = job(store, "queued");
    assert_eq!(queued.status, JobStatus::Canceled);
    assert!(queued.finished_at.is_some());
    assert_eq!(store.claim("w", LONG_LEASE).unwrap(), None, "a canceled job is not claimed");

    assert_eq!(store.cancel("running").unwrap(), CancelOutcome::Requested);
    let running = job(store, "running");
    assert!(running.cancel_requested);
    assert_eq!(running.status, JobStatus::Running);
    let renewal = store.renew(&[("running".into(), lease.clone())], LONG_LEASE).unwrap();
    assert_eq!(renewal, Renewal { canceled: vec!["running".into()], lost: vec![] });
    assert!(store.finish("running", &lease, &Finish::Canceled).unwrap());
    assert_eq!(job(store, "running").status, JobStatus::Canceled);
    assert_eq!(store.cancel("running").unwrap(), CancelOutcome::AlreadyFinished(JobStatus::Canceled));
    assert_eq!(store.cancel("nobody").unwrap(), CancelOutcome::NotFound);
}

/// At start-up a replica takes back its own jobs and expired ones, never a live
/// sibling's.
pub fn recover_owned_by_never_takes_a_live_siblings_job(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    for id in ["mine", "sibling", "dead"] {
        enqueue(store, id, "t");
    }
    claim(store, "me", LONG_LEASE);
    let sibling = Lease::of("sib", &claim(store, "sib", LONG_LEASE));
    claim(store, "gone", SHORT_LEASE);
    wait_out_short_lease();
    assert_eq!(recover(store, &Recover::ExpiredOrOwnedBy("me".into())), (2, 0));
    assert_eq!(job(store, "mine").status, JobStatus::Queued);
    assert_eq!(job(store, "dead").status, JobStatus::Queued);
    let live = job(store, "sibling");
    assert_eq!((live.status, live.lease_owner.as_deref()), (JobStatus::Running, Some("sib")));
    assert_eq!(store.renew(&[("sibling".into(), sibling)], LONG_LEASE).unwrap(), Renewal::default());
}

/// A job found with an expired lease after `max_attempts` claims fails with the problem.
pub fn too_many_attempts_fail_the_job(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    enqueue(store, "j", "t");
    claim(store, "w", SHORT_LEASE);
    wait_out_short_lease();
    assert_eq!(store.recover(&Recover::Expired, 2, ABANDONED).unwrap(), (1, 0), "attempt 1 of 2: requeued");
    claim(store, "w", SHORT_LEASE);
    wait_out_short_lease();
    assert_eq!(store.recover(&Recover::Expired, 2, ABANDONED).unwrap(), (0, 1), "attempt 2 of 2: failed");
    let failed = job(store, "j");
    assert_eq!((failed.status, failed.error.as_deref()), (JobStatus::Failed, Some(ABANDONED)));
    assert_eq!((failed.lease_owner, failed.lease_expires_at), (None, None));
    assert!(failed.finished_at.is_some());
}

/// A running job whose cancel was asked for and whose holder died ends canceled.
pub fn a_canceled_running_job_is_canceled_when_recovered(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    enqueue(store, "j", "t");
    claim(store, "w", SHORT_LEASE);
    assert_eq!(store.cancel("j").unwrap(), CancelOutcome::Requested);
    wait_out_short_lease();
    assert_eq!(recover(store, &Recover::Expired), (1, 0));
    let j = job(store, "j");
    assert_eq!(j.status, JobStatus::Canceled);
    assert!(j.finished_at.is_some());
    assert!(matches!(store.delete_terrain("t"), Ok(Some(_))), "a canceled job does not hold its terrain");
}
