//! The store contract: what every [`Store`] backend must do, as checks over
//! `&dyn Store`. `tests/store_contract.rs` runs each against SQLite (always) and
//! PostgreSQL (when `UAV_TEST_DATABASE_URL` is set), each on an empty store.
//!
//! The checks panic (they are test code; this module is compiled in so that one
//! suite serves both backends). This file holds enqueue, listing, counting, purge
//! and terrains; [`leases`] claims, leases, fencing, cancel and recovery.

mod leases;

pub use leases::{
    a_canceled_running_job_is_canceled_when_recovered, a_short_lease_expires_and_is_recovered,
    cancel_of_queued_and_running_jobs, claim_takes_the_oldest_job_and_reads_its_kind,
    concurrent_claims_take_every_job_exactly_once, recover_owned_by_never_takes_a_live_siblings_job,
    the_old_lease_is_fenced_after_a_takeover, too_many_attempts_fail_the_job,
};

use std::time::Duration;

use super::{JobFilter, JobKind, JobStatus, NewJob, Store, StoreError, TerrainRecord};

/// A lease that outlives any check.
pub const LONG_LEASE: Duration = Duration::from_secs(600);

/// A queue bound no check reaches.
const ROOMY: u64 = 10_000;

/// A small terrain row named `id`.
pub fn terrain(id: &str) -> TerrainRecord {
    TerrainRecord {
        id: id.into(),
        name: format!("terrain {id}"),
        format: "esri_ascii".into(),
        cols: 3,
        rows: 2,
        cell_dx: 1.5,
        cell_dy: 2.0,
        origin_x: -1.0,
        origin_y: 4.0,
        max_x: 3.5,
        max_y: 8.0,
        z_min: -2.0,
        z_max: 11.25,
        nodata_cells: 1,
        crs: Some("EPSG:32632".into()),
        vertical_crs: None,
        height_unit: Some("metre".into()),
        planning_frame: Some("+proj=utm +zone=32 +datum=WGS84".into()),
        geodetic_anchor: Some(crate::planning::GeodeticAnchor { x_m: 1.0, y_m: 6.0, lat_deg: 47.4, lon_deg: 8.5 }),
        anchor_source: Some("crs".into()),
        sha256: format!("{id:0>64}"),
        file: format!("{id}.asc"),
        created_at: 1_700_000_000_000,
    }
}

