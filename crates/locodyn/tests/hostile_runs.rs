//! The shipped scenarios with some of their numbers changed to hostile values (zero, negative,
//! tiny, huge, scaled by a thousand) either fail to load, every error with its place, or run a
//! short time to a result or a clear error: never a panic. Mutations like these found a slope
//! seeker's panic on a negative motor torque and a train of 100 000 wagons whose solver set-up
//! asked for terabytes.

mod common;

use common::{assert_located, shipped_scenarios};
use locodyn::scenario::{self, Override};
use locodyn::sim;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::ops::Range;
use std::sync::LazyLock;

/// Read once for all the cases.
static SHIPPED: LazyLock<Vec<(String, String)>> = LazyLock::new(shipped_scenarios);

/// The byte ranges of the plain numbers in `text` outside comments: a run of digits with its
/// sign, decimal point and exponent, not part of a name such as `ws1`.
fn numbers(text: &str) -> Vec<Range<usize>> {
    let b = text.as_bytes();
    let part_of_name = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'.';
    let mut out = Vec::new();
    let (mut i, mut comment) = (0, false);
    while i < b.len() {
        match b[i] {
            b'#' => comment = true,
            b'\n' => comment = false,
            c if !comment && c.is_ascii_digit() && (i == 0 || !part_of_name(b[i - 1])) => {
                let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                let mut j = i;
                while j < b.len() {
                    let exponent = matches!(b[j], b'e' | b'E')
                        && b.get(j + 1)
                            .is_some_and(|c| c.is_ascii_digit() || *c == b'-');
                    if b[j].is_ascii_digit() || b[j] == b'.' {
                        j += 1;
                    } else if exponent {
                        j += 2;
                    } else {
                        break;
                    }
                }
                if !b.get(j).is_some_and(|c| c.is_ascii_alphabetic()) {
                    out.push(start..j);
                }
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// The number `old` replaced by the hostile value of kind `k`.
fn hostile(old: &str, k: usize) -> String {
    let v: f64 = old.parse().unwrap_or(1.0);
    match k {
        0 => "0".into(),
        1 => "1e-9".into(),
        2 => "1e9".into(),
        3 => format!("{}", -v),
        4 => format!("{}", v * 1e-3),
        5 => format!("{}", v * 1e3),
        6 => format!("{}", v * 0.5),
        _ => format!("{}", v * 2.0),
    }
}

proptest! {
    // A fixed seed: the same 256 cases in every run, so that a slow case found later cannot
    // wander into CI; another seed explores other cases.
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: RngSeed::Fixed(20261217),
        ..ProptestConfig::default()
    })]

    #[test]
    fn hostile_numbers_give_a_located_error_or_a_run(
        file in any::<prop::sample::Index>(),
        picks in prop::collection::vec((any::<prop::sample::Index>(), 0usize..8), 1..4),
    ) {
        let (name, text) = &SHIPPED[file.index(SHIPPED.len())];
        let places = numbers(text);
        let mut chosen: Vec<(Range<usize>, usize)> =
            picks.iter().map(|(i, k)| (places[i.index(places.len())].clone(), *k)).collect();
        chosen.sort_by_key(|(r, _)| r.start);
        chosen.dedup_by_key(|(r, _)| r.start);
        let mut s = text.clone();
        for (r, k) in chosen.iter().rev() {
            s.replace_range(r.clone(), &hostile(&text[r.clone()], *k));
        }
        // A short run with a bounded step count: the point is that nothing panics.
        let set = ["stop.time=\"0.2 s\"", "solver.max_steps=20000"]
            .map(|o| Override::parse(o).unwrap())
            .to_vec();
        match scenario::load(name, &s, set) {
            Err(errors) => {
                prop_assert!(!errors.is_empty());
                for e in &errors {
                    assert_located(e, &s);
                }
            }
            Ok((sc, _)) => {
                if let Ok(r) = sim::run(&sc, &mut |_| {}) {
                    prop_assert!(r.final_time_s <= 0.2 + 1e-9, "{name}: {}", r.final_time_s);
                }
            }
        }
    }
}

/// A gear ratio of 1e-300 makes the steady-state Jacobian's entries near 1e300; its SVD once
/// never returned. Now the steady state fails with its error, within a minute at most.
#[test]
fn an_absurd_gear_ratio_ends_in_an_error_not_a_hang() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/wu_drive.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let bad = text.replace("ratio = 5.7,", "ratio = 1e-300,");
    assert_ne!(bad, text);
    let set = vec![Override::parse("stop.time=\"0.2 s\"").unwrap()];
    let (sc, _) = scenario::load(path, &bad, set).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(
            sim::run(&sc, &mut |_| {})
                .map(|_| ())
                .map_err(|e| e.to_string()),
        );
    });
    let result = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the run returns");
    let e = result.expect_err("no steady state with such a gear");
    assert!(e.contains("steady-state"), "{e}");
}
