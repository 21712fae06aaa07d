use super::*;

fn down() -> Result<(), StoreError> {
    Err(StoreError::Unavailable("refused".into()))
}

fn full() -> Result<(), StoreError> {
    Err(StoreError::Full("disk".into()))
}

#[test]
fn a_failed_ping_is_unavailable_until_one_answers() {
    let health = StoreHealth::default();
    assert_eq!(health.readiness(), Readiness::Ready);
    health.check_with(down, || panic!("no write probe while the storage is not full"));
    assert_eq!(health.readiness(), Readiness::Unavailable);
    health.check_with(|| Ok(()), || panic!("no write probe"));
    assert_eq!(health.readiness(), Readiness::Ready);
}

#[test]
fn an_outage_a_call_met_shows_at_once_and_the_next_good_ping_clears_it() {
    let health = StoreHealth::default();
    health.record(&StoreError::Task("not an outage".into()));
    assert_eq!(health.readiness(), Readiness::Ready);
    health.record(&StoreError::Unavailable("pool timeout".into()));
    assert_eq!(health.readiness(), Readiness::Unavailable);
    health.check_with(|| Ok(()), || Ok(()));
    assert_eq!(health.readiness(), Readiness::Ready);
}

#[test]
fn storage_full_lasts_until_a_write_succeeds() {
    let health = StoreHealth::default();
    health.record(&StoreError::Full("SQLITE_FULL".into()));
    assert_eq!(health.readiness(), Readiness::StorageFull);
    health.check_with(|| Ok(()), full);
    assert_eq!(health.readiness(), Readiness::StorageFull, "reads answer, writes still fail");
    let mut probed = false;
    health.check_with(down, || {
        probed = true;
        Ok(())
    });
    assert!(!probed, "no write probe while the database does not answer");
    assert_eq!(health.readiness(), Readiness::Unavailable, "unavailable comes first");
    health.check_with(|| Ok(()), || Ok(()));
    assert_eq!(health.readiness(), Readiness::Ready);
}

#[test]
fn a_ping_waiting_longer_than_the_probe_budget_is_an_outage_while_it_waits() {
    let health = Arc::new(StoreHealth::default());
    let (release, released) = std::sync::mpsc::channel::<()>();
    let checking = {
        let health = health.clone();
        std::thread::spawn(move || {
            health.check_with(
                || {
                    let _ = released.recv();
                    Ok(())
                },
                || Ok(()),
            )
        })
    };
    std::thread::sleep(PROBE_BUDGET / 2);
    assert_eq!(health.readiness(), Readiness::Ready, "within the budget");
    std::thread::sleep(PROBE_BUDGET);
    assert_eq!(health.readiness(), Readiness::Unavailable, "past the budget");
    release.send(()).unwrap();
    checking.join().unwrap();
    assert_eq!(health.readiness(), Readiness::Ready, "it answered");
}

#[test]
fn the_readiness_words_are_the_problem_codes() {
    use crate::service::problem::Code;
    assert_eq!(Readiness::Unavailable.name(), Code::StoreUnavailable.name());
    assert_eq!(Readiness::StorageFull.name(), Code::InsufficientStorage.name());
    assert_eq!(Readiness::Ready.name(), "ok");
}
