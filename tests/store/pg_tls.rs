//! TLS to PostgreSQL: `sslmode` and `sslrootcert` in the database URL, as libpq
//! reads them, through the service's own pool (`postgres::connect`). Needs
//! `UAV_TEST_DATABASE_URL` on a server with TLS on and `UAV_TEST_PG_CA` (the CA that
//! signed its certificate) and `UAV_TEST_PG_OTHER_CA` (one that did not), which
//! `.ci/postgres-env` sets up; `#[ignore]`d like the other PostgreSQL tests.

use uav_planner::service::store::StoreError;
use uav_planner::service::store::postgres::events::PgEvents;
use uav_planner::service::store::postgres::{PgPool, REQUEST_ACQUIRE, connect};

fn env(name: &str) -> String {
    std::env::var(name)
        .ok()
        .filter(|v| !v.trim().is_empty())
        .unwrap_or_else(|| panic!("the TLS tests need {name} (and UAV_TEST_DATABASE_URL): source .ci/postgres-env"))
}

/// The test database's URL with `params` added to its query.
fn url_with(params: &str) -> String {
    let url = env("UAV_TEST_DATABASE_URL");
    let sep = if url.contains('?') { '&' } else { '?' };
    format!("{url}{sep}{params}")
}

/// Whether the pool's session is encrypted, as the server sees it.
fn session_is_tls(pool: &PgPool) -> bool {
    let mut conn = pool.get().expect("a connection");
    conn.query_one("SELECT ssl FROM pg_stat_ssl WHERE pid = pg_backend_pid()", &[]).expect("pg_stat_ssl").get(0)
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL with TLS and UAV_TEST_PG_CA (.ci/postgres-env sets them)"]
fn sslmode_require_and_prefer_connect_over_tls_and_disable_in_plain() {
    let pool = connect(&url_with("sslmode=require"), 1, REQUEST_ACQUIRE).expect("sslmode=require connects");
    assert!(session_is_tls(&pool), "sslmode=require is a TLS session");
    let pool = connect(&env("UAV_TEST_DATABASE_URL"), 1, REQUEST_ACQUIRE).expect("the default (prefer) connects");
    assert!(session_is_tls(&pool), "prefer takes the TLS the server offers");
    let pool = connect(&url_with("sslmode=disable"), 1, REQUEST_ACQUIRE).expect("sslmode=disable connects");
    assert!(!session_is_tls(&pool), "sslmode=disable is plain");
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL with TLS and UAV_TEST_PG_CA (.ci/postgres-env sets them)"]
fn verify_full_and_verify_ca_with_the_servers_ca_connect() {
    let ca = env("UAV_TEST_PG_CA");
    for mode in ["verify-full", "verify-ca", "require"] {
        let pool = connect(&url_with(&format!("sslmode={mode}&sslrootcert={ca}")), 1, REQUEST_ACQUIRE)
            .unwrap_or_else(|e| panic!("sslmode={mode} with the server's CA: {e}"));
        assert!(session_is_tls(&pool), "{mode}");
    }
    // The listener of the job signals connects the same way.
    let events = PgEvents::open_on(&url_with(&format!("sslmode=verify-full&sslrootcert={ca}")), "tls_check");
    assert!(events.is_ok(), "PgEvents over verify-full: {:?}", events.err());
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL with TLS and UAV_TEST_PG_OTHER_CA (.ci/postgres-env sets them)"]
fn a_certificate_not_signed_by_sslrootcert_is_refused_with_a_clear_error() {
    let other = env("UAV_TEST_PG_OTHER_CA");
    for mode in ["verify-full", "verify-ca"] {
        let e = connect(&url_with(&format!("sslmode={mode}&sslrootcert={other}")), 1, REQUEST_ACQUIRE).err();
        let e = e.unwrap_or_else(|| panic!("sslmode={mode} with another CA connected"));
        assert!(matches!(e, StoreError::Backend(_)), "{e}");
        let text = e.to_string();
        assert!(text.contains("certificate verify failed"), "sslmode={mode}: {text}");
    }
    let e = connect(&url_with("sslmode=verify-full&sslrootcert=/nonexistent/ca.pem"), 1, REQUEST_ACQUIRE)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("sslrootcert /nonexistent/ca.pem"), "{e}");
    let e = connect(&url_with("sslmode=allow"), 1, REQUEST_ACQUIRE).err().expect("refused");
    assert!(e.to_string().contains("sslmode=allow is not supported"), "{e}");
}
