//! Floor 1: what is asked and the words for it. The mission and its field ranges,
//! their validation, positions on Earth, the run control (cancel flag, progress),
//! the errors, and the track types a result carries. Serde types and checks; no
//! algorithm.

pub mod bounds;
pub mod control;
pub mod error;
pub mod mission;
pub mod position;
pub mod report;
pub mod track;
pub mod validate;
pub mod wind;
pub mod zone;
