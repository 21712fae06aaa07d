//! The store contract on SQLite and PostgreSQL, and the ports replicas share
//! (job signals, terrain bytes). The PostgreSQL tests need `UAV_TEST_DATABASE_URL`
//! and are `#[ignore]`d: `cargo test` shows them as ignored, `cargo test --test store
//! -- --ignored` runs them (`.ci/run` does). One test binary, each file a module.

mod pg_tls;
mod shared_ports;
mod store_contract;
