//! Any text as a scenario: the loader either refuses it or gives a scenario whose traction
//! curve, modes, run checks and run (its first 20 ms) with its summary end in a result or an
//! error, never in a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok((mut sc, _)) = locodyn::scenario::load("fuzz.toml", text, vec![]) else {
        return;
    };
    if sc.train.vehicles.len() > 60 {
        return;
    }
    let _ = locodyn::analysis::traction_curve(&sc, &sc.curve);
    // The modes of a whole consist take seconds in the instrumented build: locomotives only.
    if sc.train.vehicles.len() <= 3 {
        let _ = locodyn::analysis::modes::at_operating_point(&sc, None);
    }
    // The loader, the set-up and the first steps are what is fuzzed, not long runs.
    sc.stop.time_s = sc.stop.time_s.min(0.02);
    if locodyn::sim::check(&sc).is_err() {
        return;
    }
    if let Ok(r) = locodyn::sim::run(&sc, &mut |_| {}) {
        let _ = locodyn::summary::summary(&sc, &r);
    }
});
