//! The store contract on SQLite and PostgreSQL, and the ports replicas share
//! (job signals, terrain bytes). The PostgreSQL tests need `UAV_TEST_DATABASE_URL`.
//! One test binary, each file a module.

mod shared_ports;
mod store_contract;