/// A plan job `id` over `terrain_id`.
pub fn new_job(id: &str, terrain_id: &str) -> NewJob {
    NewJob {
        id: id.into(),
        kind: JobKind::Plan,
        terrain_id: terrain_id.into(),
        time_budget_s: Some(2.5),
        payload: format!(r#"{{"job":"{id}"}}"#),
        idempotency: None,
    }
}

/// Enqueues `id` over `terrain_id` (which must exist) with room in the queue.
pub fn enqueue(store: &dyn Store, id: &str, terrain_id: &str) -> super::Job {
    let (job, created) = store.enqueue(new_job(id, terrain_id), ROOMY).expect("enqueue");
    assert!(created, "{id} is new");
    job
}

fn keyed(id: &str, key: &str, digest: &str) -> NewJob {
    NewJob { idempotency: Some((key.into(), digest.into())), ..new_job(id, "t") }
}

/// Enqueue stores every field; the same idempotency key with the same body gives
/// the same job back, with another body a mismatch.
pub fn enqueue_stores_the_job_and_honours_idempotency_keys(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    let (job, created) = store.enqueue(keyed("a", "key-1", "digest-1"), ROOMY).unwrap();
    assert!(created);
    assert_eq!((job.id.as_str(), job.kind, job.status), ("a", JobKind::Plan, JobStatus::Queued));
    assert_eq!((job.terrain_id.as_str(), job.time_budget_s, job.payload.as_str()), ("t", Some(2.5), r#"{"job":"a"}"#));
    assert_eq!((job.attempts, job.lease_owner.as_deref(), job.started_at, job.finished_at), (0, None, None, None));
    assert!(job.created_at > 1_600_000_000_000, "created_at is milliseconds since the epoch: {}", job.created_at);
    assert_eq!(store.get_job("a").unwrap().as_ref(), Some(&job));

    let (again, created) = store.enqueue(keyed("b", "key-1", "digest-1"), ROOMY).unwrap();
    assert!(!created, "same key, same body: the first job");
    assert_eq!(again, job);
    let other = store.enqueue(keyed("c", "key-1", "digest-2"), ROOMY);
    assert!(matches!(other, Err(StoreError::IdempotencyMismatch)), "{other:?}");
    assert_eq!(store.get_job("b").unwrap(), None);
    assert_eq!(store.get_job("c").unwrap(), None);
    assert!(matches!(store.enqueue(new_job("a", "t"), ROOMY), Err(StoreError::Duplicate(_))), "an id is unique");
}

/// Concurrent submits with one idempotency key make one job, and all get it.
pub fn concurrent_submits_with_one_key_make_one_job(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..6)
            .map(|k| s.spawn(move || store.enqueue(keyed(&format!("j{k}"), "shared", "same-body"), ROOMY)))
            .collect();
        handles.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    let results: Vec<_> = results.into_iter().map(|r| r.expect("every submit succeeds")).collect();
    assert_eq!(results.iter().filter(|(_, created)| *created).count(), 1, "one job is created");
    assert!(results.iter().all(|(job, _)| job.id == results[0].0.id), "all get the same job");
    assert_eq!(store.list_jobs(&JobFilter { limit: 100, ..Default::default() }).unwrap().len(), 1);
}

/// `max_queued` jobs may wait; another is `QueueFull` until one leaves the queue.
pub fn the_queue_limit_refuses_beyond_max_queued(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    for id in ["a", "b"] {
        store.enqueue(new_job(id, "t"), 2).unwrap();
    }
    let full = store.enqueue(new_job("c", "t"), 2);
    assert!(matches!(full, Err(StoreError::QueueFull { max: 2 })), "{full:?}");
    assert!(store.claim("r", LONG_LEASE).unwrap().is_some());
    store.enqueue(new_job("c", "t"), 2).expect("a claimed job frees a place");
}

/// The queue bound follows every way out of and back into the queue: a claim and a
/// cancel free a place, a recovered job takes one again, a job deleted by purge
/// frees none (it had left the queue).
pub fn the_queue_bound_follows_claims_cancels_and_recovery(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    let full =
        |store: &dyn Store, id: &str| matches!(store.enqueue(new_job(id, "t"), 2), Err(StoreError::QueueFull { .. }));
    store.enqueue(new_job("a", "t"), 2).unwrap();
    store.enqueue(new_job("b", "t"), 2).unwrap();
    assert!(full(store, "x"), "two queued of two");
    let running = store.claim("w", LONG_LEASE).unwrap().expect("a");
    store.enqueue(new_job("c", "t"), 2).expect("the claim freed a place");
    assert_eq!(store.cancel("c").unwrap(), super::CancelOutcome::Canceled);
    store.enqueue(new_job("d", "t"), 2).expect("the cancel freed a place");
    assert!(full(store, "x"), "b and d queued");
    let lease = super::Lease::of("w", &running);
    assert!(store.finish(&running.id, &lease, &super::Finish::Requeue).unwrap(), "a back to the queue");
    assert!(full(store, "y"), "a requeued takes a place again: three queued, none enqueued");
    assert_eq!(count(store, JobStatus::Queued), 3);
    for _ in 0..3 {
        let j = store.claim("w", LONG_LEASE).unwrap().expect("queued");
        assert!(store.finish(&j.id, &super::Lease::of("w", &j), &super::Finish::Succeeded("{}".into())).unwrap());
    }
    // Finished more than 0 ms ago: past the millisecond they ended in.
    std::thread::sleep(Duration::from_millis(5));
    assert_eq!(store.purge_finished(Duration::ZERO).unwrap(), 4, "a, b, d and the canceled c");
    store.enqueue(new_job("e", "t"), 2).unwrap();
    store.enqueue(new_job("f", "t"), 2).expect("an empty queue has two places");
    assert!(full(store, "z"));
}

/// Concurrent submits never overfill the queue: the limit is exact.
pub fn the_queue_limit_is_exact_under_concurrent_submits(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    let accepted = std::thread::scope(|s| {
        let handles: Vec<_> =
            (0..8).map(|k| s.spawn(move || store.enqueue(new_job(&format!("j{k}"), "t"), 3))).collect();
        handles.into_iter().map(|h| h.join().expect("thread")).filter(Result::is_ok).count()
    });
    assert_eq!(accepted, 3);
    assert_eq!(count(store, JobStatus::Queued), 3);
}

/// A job over a terrain that does not exist is refused, and nothing is stored.
pub fn a_job_over_an_unknown_terrain_is_refused(store: &dyn Store) {
    let r = store.enqueue(new_job("a", "nowhere"), ROOMY);
    assert!(matches!(&r, Err(StoreError::UnknownTerrain(t)) if t == "nowhere"), "{r:?}");
    assert_eq!(store.get_job("a").unwrap(), None);
}

fn count(store: &dyn Store, status: JobStatus) -> u64 {
    store.count_by_status().unwrap().into_iter().find(|(s, _)| *s == status).map_or(0, |(_, n)| n)
}

/// Counts cover every status, zero included.
pub fn count_by_status_counts_every_status(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    let counts = store.count_by_status().unwrap();
    assert_eq!(counts.len(), JobStatus::ALL.len());
    assert!(counts.iter().all(|(_, n)| *n == 0));
    for id in ["q1", "q2", "r", "s", "f", "c"] {
        enqueue(store, id, "t");
    }
    let mut claimed = Vec::new();
    for _ in 0..3 {
        claimed.push(store.claim("w", LONG_LEASE).unwrap().expect("claim"));
    }
    let lease = |j: &super::Job| super::Lease::of("w", j);
    assert!(store.finish(&claimed[1].id, &lease(&claimed[1]), &super::Finish::Succeeded("{}".into())).unwrap());
    assert!(store.finish(&claimed[2].id, &lease(&claimed[2]), &super::Finish::Failed("{}".into())).unwrap());
    assert_eq!(store.cancel("c").unwrap(), super::CancelOutcome::Canceled);
    let expected = [
        (JobStatus::Queued, 2),
        (JobStatus::Running, 1),
        (JobStatus::Succeeded, 1),
        (JobStatus::Failed, 1),
        (JobStatus::Canceled, 1),
    ];
    for (status, n) in expected {
        assert_eq!(count(store, status), n, "{status:?}");
    }
}

/// Listing is newest first, bounded, filtered by status, paged by `before_seq`.
pub fn list_filters_by_status_and_pages_by_cursor(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    for id in ["j1", "j2", "j3", "j4", "j5"] {
        enqueue(store, id, "t");
    }
    assert_eq!(store.cancel("j2").unwrap(), super::CancelOutcome::Canceled);
    let ids = |jobs: Vec<super::Job>| jobs.into_iter().map(|j| j.id).collect::<Vec<_>>();
    let page = |status, limit, before_seq| store.list_jobs(&JobFilter { status, limit, before_seq }).unwrap();
    let first = page(None, 2, None);
    assert_eq!(ids(first.clone()), ["j5", "j4"]);
    let second = page(None, 2, Some(first[1].seq));
    assert_eq!(ids(second.clone()), ["j3", "j2"]);
    assert_eq!(ids(page(None, 2, Some(second[1].seq))), ["j1"]);
    assert_eq!(ids(page(Some(JobStatus::Queued), 10, None)), ["j5", "j4", "j3", "j1"]);
    assert_eq!(ids(page(Some(JobStatus::Queued), 10, Some(second[0].seq))), ["j1"]);
    assert_eq!(ids(page(Some(JobStatus::Canceled), 10, None)), ["j2"]);
    assert!(page(Some(JobStatus::Running), 10, None).is_empty());
}

/// Finished jobs older than the retention are deleted; queued and running never.
pub fn purge_deletes_only_finished_jobs_past_retention(store: &dyn Store) {
    store.insert_terrain(&terrain("t")).unwrap();
    for id in ["done", "running", "queued"] {
        enqueue(store, id, "t");
    }
    let done = store.claim("w", LONG_LEASE).unwrap().unwrap();
    assert!(store.finish("done", &super::Lease::of("w", &done), &super::Finish::Succeeded("{}".into())).unwrap());
    assert!(store.claim("w", LONG_LEASE).unwrap().is_some());
    assert_eq!(store.purge_finished(Duration::from_secs(3600)).unwrap(), 0, "within the retention");
    std::thread::sleep(Duration::from_millis(30));
    assert_eq!(store.purge_finished(Duration::from_millis(1)).unwrap(), 1);
    assert_eq!(store.get_job("done").unwrap(), None);
    assert!(store.get_job("running").unwrap().is_some());
    assert!(store.get_job("queued").unwrap().is_some());
}

/// Terrain rows round-trip; a terrain a queued or running job uses cannot be deleted.
pub fn a_terrain_in_use_is_not_deleted(store: &dyn Store) {
    let t = terrain("t");
    store.insert_terrain(&t).unwrap();
    assert!(matches!(store.insert_terrain(&t), Err(StoreError::Duplicate(_))));
    assert_eq!(store.get_terrain("t").unwrap().as_ref(), Some(&t));
    store.insert_terrain(&TerrainRecord { geodetic_anchor: None, crs: None, ..terrain("u") }).unwrap();
    assert_eq!(store.list_terrains().unwrap().len(), 2);
    enqueue(store, "queued", "t");
    let r = store.delete_terrain("t");
    assert!(matches!(&r, Err(StoreError::TerrainInUse(id)) if id == "t"), "queued: {r:?}");
    let job = store.claim("w", LONG_LEASE).unwrap().unwrap();
    assert!(matches!(store.delete_terrain("t"), Err(StoreError::TerrainInUse(_))), "running");
    assert!(store.finish(&job.id, &super::Lease::of("w", &job), &super::Finish::Succeeded("{}".into())).unwrap());
    assert_eq!(store.delete_terrain("t").unwrap().as_ref(), Some(&t), "finished jobs do not hold it");
    assert_eq!(store.delete_terrain("t").unwrap(), None);
    assert!(matches!(store.enqueue(new_job("late", "t"), ROOMY), Err(StoreError::UnknownTerrain(_))));
}

/// An enqueue and a delete of its terrain racing: exactly one of them wins.
pub fn enqueue_and_terrain_delete_racing_never_strand_a_job(store: &dyn Store) {
    for round in 0..12 {
        let id = format!("t{round}");
        store.insert_terrain(&terrain(&id)).unwrap();
        let (queued, deleted) = std::thread::scope(|s| {
            let job = s.spawn(|| store.enqueue(new_job(&format!("j{round}"), &id), ROOMY));
            let delete = s.spawn(|| store.delete_terrain(&id));
            (job.join().expect("enqueue thread"), delete.join().expect("delete thread"))
        });
        match (&queued, &deleted) {
            (Ok(_), Err(StoreError::TerrainInUse(_))) | (Err(StoreError::UnknownTerrain(_)), Ok(Some(_))) => {}
            other => panic!("round {round}: {other:?}"),
        }
    }
}

/// A status or kind this build does not know is an error, not a guess. `exec`
/// runs a statement on the backend's database directly.
pub fn unknown_stored_values_are_errors(store: &dyn Store, exec: &dyn Fn(&str)) {
    store.insert_terrain(&terrain("t")).unwrap();
    enqueue(store, "odd-kind", "t");
    enqueue(store, "odd-status", "t");
    exec("UPDATE jobs SET kind = 'teleport' WHERE id = 'odd-kind'");
    let r = store.get_job("odd-kind");
    assert!(matches!(&r, Err(StoreError::UnknownStored { column: "kind", value }) if value == "teleport"), "{r:?}");
    exec("UPDATE jobs SET kind = 'plan', status = 'paused' WHERE id = 'odd-status'");
    let r = store.get_job("odd-status");
    assert!(matches!(&r, Err(StoreError::UnknownStored { column: "status", value }) if value == "paused"), "{r:?}");
    assert!(matches!(store.count_by_status(), Err(StoreError::UnknownStored { column: "status", .. })));
    assert!(matches!(store.cancel("odd-status"), Err(StoreError::UnknownStored { column: "status", .. })));
}
