//! Any lines as `--set path=value` overrides of the shipped default scenario: each is refused
//! with an error, or the scenario loads and its checks and first 20 ms run, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

const DEFAULT: &str = include_str!("../../scenarios/default.toml");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(overrides) = text
        .lines()
        .map(locodyn::scenario::Override::parse)
        .collect::<Result<Vec<_>, _>>()
    else {
        return;
    };
    let Ok((mut sc, _)) = locodyn::scenario::load("default.toml", DEFAULT, overrides) else {
        return;
    };
    if sc.train.vehicles.len() > 60 {
        return;
    }
    sc.stop.time_s = sc.stop.time_s.min(0.02);
    if locodyn::sim::check(&sc).is_ok() {
        let _ = locodyn::sim::run(&sc, &mut |_| {});
    }
});
