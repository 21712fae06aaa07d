//! Arrival-time coordination on request JSON or structured input: validate and solve, then check
//! what the module documents about the result (windows, ranks, clamping, `dt`).
#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;

// Shared with the regression test (tests/fuzz_regressions.rs).
#[path = "../../tests/support/coordination_invariants.rs"]
mod invariants;
use uav_planner::planning::coordination::{CoordinationRequest, CoordinationUav, Interval, coordinate};

/// A number: either any `f64` (NaN, infinities, subnormals) or a small integer,
/// so the fuzzer reaches valid requests as well as invalid ones.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Num {
    Raw(f64),
    Small(u16),
    Tenths(u16),
}

impl Num {
    fn value(self) -> f64 {
        match self {
            Num::Raw(v) => v,
            Num::Small(n) => f64::from(n),
            Num::Tenths(n) => f64::from(n) / 10.0,
        }
    }
}

#[derive(Arbitrary, Debug)]
struct Uav {
    id: u8,
    track_length_m: Num,
    speed: Option<(Num, Num)>,
}

#[derive(Arbitrary, Debug)]
struct Input {
    uavs: Vec<Uav>,
    interval: Option<(Num, Num)>,
}

fn interval(p: Option<(Num, Num)>, default: Interval) -> Interval {
    p.map_or(default, |(a, b)| Interval { min: a.value(), max: b.value() })
}

fn request(input: &Input) -> CoordinationRequest {
    let uavs = input
        .uavs
        .iter()
        .map(|u| CoordinationUav {
            id: if u.id == 0 { String::new() } else { format!("u{}", u.id) },
            track_length_m: u.track_length_m.value(),
            speed_mps: interval(u.speed, Interval { min: 100.0, max: 150.0 }),
        })
        .collect();
    CoordinationRequest { uavs, interval_s: interval(input.interval, Interval { min: 0.0, max: 600.0 }) }
}

fuzz_target!(|data: &[u8]| {
    // JSON (as the service receives it) when it starts with `{`, else structured.
    let req = if data.first() == Some(&b'{') {
        let Ok(req) = serde_json::from_slice::<CoordinationRequest>(data) else { return };
        req
    } else {
        let Ok(input) = Input::arbitrary_take_rest(Unstructured::new(data)) else { return };
        request(&input)
    };
    let Ok(out) = coordinate(&req) else { return };
    // JSON round trip through the service's request type gives the same answer.
    let json = serde_json::to_vec(&req).expect("serialises");
    let again: CoordinationRequest = serde_json::from_slice(&json).expect("parses back");
    if again == req {
        assert_eq!(coordinate(&again).as_ref(), Ok(&out));
    }
    if std::env::var_os("FUZZ_SHOW").is_some() {
        eprintln!("request: {}\nresult: {}", serde_json::json!(req), serde_json::json!(out));
    }
    invariants::check(&req, &out);
});
