//! Arrival-time coordination (being written).
